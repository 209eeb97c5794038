// Seed averages and the derived quantities of the paper's figures: Q per (shape, D, f), the
// drop and rise ratios of Q(f), orifice averages and a_eff profiles per point.
#pragma once

#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "reports/campaign_data.hpp"

namespace silo::reports {

// A mean over seeds. The error bar is the standard error over seeds (sample standard deviation
// / sqrt(n)): the seed-to-seed scatter includes the different initial packings, which the
// per-run error does not. With a single seed the run's own error is the only estimate there is;
// `single_run_error` says so.
struct SeedMean {
    int n = 0;
    double mean = 0.0;
    std::optional<double> error;
    bool single_run_error = false;
    bool valid() const { return n > 0; }
};

SeedMean mean_over_seeds(std::span<const double> values, std::span<const std::optional<double>> run_errors);

// A ratio a / b with first-order error propagation (independent errors).
SeedMean ratio(const SeedMean& a, const SeedMean& b);

// Q at one point, over its seeds.
struct FlowPoint {
    CampaignPoint point;
    int planned = 0;     // discharge tasks of the campaign at this point
    int finished = 0;    // of those, done
    int no_flow = 0;     // done, but without a flow rate (too few exits before a clog, no flow)
    int before_clog = 0; // of the runs in q_kg_s, those that ended in a permanent clog (Q before it)
    int continuous = 0;  // done and classified continuous
    SeedMean q_kg_s;     // over the finished runs with a flow rate
};

// Runs that count towards Q: a flow rate was measured (its window held enough exits), also in a
// run that ended in a permanent clog (the rate before the clog; FlowPoint::before_clog counts
// them). The others are counted in FlowPoint::no_flow.
bool has_stationary_flow_rate(const RunData& run);
bool flowed_before_clog(const RunData& run);

// One point per (shape, D, f) the campaign plans, in the order of CampaignPoint (that of
// CampaignData::shapes, then D, f).
std::vector<FlowPoint> flow_points(const CampaignData& data);

// Q(f) of one (shape, D): the drop to the minimum and the rise after it (the paper's Fig. 3).
struct DropRise {
    std::string shape;
    double orifice_mm = 0.0;
    double d_over_dstar = 0.0;
    double f_min = 0.0;   // frequency of the smallest mean Q (over all f, f = 0 included)
    double f_top = 0.0;   // largest frequency of the campaign's curve (the paper's 1.28 Hz)
    SeedMean q0, q_min, q_top;
    SeedMean drop;  // Q_min / Q(f = 0)
    // Q(f_top) / Q_min, where the curve says something after its minimum: a point faster than
    // f_min, or a minimum at f_top located among two or more rotating points (no rise). With one
    // rotating point that is also the minimum, the minimum could lie between it and f = 0 and the
    // ratio would be that point over itself: no rise is measured (invalid).
    SeedMean rise;
};

// Curves with a Q at f = 0 and at least two frequencies.
std::vector<DropRise> drop_and_rise(const CampaignData& data, const std::vector<FlowPoint>& points);

// The ratios of one shape at a D/d* the campaign did not run exactly, linearly interpolated in
// D/d* between the two neighbouring orifices (never extrapolated).
struct RatioAtRelativeOrifice {
    std::string shape;
    double aspect_ratio = 0.0;
    double d_over_dstar = 0.0;
    SeedMean drop, rise;
    bool interpolated = false;
};

// Targets: whole numbers of D/d* inside the D/d* range of at least two shapes.
std::vector<RatioAtRelativeOrifice> ratios_at_fixed_relative_orifice(const CampaignData& data,
                                                                     const std::vector<DropRise>& curves);

// The orifice averages of one (shape, D, f), each quantity over seeds. p_k is the paper's
// kinetic pressure -<Tr sigma_k> >= 0 (the database stores <Tr sigma_k> <= 0).
struct OrificePoint {
    CampaignPoint point;
    std::map<std::string, SeedMean> quantities;
};
std::vector<OrificePoint> orifice_points(const CampaignData& data);

// The a_eff/g profile of one (shape, D, f): bin-wise mean over seeds, weighted by the samples.
struct AeffCurve {
    CampaignPoint point;
    int seeds = 0;
    std::vector<double> z_over_d, a_over_g;
    // Per bin, its error: the standard error over the seeds that populated it, or the one run's
    // block error (single_run_error) where one seed did and recorded it; none otherwise.
    std::vector<SeedMean> a_error;
    // The area under |a_eff/g| over z/D (trapezoids over each run's bins), over seeds: the
    // claims compare areas with the seed-to-seed error (one seed: no error, none is stored).
    SeedMean area;
    // The Δt of its a_eff (the runs' snapshot or in-run analysis interval): none when a run did
    // not record it or the seeds' differ. Profiles at different Δt are not comparable: 0.5 s
    // pairs cannot resolve the acceleration near the orifice that 50 ms pairs show.
    std::optional<double> interval_s;
};

// An a_eff interval as captions and claims write it: "50 ms", "0.5 s".
std::string interval_text(double seconds);

// The area under |a_eff/g| over z/D of one profile (trapezoids between its bins).
double aeff_area(const std::vector<double>& z_over_d, const std::vector<double>& a_over_g);
std::vector<AeffCurve> aeff_curves(const CampaignData& data);

// The paper's rotations for the a_eff profiles: Fig. 10 at 0.32 Hz, Fig. S4 at 1.28 Hz.
inline constexpr double kFigure10RotationHz = 0.32;
inline constexpr double kFigureS4RotationHz = 1.28;

// The profile of (shape, D) at rest, or null.
const AeffCurve* resting_profile(const std::vector<AeffCurve>& curves, const std::string& shape, double D);
// The rotating profile a figure or claim uses: exactly `target` where it was run, else the
// slowest rotation (`slowest`) or the fastest; null when (shape, D) has no rotating profile.
const AeffCurve* rotating_profile(const std::vector<AeffCurve>& curves, const std::string& shape, double D, double target,
                                  bool slowest);

// The distinct values, sorted.
std::vector<double> distinct_orifices(const std::vector<FlowPoint>& points);
std::vector<double> distinct_frequencies(const std::vector<FlowPoint>& points);

// D and f compare with silo::same_value (db/campaign_point.hpp): a tolerance of 1e-6, the
// rounding of normalized_parameter.

}  // namespace silo::reports
