// Everything a report needs from a campaign database, read in one consistent snapshot
// (one read transaction, so a campaign that is running cannot show half-written results).
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "db/campaign_db.hpp"
#include "db/campaign_point.hpp"

namespace silo::reports {

// Geometry of one particle shape of the campaign, from the tasks' resolved parameters (or the
// paper's defaults, PHYSICS.md, when the parameters do not say).
struct ShapeInfo {
    std::string label;          // as in the tasks table
    double aspect_ratio = 1.0;  // L/d
    bool is_sphere = false;
    double d_mm = 0.0;          // sphero-diameter (sphere diameter for spheres)
    double length_mm = 0.0;     // L, end to end
    double d_star_mm = 0.0;     // equivalent diameter (6 V / pi)^(1/3)
    double density = 620.0;     // kg/m^3, particle material
    double silo_diameter_mm = 190.0;
};

// One finished discharge with what it measured. Its point's L/d is the shape's as the report
// reads it (ShapeInfo), so that points sort in the order of CampaignData::shapes.
struct RunData {
    std::string task_id;
    CampaignPoint point;
    db::ResultRecord result;
    std::map<std::string, db::OrificeAverage> orifice;  // by quantity
    std::vector<db::AeffPoint> aeff;                     // by z/D
    // Per entry of `aeff`, its block error / g where the run recorded one (an in-run analysis
    // keeps them in results.json `orifice.aeff_block_errors`: the schema has no column for them).
    std::vector<std::optional<double>> aeff_error;
    std::vector<db::Artifact> artifacts;
    std::optional<std::string> run_dir;
    // The interval between the run's snapshots (s, run.time.snapshot_interval) and between its
    // in-run analysis instants (run.analysis.interval): the Δt of its a_eff, which differences the
    // velocities of consecutive snapshots, or of consecutive instants in-run.
    std::optional<double> snapshot_interval_s;
    std::optional<double> analysis_interval_s;
    std::optional<double> aeff_interval_s() const { return in_run_analysis ? analysis_interval_s : snapshot_interval_s; }
    // For the captions: the grains the discharge started with (run.particles.count) and the
    // flow-rate window as fractions of the discharged mass (analysis.flow_rate).
    std::optional<int> particle_count;
    std::optional<double> window_start_fraction, window_end_fraction;
    // The run computed the in-run analysis (run.analysis, docs/analysis-in-run.md).
    bool in_run_analysis = false;

    // The artifact of this kind, if the run recorded one.
    const db::Artifact* artifact(const std::string& kind) const;
};

// A discharge task that has not finished (pending, running or failed), for "what is missing".
struct UnfinishedTask {
    std::string task_id;
    CampaignPoint point;
    db::TaskState state = db::TaskState::pending;
    std::optional<std::string> error;
};

struct CampaignData {
    std::filesystem::path directory;  // campaign directory: artifact paths are relative to it
    std::filesystem::path database;
    std::string name;
    db::StateCounts fills, discharges;
    std::map<std::string, db::StateCounts> discharges_by_shape;
    std::vector<ShapeInfo> shapes;  // by L/d, then label
    std::vector<RunData> runs;      // finished discharges, by point (shape, D, f, seed)
    std::vector<UnfinishedTask> unfinished;
    // Planned discharges per point over seeds: how many seeds the campaign asks for.
    std::map<CampaignPoint, int> planned_seeds;
    // Finished runs left out because another run of the same (shape, D, f, seed) was kept: two
    // matrix blocks with other run parameters (say, the in-run analysis) run the same point from
    // the same fill, and a point counts once. The run kept is the one with the in-run analysis,
    // else the first in task order.
    std::vector<std::string> superseded_runs;

    const ShapeInfo* shape(const std::string& label) const;
    bool complete() const { return discharges.total() > 0 && discharges.done == discharges.total(); }
};

// D (mm) and f (Hz) as stored are rounded to 1e-6 on reading so that points of the same
// parameter compare equal exactly (and within same_value), whatever arithmetic produced them.
double normalized_parameter(double value);

// Reads DIR/campaign.db (or the database file itself when given one). Throws
// std::runtime_error when there is no database there.
CampaignData load_campaign(const std::filesystem::path& dir_or_database);

// The shape geometry from a task's resolved parameters; falls back to PHYSICS.md's values
// (spheres d = 9.9 mm, rods L = 20 mm) where the parameters are silent.
ShapeInfo shape_from_params(const std::string& label, double aspect_ratio,
                            const nlohmann::json& params);

}  // namespace silo::reports
