#include "campaign/run_analysis.hpp"

#include <cmath>
#include <stdexcept>

#include "analysis/bottom_alignment.hpp"
#include "analysis/cg_output.hpp"
#include "analysis/field_bins.hpp"
#include "analysis/flow_rate.hpp"
#include "analysis/in_run_analysis.hpp"
#include "campaign/campaign_file.hpp"
#include "campaign/layout.hpp"
#include "campaign/orifice_measurement.hpp"
#include "engine/io/run_file.hpp"

namespace silo::campaign {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// Where the reports look for a run's coarse-grained fields (reports/field_figures.cpp).
constexpr const char* kFieldsFile = "cg_fields.h5";
// The in-run analyses of a run that had them (engine/run/run_driver.cpp).
constexpr const char* kInRunFile = "analysis.h5";
// The fields averaged over the stationary window (from the field bins of an in-run analysis).
constexpr const char* kWindowFile = "cg_window.h5";

template <class T>
std::optional<T> optional_field(const json& j, const char* key) {
    if (!j.contains(key) || j[key].is_null()) return std::nullopt;
    return j[key].get<T>();
}

// The map of the stationary window [t_begin, t_end) from the run's field bins (field_bins.h5,
// analysis/field_bins.hpp), written as cg_window.h5 (+ .xdmf) beside them; what was done, for
// results.json.
json write_window_map(const fs::path& run_dir, double t_begin, double t_end) {
    const fs::path bins_file = run_dir / analysis::kFieldBinsFile;
    if (!fs::exists(bins_file)) return {{"written", false}, {"note", "no field bins (analysis.fields.bin_width = 0)"}};
    const analysis::FieldBins bins = analysis::FieldBins::read(bins_file);
    const std::optional<analysis::CgAverager> sum = bins.window(t_begin, t_end);
    if (!sum) return {{"written", false}, {"note", "no field bin lies inside the stationary window"}};
    const analysis::CgFields map = sum->result();
    analysis::write_cg_fields(run_dir / kWindowFile, map);
    json out = {{"written", true},           {"t_begin", map.time_first}, {"t_end", map.time_last},
                {"instants", map.snapshot_count}, {"bin_width", bins.width()}};
    if (bins.overflowed()) out["note"] = "instants past analysis.fields.max_bins bins were not binned";
    return out;
}

void add_flow_rate(const db::Task& task, const fs::path& run_dir, const json& result_json,
                   db::TaskOutput& out) {
    const AnalysisOptions options = analysis_options_from_json(task.params.at("analysis"));
    const json& run = task.params.at("run");

    RunFileReader reader((run_dir / "run.h5").string());
    const ParticleAttributes particle = reader.particle();
    const analysis::FlowRateResult q =
        analysis::measure_flow_rate(discharge_log(task, reader, result_json), options.flow_rate);

    db::ResultRecord& r = out.result;
    if (q.has_flow_rate) {
        r.q_kg_s = q.q_kg_per_s;
        r.q_err_kg_s = q.q_kg_per_s_stderr;
        r.q_particles_s = q.q_particles_per_s;
    }
    r.window_begin = q.t_begin;
    r.window_end = q.t_end;
    r.excluded_time = q.excluded_time;
    r.clog_count = static_cast<int64_t>(q.excluded_gaps);
    r.flowing_fraction = q.flowing_fraction;
    r.classification = analysis::to_string(q.classification);
    r.json["flow_rate"] = json::parse(analysis::to_json(q));

    OrificeWindow window;
    if (q.has_flow_rate) {
        window.t_begin = q.t_begin;
        window.t_end = q.t_end;
    }
    window.orifice_diameter = run.at("silo").at("orifice_diameter").get<double>();
    window.silo_diameter = run.at("silo").at("diameter").get<double>();
    window.gravity = run.at("gravity").get<double>() > 0 ? run.at("gravity").get<double>() : 9.8;
    // The in-run series where the run computed them (analysis.in_run), else the snapshots.
    const fs::path in_run = run_dir / kInRunFile;
    OrificeMeasurement orifice = fs::exists(in_run)
                                     ? measure_orifice_in_run(in_run, window, options.orifice, options.flow_rate.blocks)
                                     : measure_orifice(run_dir / "run.h5", window, options.orifice);
    r.json["orifice"] = {{"measured", orifice.measured}, {"snapshots", orifice.snapshots},
                         {"height", options.orifice.height}};
    if (!orifice.source.empty()) r.json["orifice"]["source"] = orifice.source;
    if (!orifice.aeff_error_over_g.empty()) {
        // The schema's a_eff rows have no error column: the block errors go beside them.
        json points = json::array();
        for (std::size_t k = 0; k < orifice.aeff_profile.size(); ++k)
            points.push_back({{"z_over_d", orifice.aeff_profile[k].z_over_d},
                              {"error_over_g", orifice.aeff_error_over_g[k]}});
        r.json["orifice"]["aeff_block_errors"] = points;
        r.json["orifice"]["aeff_pairs"] = orifice.pairs;
        r.json["orifice"]["blocks"] = options.flow_rate.blocks;
    }
    out.orifice_averages = std::move(orifice.averages);
    out.aeff_profile = std::move(orifice.aeff_profile);
    if (!orifice.note.empty()) r.json["orifice"]["note"] = orifice.note;
    r.json["analysis"] = task.params.at("analysis");
    if (particle.half_axis > 0) {
        // Rods on the rotating bottom (To et al. 2021), over the stationary window.
        const double t0 = q.has_flow_rate ? q.t_begin : 0.0, t1 = q.has_flow_rate ? q.t_end : INFINITY;
        const analysis::BottomAlignment b =
            fs::exists(in_run) ? analysis::bottom_alignment_window(analysis::read_in_run_series(in_run), t0, t1)
                               : analysis::measure_bottom_alignment(reader, window.orifice_diameter, t0, t1);
        r.json["bottom_alignment"] = {{"rods", b.rods}, {"mean_angle_deg", b.mean_angle_deg},
                                      {"angle_stderr_deg", b.angle_stderr_deg}};
    }

    // Field maps the run averaged itself (analysis.fields.times with the in-run analysis) are
    // already beside it; otherwise they come from the snapshots.
    const std::vector<double> in_run_fields =
        fs::exists(in_run) ? analysis::read_in_run_series(in_run).field_centres : std::vector<double>{};
    if (!in_run_fields.empty() && fs::exists(run_dir / kFieldsFile)) {
        r.json["fields"] = {{"written", true}, {"times", in_run_fields}, {"source", "in-run"}};
        if (q.has_flow_rate) r.json["fields"]["window"] = write_window_map(run_dir, q.t_begin, q.t_end);
    } else {
        const FieldFrames fields =
            write_field_frames(run_dir / "run.h5", run_dir / kFieldsFile, window.silo_diameter, options.fields);
        r.json["fields"] = {{"written", fields.written}, {"times", fields.times}};
        if (!fields.note.empty()) r.json["fields"]["note"] = fields.note;
    }
}

}  // namespace

