#include "reports/campaign_data.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <stdexcept>
#include <tuple>

#include "db/sqlite.hpp"
#include "engine/physics/shape.hpp"

namespace silo::reports {

namespace fs = std::filesystem;
using db::Statement;

namespace {

void count_state(db::StateCounts& counts, db::TaskState state) {
    switch (state) {
        case db::TaskState::pending: ++counts.pending; break;
        case db::TaskState::running: ++counts.running; break;
        case db::TaskState::done: ++counts.done; break;
        case db::TaskState::failed: ++counts.failed; break;
    }
}

// The resolved run config: the task's params themselves, or nested under "run" (as the campaign
// runner stores it: {"kind", "label", "run": config, ...}) or "config".
const nlohmann::json* config_section(const nlohmann::json& params, const char* name) {
    if (!params.is_object()) return nullptr;
    if (params.contains(name) && params[name].is_object()) return &params[name];
    for (const char* nest : {"run", "config"})
        if (params.contains(nest) && params[nest].is_object())
            if (const nlohmann::json* found = config_section(params[nest], name)) return found;
    return nullptr;
}

const nlohmann::json* particles_section(const nlohmann::json& params) { return config_section(params, "particles"); }
const nlohmann::json* silo_section(const nlohmann::json& params) { return config_section(params, "silo"); }

double number_or(const nlohmann::json* section, const char* key, double fallback) {
    if (section && section->contains(key) && (*section)[key].is_number()) return (*section)[key].get<double>();
    return fallback;
}

db::ResultRecord read_result(const Statement& statement) {
    db::ResultRecord r;
    r.q_kg_s = statement.get<std::optional<double>>(1);
    r.q_err_kg_s = statement.get<std::optional<double>>(2);
    r.q_particles_s = statement.get<std::optional<double>>(3);
    r.window_begin = statement.get<std::optional<double>>(4);
    r.window_end = statement.get<std::optional<double>>(5);
    r.excluded_time = statement.get<std::optional<double>>(6);
    r.clog_count = statement.get<std::optional<int64_t>>(7);
    r.flowing_fraction = statement.get<std::optional<double>>(8);
    r.exits = statement.get<std::optional<int64_t>>(9);
    r.classification = statement.get<std::optional<std::string>>(10);
    r.wall_time_s = statement.get<std::optional<double>>(11);
    r.particle_steps_per_s = statement.get<std::optional<double>>(12);
    return r;
}

// The block errors of a profile's bins from results.json `orifice.aeff_block_errors` (a list of
// {z_over_d, error_over_g}), matched to the bins by z/D; none where the run recorded none.
std::vector<std::optional<double>> aeff_block_errors(const nlohmann::json& result, const std::vector<db::AeffPoint>& bins) {
    std::vector<std::optional<double>> errors(bins.size());
    if (!result.is_object() || !result.contains("orifice") || !result["orifice"].is_object()) return errors;
    const nlohmann::json& list = result["orifice"].value("aeff_block_errors", nlohmann::json());
    if (!list.is_array()) return errors;
    std::map<double, double> by_z;
    for (const nlohmann::json& entry : list)
        if (entry.is_object() && entry.contains("z_over_d") && entry["z_over_d"].is_number() &&
            entry.contains("error_over_g") && entry["error_over_g"].is_number())
            // 0 is what a bin of fewer than two blocks with data records: no error was computed.
            if (entry["error_over_g"].get<double>() > 0)
                by_z[normalized_parameter(entry["z_over_d"].get<double>())] = entry["error_over_g"].get<double>();
    for (std::size_t k = 0; k < bins.size(); ++k)
        if (const auto it = by_z.find(normalized_parameter(bins[k].z_over_d)); it != by_z.end()) errors[k] = it->second;
    return errors;
}

// The database of a campaign directory, or the directory of a database file. Opening would create
// an empty database: a typo in DIR must be an error, not a new file.
void locate_database(const fs::path& dir_or_database, CampaignData& data) {
    if (fs::is_directory(dir_or_database)) {
        data.directory = dir_or_database;
        data.database = dir_or_database / "campaign.db";
    } else {
        data.database = dir_or_database;
        data.directory = dir_or_database.parent_path();
    }
    if (!fs::is_regular_file(data.database))
        throw std::runtime_error("no campaign database at " + data.database.string());
}

void read_campaign_name(db::Connection& connection, CampaignData& data) {
    Statement statement = connection.prepare("SELECT name FROM campaign WHERE id = 1");
    if (statement.step()) data.name = statement.get<std::string>(0);
}

// A finished discharge as the tasks table holds it (columns as read_tasks selects them): its
// point, run directory and what its parameters say about sampling and the flow-rate window.
RunData finished_run(const Statement& statement, const CampaignPoint& point) {
    RunData run;
    run.task_id = statement.get<std::string>(0);
    run.point = point;
    run.run_dir = statement.get<std::optional<std::string>>(10);
    const nlohmann::json params = nlohmann::json::parse(statement.get<std::string>(9), nullptr, false);
    const auto number_at = [](const nlohmann::json* section, const char* key) -> std::optional<double> {
        if (section && section->contains(key) && (*section)[key].is_number()) return (*section)[key].get<double>();
        return std::nullopt;
    };
    run.snapshot_interval_s = number_at(config_section(params, "time"), "snapshot_interval");
    if (const auto n = number_at(particles_section(params), "count")) run.particle_count = static_cast<int>(*n);
    const nlohmann::json* analysis = params.is_object() && params.contains("analysis") ? &params["analysis"] : nullptr;
    const nlohmann::json* flow =
        analysis && analysis->is_object() && analysis->contains("flow_rate") ? &(*analysis)["flow_rate"] : nullptr;
    run.window_start_fraction = number_at(flow, "start_mass_fraction");
    run.window_end_fraction = number_at(flow, "end_mass_fraction");
    const nlohmann::json* run_config = params.is_object() && params.contains("run") ? &params["run"] : nullptr;
    run.in_run_analysis = run_config && run_config->is_object() && run_config->contains("analysis");
    if (run.in_run_analysis) run.analysis_interval_s = number_at(&(*run_config)["analysis"], "interval");
    return run;
}

// Where each finished discharge's task id is in data.runs (before the runs are ordered).
using RunIndex = std::map<std::string, std::size_t>;

RunData* run_of(CampaignData& data, const RunIndex& index, const std::string& id) {
    const auto it = index.find(id);
    return it == index.end() ? nullptr : &data.runs[it->second];
}

// The tasks: state counts, planned seeds, the finished discharges (data.runs, indexed by task id)
// and the unfinished ones. Returns the shapes by label, from the first task of each.
std::map<std::string, ShapeInfo> read_tasks(db::Connection& connection, CampaignData& data, RunIndex& run_index) {
    std::set<CampaignPoint> planned_points;  // a point of two tasks is planned once
    std::map<std::string, ShapeInfo> shapes;
    Statement statement = connection.prepare(
        "SELECT id, kind, shape, aspect_ratio, orifice_mm, rotation_hz, seed, state, error, "
        "params, run_dir FROM tasks ORDER BY shape, aspect_ratio, orifice_mm, rotation_hz, seed");
    while (statement.step()) {
        const auto kind = db::task_kind_from_string(statement.get<std::string>(1));
        const auto state = db::task_state_from_string(statement.get<std::string>(7));
        const std::string shape = statement.get<std::string>(2);
        auto info = shapes.find(shape);
        if (info == shapes.end()) {
            nlohmann::json params = nlohmann::json::parse(statement.get<std::string>(9), nullptr, false);
            info = shapes.emplace(shape, shape_from_params(shape, statement.get<double>(3), params)).first;
        }
        if (kind == db::TaskKind::fill) {
            count_state(data.fills, state);
            continue;
        }
        count_state(data.discharges, state);
        count_state(data.discharges_by_shape[shape], state);
        const CampaignPoint point{shape, info->second.aspect_ratio,
                                  normalized_parameter(statement.get<std::optional<double>>(4).value_or(0.0)),
                                  normalized_parameter(statement.get<std::optional<double>>(5).value_or(0.0)),
                                  statement.get<int64_t>(6)};
        if (planned_points.insert(point).second) ++data.planned_seeds[point.over_seeds()];
        if (state == db::TaskState::done) {
            run_index[statement.get<std::string>(0)] = data.runs.size();
            data.runs.push_back(finished_run(statement, point));
        } else {
            data.unfinished.push_back(
                {statement.get<std::string>(0), point, state, statement.get<std::optional<std::string>>(8)});
        }
    }
    return shapes;
}

// What the analysis recorded of the finished runs: results, orifice averages, a_eff profiles
// (with their block errors from the results' json) and artifacts.
void read_run_records(db::Connection& connection, CampaignData& data, const RunIndex& run_index) {
    {
        Statement statement = connection.prepare(
            "SELECT task_id, q_kg_s, q_err_kg_s, q_particles_s, window_begin, window_end, excluded_time, "
            "clog_count, flowing_fraction, exits, classification, wall_time_s, particle_steps_per_s, json "
            "FROM results");
        while (statement.step())
            if (RunData* run = run_of(data, run_index, statement.get<std::string>(0))) {
                run->result = read_result(statement);
                run->result.json = nlohmann::json::parse(statement.get<std::string>(13), nullptr, false);
            }
    }
    {
        Statement statement = connection.prepare("SELECT task_id, quantity, value, error FROM orifice_averages");
        while (statement.step())
            if (RunData* run = run_of(data, run_index, statement.get<std::string>(0))) {
                db::OrificeAverage a{statement.get<std::string>(1), statement.get<double>(2),
                                     statement.get<std::optional<double>>(3)};
                run->orifice[a.quantity] = a;
            }
    }
    {
        Statement statement = connection.prepare(
            "SELECT task_id, z_over_d, a_eff_over_g, count FROM aeff_profiles "
            "ORDER BY task_id, z_over_d");
        while (statement.step())
            if (RunData* run = run_of(data, run_index, statement.get<std::string>(0)))
                run->aeff.push_back({statement.get<double>(1), statement.get<double>(2), statement.get<int64_t>(3)});
    }
    for (RunData& run : data.runs) run.aeff_error = aeff_block_errors(run.result.json, run.aeff);
    {
        Statement statement =
            connection.prepare("SELECT task_id, kind, path, size_bytes, sha256 FROM artifacts ORDER BY task_id, path");
        while (statement.step())
            if (RunData* run = run_of(data, run_index, statement.get<std::string>(0)))
                run->artifacts.push_back({statement.get<std::string>(1), statement.get<std::string>(2),
                                          statement.get<int64_t>(3), statement.get<std::string>(4)});
    }
}

// The shapes by L/d, then label; the runs in the order of their points: that of the shapes,
// D, f, seed. Of two runs of one point the in-run one is kept, the other listed as superseded.
void order_shapes_and_runs(const std::map<std::string, ShapeInfo>& shapes, CampaignData& data) {
    for (auto& [label, info] : shapes) data.shapes.push_back(info);
    std::sort(data.shapes.begin(), data.shapes.end(), [](const ShapeInfo& a, const ShapeInfo& b) {
        return std::tie(a.aspect_ratio, a.label) < std::tie(b.aspect_ratio, b.label);
    });
    std::stable_sort(data.runs.begin(), data.runs.end(), [](const RunData& a, const RunData& b) {
        if (a.point < b.point || b.point < a.point) return a.point < b.point;
        return a.in_run_analysis && !b.in_run_analysis;  // of one point, the in-run one first
    });
    std::vector<RunData> kept;
    for (RunData& run : data.runs) {
        if (!kept.empty() && !(kept.back().point < run.point) && !(run.point < kept.back().point))
            data.superseded_runs.push_back(run.task_id);
        else
            kept.push_back(std::move(run));
    }
    data.runs = std::move(kept);
}

}  // namespace

const db::Artifact* RunData::artifact(const std::string& kind) const {
    for (const db::Artifact& a : artifacts)
        if (a.kind == kind) return &a;
    return nullptr;
}

const ShapeInfo* CampaignData::shape(const std::string& label) const {
    for (const ShapeInfo& s : shapes)
        if (s.label == label) return &s;
    return nullptr;
}

double normalized_parameter(double value) { return std::round(value * 1e6) / 1e6; }

ShapeInfo shape_from_params(const std::string& label, double aspect_ratio, const nlohmann::json& params) {
    ShapeInfo s;
    s.label = label;
    s.aspect_ratio = aspect_ratio;
    const nlohmann::json* p = particles_section(params);
    std::string kind;
    if (p && p->contains("shape") && (*p)["shape"].is_string()) kind = (*p)["shape"].get<std::string>();
    s.is_sphere = kind.empty() ? aspect_ratio <= 1.0 + 1e-9 : kind == "sphere";
    s.density = number_or(p, "density", 620.0);
    if (s.is_sphere) {
        s.d_mm = 1e3 * number_or(p, "diameter", 0.0099);
        s.length_mm = s.d_mm;
        s.aspect_ratio = 1.0;
    } else {
        s.length_mm = 1e3 * number_or(p, "length", 0.020);
        const double ratio = number_or(p, "aspect_ratio", aspect_ratio);
        s.aspect_ratio = ratio;
        s.d_mm = s.length_mm / ratio;
    }
    const double d = 1e-3 * s.d_mm, a = 1e-3 * (s.length_mm - s.d_mm);
    s.d_star_mm = 1e3 * silo::spherocylinder_properties(d, std::max(a, 0.0), s.density).equivalent_diameter;
    s.silo_diameter_mm = 1e3 * number_or(silo_section(params), "diameter", 0.19);
    return s;
}

CampaignData load_campaign(const fs::path& dir_or_database) {
    CampaignData data;
    locate_database(dir_or_database, data);
    db::CampaignDb database = db::CampaignDb::open(data.database);
    db::Connection& connection = database.connection();
    // One snapshot for every query: workers may commit while the report reads.
    db::Transaction snapshot(connection, db::Transaction::Mode::deferred);
    read_campaign_name(connection, data);
    RunIndex run_index;
    const std::map<std::string, ShapeInfo> shapes = read_tasks(connection, data, run_index);
    read_run_records(connection, data, run_index);
    snapshot.commit();
    order_shapes_and_runs(shapes, data);
    return data;
}

}  // namespace silo::reports
