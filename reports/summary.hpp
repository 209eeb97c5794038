// Everything derived from a campaign that the figures, tables and claims need, computed once.
#pragma once

#include <vector>

#include "reports/campaign_data.hpp"
#include "reports/experiment.hpp"
#include "reports/fits.hpp"
#include "reports/statistics.hpp"

namespace silo::reports {

// The fits of Q(D) of one shape at one frequency. D in mm and Q in g/s, except Beverloo
// (D in m, Q in kg/s, so that C is dimensionless).
struct ShapeFits {
    std::string shape;
    double rotation_hz = 0.0;
    int points = 0;
    FitResult power_small;  // Q = A D^n over the smaller orifices
    FitResult power_large;  // ... over the larger ones
    FitResult exponential;  // Q = A exp(kappa D) over the smaller orifices (rods)
    FitResult beverloo;     // spheres, all orifices
    FitResult janda;        // every shape with >= 4 orifices; flagged where it does not apply
};

struct SummaryOptions {
    // Beverloo's rho_b = bulk_packing_fraction * rho_p. The paper gives no bulk density; 0.6 is
    // a typical random packing, and only C depends on it (C rho_b is what the data fix).
    double bulk_packing_fraction = 0.6;
    double gravity = 9.8;
};

struct CampaignSummary {
    CampaignData data;
    SummaryOptions options;
    std::vector<FlowPoint> points;
    std::vector<double> orifices, frequencies;
    std::vector<DropRise> curves;
    std::vector<RatioAtRelativeOrifice> relative;
    std::vector<OrificePoint> orifice;
    std::vector<AeffCurve> aeff;
    std::vector<ShapeFits> fits;
    std::vector<ExperimentPoint> experiment;

    // The point at (shape, D, f) (CampaignPoint::is_at), or nullptr.
    const FlowPoint* point(const std::string& shape, double orifice_mm, double rotation_hz) const;
    const ShapeFits* fit(const std::string& shape, double rotation_hz) const;
};

// Which orifices of a sorted list of n count as "small" and "large" for the two power laws and
// the exponential: the ceil(n/2) smallest and the ceil(n/2) largest, at least 3 each (so they
// overlap when n < 6). Returns {count_small, first_large}.
std::pair<std::size_t, std::size_t> small_large_split(std::size_t n);

CampaignSummary summarize(CampaignData data, std::vector<ExperimentPoint> experiment, const SummaryOptions& options = {});

}  // namespace silo::reports