db::TaskOutput analyse_finished_run(const db::Task& task, const fs::path& campaign_dir,
                                    const json& result_json) {
    const fs::path task_dir = layout::task_dir(campaign_dir, task.id);
    const fs::path run_dir = layout::run_dir(task_dir);
    db::TaskOutput out;
    db::ResultRecord& r = out.result;
    r.exits = optional_field<int64_t>(result_json, "exits");
    r.wall_time_s = optional_field<double>(result_json, "wall_seconds");
    r.particle_steps_per_s = optional_field<double>(result_json, "particle_steps_per_second");
    r.json["run"] = result_json;
    if (task.kind == db::TaskKind::discharge) add_flow_rate(task, run_dir, result_json, out);

    const std::string run_rel = layout::task_dir_relative(task.id) + "/" + layout::kRunDirName + "/";
    const std::pair<const char*, const char*> files[] = {
        {"result", "result.json"},   {"config", "config.json"}, {"run_file", "run.h5"},
        {"xdmf", "run.xdmf"},        {"final_state", "final_state.ckpt"},
        {"cg_fields", kFieldsFile},  {"cg_fields_xdmf", "cg_fields.xdmf"}, {"in_run_analysis", kInRunFile},
        {"field_bins", analysis::kFieldBinsFile}, {"cg_window", kWindowFile}, {"cg_window_xdmf", "cg_window.xdmf"}};
    for (const auto& [kind, name] : files)
        if (fs::exists(run_dir / name))
            out.artifacts.push_back(db::describe_artifact(kind, campaign_dir, run_rel + name));
    return out;
}

analysis::DischargeLog discharge_log(const db::Task& task, const RunFileReader& reader, const json& result_json) {
    analysis::DischargeLog log;
    for (const ExitRecord& e : reader.exits()) log.exits.push_back({e.time, e.mass});
    log.end_time = result_json.at("simulated_time").get<double>();
    log.ended_clogged = result_json.at("status").get<std::string>() == "clogged";
    log.initial_mass = task.params.at("run").at("particles").at("count").get<double>() * reader.particle().mass;
    return log;
}

}  // namespace silo::campaign
