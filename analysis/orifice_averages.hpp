#pragma once
// Measurements at the orifice from the coarse-grained fields (PHYSICS.md, "Measurements"): the
// phi-weighted means over the cylinder of diameter D and height h standing on the orifice, and
// the effective acceleration profile a_eff(z / D) on the axis. Method:
// docs/analysis-coarse-graining.md.

#include "analysis/coarse_graining.hpp"

#include <span>
#include <string>
#include <vector>

namespace silo::analysis {

// The cylinder r < D / 2, 0 <= z <= height.
struct OrificeRegion {
    double diameter = 0.0;  // D (m)
    double height = 0.01;   // the paper's 1 cm
};

// <X> = int X phi dV / int phi dV over the region (dV = 2 pi r dr dz, cell by cell with the
// cells' overlap with the region).
struct OrificeAverages {
    double phi = 0.0;              // <phi>, phi-weighted like every other X (the paper's formula)
    double phi_volume_mean = 0.0;  // int phi dV / V: the plain volume mean, for comparison
    double v_z = 0.0;              // <V_z> (m/s), negative while discharging
    double p_k = 0.0;              // <Tr sigma_k> (Pa): <= 0, sigma_k = -sum m v' v' phi
    double O_rr = 0.0, O_tt = 0.0, O_zz = 0.0;  // <O> diagonal, cylindrical components
    double S = 0.0;                // largest eigenvalue of the averaged tensor <O>
    int samples = 0;               // field sets averaged (0: no particle in the region)
};

// The averaged quantities by name (the database's and analysis.h5's), in the order above.
struct OrificeQuantity {
    const char* name;
    double OrificeAverages::*member;
};
inline constexpr OrificeQuantity kOrificeQuantities[] = {
    {"phi", &OrificeAverages::phi},   {"phi_volume_mean", &OrificeAverages::phi_volume_mean},
    {"v_z", &OrificeAverages::v_z},   {"p_k", &OrificeAverages::p_k},
    {"O_rr", &OrificeAverages::O_rr}, {"O_tt", &OrificeAverages::O_tt},
    {"O_zz", &OrificeAverages::O_zz}, {"S", &OrificeAverages::S}};

// One set of fields (a snapshot or an already time-averaged field). Throws
// std::invalid_argument if the grid does not cover the region.
OrificeAverages orifice_average(const CgFields& fields, const OrificeRegion& region);

// The time average: every quantity, S included, is the mean over the field sets of their
// orifice averages (S of each from its own averaged <O>, then averaged, as the paper does).
// Field sets without particles in the region are left out.
OrificeAverages orifice_time_average(std::span<const CgFields> fields, const OrificeRegion& region);

// The same from snapshots, each coarse grained on its own (OpenMP over snapshots).
OrificeAverages orifice_time_average(std::span<const CgSnapshot> snapshots,
                                     const CgOptions& options, const OrificeRegion& region);

// The coarse graining of the orifice averages: a grid just covering the cylinder, cells a quarter
// of d* (half the kernel width), default kernel. The one grid of both the snapshot path
// (campaign/orifice_measurement.cpp) and the in-run analysis (analysis/in_run_analysis.hpp).
CgOptions orifice_cg_options(double d_star, const OrificeRegion& region);

// ---------------------------------------------------------------------------------------------
// Effective acceleration a_eff(z / D), the paper's: (v_z(t + dt) - v_z(t)) / dt of each particle
// (same id) between two consecutive states, taken in the central cylinder (radius of the first
// position below central_diameter / 2) and binned by the first position's z / D. A particle that
// left through the orifice in between and was removed before the later state is taken from its
// exit record instead: (v_z(exit) - v_z(t)) / (t_exit - t), the mean acceleration over the part
// of the interval it was there. Dropping it instead would empty the bins nearest the orifice,
// where the fastest particles are the ones that leave.

struct AccelerationProfileOptions {
    double orifice_diameter = 0.0;  // D (m)
    double central_diameter = 0.0;  // 0 means D / 2 (the paper's central cylinder)
    double z_over_d_min = 0.0;      // bins cover [min, max) in z / D
    double z_over_d_max = 5.0;
    int bins = 20;
};

struct AccelerationProfile {
    std::vector<double> z_over_d;        // bin centres
    std::vector<double> mean;            // m/s^2; -g in free fall (z points up)
    std::vector<double> standard_error;  // of the mean over particles (0 with fewer than 2)
    std::vector<long> count;             // particle pairs in the bin
};

// A particle's exit through the orifice (its centre crossing z = 0): run.h5's exit log.
struct LeavingGrain {
    long id;
    double time;  // s
    double v_z;   // m/s at the crossing
};

// A particle of the earlier state inside the central cylinder and the bins' range.
struct CentralGrain {
    long id;
    int bin;
    double v_z;
};

// The additive sums of one or more pairs of states, per bin.
struct AccelerationBins {
    std::vector<double> sum, sum2;  // of a (m/s^2) and a^2
    std::vector<long> count;
    explicit AccelerationBins(int bins = 0) : sum(bins, 0.0), sum2(bins, 0.0), count(bins, 0) {}
    void add(const AccelerationBins& other);  // bin by bin, in this order
};

// The earlier state's particles in the central cylinder, in the state's order.
std::vector<CentralGrain> central_grains(const CgSnapshot& state, const AccelerationProfileOptions& options);

// Adds one pair of states: `earlier` (its central grains, at time t_earlier) and `later`;
// `left` may hold any exits (in any order): those of particles missing from `later` that
// happened in (t_earlier, later.time] are used. Throws std::invalid_argument unless
// later.time > t_earlier.
void add_accelerations(std::span<const CentralGrain> earlier, double t_earlier, const CgSnapshot& later,
                       std::span<const LeavingGrain> left, AccelerationBins& bins);

// The profile of summed bins (mean, standard error over particles, count).
AccelerationProfile profile_of(const AccelerationBins& bins, const AccelerationProfileOptions& options);

// Streaming accumulation over pairs of consecutive snapshots.
class AccelerationProfileBuilder {
public:
    explicit AccelerationProfileBuilder(const AccelerationProfileOptions& options);
    // Throws std::invalid_argument unless later.time > earlier.time.
    void add_pair(const CgSnapshot& earlier, const CgSnapshot& later, std::span<const LeavingGrain> left = {});
    AccelerationProfile result() const;

private:
    AccelerationProfileOptions options_;
    AccelerationBins bins_;
};

// All consecutive pairs of a time-ordered list of snapshots (with the run's exits, if given).
AccelerationProfile acceleration_profile(std::span<const CgSnapshot> snapshots,
                                         const AccelerationProfileOptions& options,
                                         std::span<const LeavingGrain> left = {});

// For the database and the reports: an object with the members' names as keys (SI units).
std::string to_json(const OrificeAverages& averages);
std::string to_json(const AccelerationProfile& profile);

}  // namespace silo::analysis
