// Synthetic campaign databases for the report tests, written through CampaignDb exactly as the
// campaign runner does (upsert_tasks, claim_next, complete / fail), with model flow rates that
// have the paper's shape: Beverloo for spheres, a drop and rise of Q(f) for rods.
#pragma once

#include <filesystem>
#include <functional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "db/campaign_point.hpp"

namespace silo::reports::testing {

struct SyntheticShape {
    std::string label;
    double aspect_ratio = 1.0;  // 1: sphere (d = 9.9 mm); else a rod of L = 20 mm
};

struct SyntheticCampaign {
    std::string name = "synthetic";
    std::vector<SyntheticShape> shapes;
    std::vector<double> orifices_mm;
    std::vector<double> frequencies_hz;
    int seeds = 3;
    // Shapes whose discharges never finish: one left running, one failed, the rest pending.
    std::set<std::string> unfinished_shapes;
    bool orifice_averages = true;
    bool aeff_profiles = true;
    // For this shape and orifice (if set): CG field files at every f, and a run.h5 at the last f.
    std::string artifacts_shape;
    double artifacts_orifice_mm = 0.0;
    // The CG frames' instants (s), and those of the first f's file if given (a row made another
    // way: snapshot frames at instants of its own discharge beside in-run maps at common ones).
    std::vector<double> cg_times = {1.0, 3.0, 5.0, 7.0};
    std::vector<double> first_row_cg_times;
    unsigned noise_seed = 7;
    // Called for every finished discharge with the campaign directory and its point: the
    // artifacts (kind, path relative to the directory) the test wrote for it, recorded with it.
    std::function<std::vector<std::pair<std::string, std::filesystem::path>>(const std::filesystem::path&,
                                                                             const CampaignPoint&)>
        extra_artifacts;
};

// d* of the synthetic shapes (mm), as the report computes it.
double synthetic_d_star_mm(double aspect_ratio);

// Runs at f = 0 below this D/d* end clogged for good (no flow rate), as in the paper.
constexpr double kSyntheticClogBelow = 4.5;

// Creates DIR/campaign.db (and the artifact files under DIR/runs/).
void build_synthetic_campaign(const std::filesystem::path& dir, const SyntheticCampaign& spec);

}  // namespace silo::reports::testing
