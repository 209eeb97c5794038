// The campaign file as a whole (campaign_file.hpp): its validation and expansion into tasks,
// the stored form of the analysis options, task ids.
#include "campaign/campaign_file.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <set>
#include <stdexcept>

#include "campaign/campaign_file_internal.hpp"
#include "campaign/layout.hpp"
#include "db/sha256.hpp"
#include "engine/core/json_input.hpp"
#include "engine/core/names.hpp"

namespace silo::campaign {

using nlohmann::json;
using namespace campaign_file_internal;

CampaignError::CampaignError(std::vector<std::string> problems)
    : std::runtime_error([&] {
          std::string text;
          const std::size_t shown = std::min(problems.size(), kMaxProblems);
          for (std::size_t k = 0; k < shown; ++k) text += (k ? "\n" : "") + problems[k];
          if (problems.size() > shown)
              text += "\n(and " + std::to_string(problems.size() - shown) + " more problems)";
          return text;
      }()),
      problems_(std::move(problems)) {}

json to_json(const AnalysisOptions& a) {
    json flow = {{"clog_gap_threshold", a.flow_rate.clog_gap_threshold},
                 {"start_mass_fraction", a.flow_rate.start_mass_fraction},
                 {"end_mass_fraction", a.flow_rate.end_mass_fraction},
                 {"min_start_time", a.flow_rate.min_start_time},
                 {"blocks", a.flow_rate.blocks},
                 {"min_exits", a.flow_rate.min_exits}};
    // JSON has no infinity: an open end is written as the key's absence.
    if (std::isfinite(a.flow_rate.max_end_time)) flow["max_end_time"] = a.flow_rate.max_end_time;
    json fields = {{"enabled", a.fields.enabled},
                   {"frames", a.fields.frames},
                   {"half_width", a.fields.half_width},
                   {"nr", a.fields.nr},
                   {"nz", a.fields.nz}};
    if (!a.fields.times.empty()) fields["times"] = a.fields.times;  // absent: the frames spread evenly
    json out = {{"flow_rate", flow},
                {"orifice", {{"enabled", a.orifice.enabled},
                             {"height", a.orifice.height},
                             {"aeff_bins", a.orifice.aeff_bins},
                             {"aeff_z_over_d_max", a.orifice.aeff_z_over_d_max}}},
                {"fields", fields}};
    // Absent when off: the stored analysis options, and so the discharges' ids, are then those
    // of a campaign file from before the key.
    if (a.in_run.enabled) out["in_run"] = {{"interval", a.in_run.interval}};
    return out;
}

namespace {

// The analysis block, its "in_run" part read here (the rest by read_analysis).
AnalysisOptions read_analysis_block(const json& j, Problems& problems) {
    if (!j.is_object() || !j.contains("in_run")) return read_analysis(j, problems);
    json rest = j;
    rest.erase("in_run");
    AnalysisOptions a = read_analysis(rest, problems);
    const json& r = j["in_run"];
    if (!check_object(r, "analysis.in_run", {"enabled", "interval"}, problems)) return a;
    a.in_run.enabled = true;
    if (r.contains("enabled")) {
        if (!r["enabled"].is_boolean())
            problems.add("campaign: 'analysis.in_run.enabled' = " + shown(r["enabled"]) + ": must be true or false");
        else
            a.in_run.enabled = r["enabled"].get<bool>();
    }
    if (r.contains("interval")) {
        const json& v = r["interval"];
        if (!v.is_number() || !(v.get<double>() > 0) || !std::isfinite(v.get<double>()))
            problems.add("campaign: 'analysis.in_run.interval' = " + shown(v) + ": must be > 0 (s)");
        else
            a.in_run.interval = v.get<double>();
    }
    return a;
}

// Objects merge key by key, anything else is replaced (as the run fragments merge).
void overlay(json& target, const json& patch) {
    for (auto it = patch.begin(); it != patch.end(); ++it) {
        if (it.value().is_object() && target.contains(it.key()) && target[it.key()].is_object())
            overlay(target[it.key()], it.value());
        else
            target[it.key()] = it.value();
    }
}

// The run config's "analysis" block of a discharge (engine/core/config.hpp, AnalysisConfig).
json run_analysis_block(const AnalysisOptions& a) {
    json block = {{"interval", a.in_run.interval},
            {"orifice", {{"height", a.orifice.height},
                         {"aeff_bins", a.orifice.aeff_bins},
                         {"aeff_z_over_d_max", a.orifice.aeff_z_over_d_max}}},
            {"fields", {{"times", a.fields.times},
                        {"half_width", a.fields.half_width},
                        {"nr", a.fields.nr},
                        {"nz", a.fields.nz}}}};
    // The evenly spread frames (without times) as many as the snapshot path makes; named only
    // when not the run config's default, so that the tasks of a file without the key keep their ids.
    if (a.fields.frames != 3) block["fields"]["frames"] = a.fields.frames;
    return block;
}

}  // namespace

AnalysisOptions analysis_options_from_json(const json& j) {
    Problems problems;
    AnalysisOptions a = read_analysis_block(j, problems);
    if (!problems.empty())
        throw std::invalid_argument("stored analysis options are not valid: " + j.dump());
    return a;
}

// A discharge's stop on precision measures Q as the analysis will (the run ends on the Q the
// database gets): its window, blocks and clog rule must be the campaign's analysis.flow_rate.
static void check_precision_window(const json& run, const json& analysis, const std::string& label, Problems& problems) {
    const json* precision = find_path(run, "discharge.precision");
    if (!precision) return;
    const json& flow = analysis.at("flow_rate");
    for (const char* key : {"start_mass_fraction", "blocks", "clog_gap_threshold"}) {
        if (precision->at(key).get<double>() == flow.at(key).get<double>()) continue;
        problems.add("campaign: 'discharge.precision." + std::string(key) + "' = " + shown(precision->at(key)) +
                     " (run " + label + ") differs from 'analysis.flow_rate." + key + "' = " + shown(flow.at(key)) +
                     ": the stop on precision measures Q over the analysis's own window");
    }
}

std::string task_id_of(const json& params) {
    // json objects keep their keys sorted, so dump() is canonical; doubles print as the
    // shortest text that reads back exactly.
    return db::sha256_hex("silo-task-v1\n" + params.dump()).substr(0, 16);
}

json simulate_config_of(const db::Task& task) {
    json config = task.params.at("run");
    if (task.kind == db::TaskKind::discharge)
        config["discharge"]["initial_state"] =
            layout::fill_state_from_task_dir(task.params.at("fill_task").get<std::string>());
    return config;
}

namespace {

// The campaign's name and description; max_attempts (3 where not given).
int read_header(const json& file, CampaignPlan& plan, Problems& problems) {
    if (!file.contains("name"))
        problems.add("campaign: 'name' is required (a short name for the campaign)");
    else if (!file["name"].is_string())
        problems.add("campaign: 'name' = " + shown(file["name"]) + ": must be a string");
    else if (auto problem = name_problem(file["name"].get<std::string>(), NameRule::component))
        // The name becomes Slurm job names and a line of every sbatch script.
        problems.add("campaign: 'name' = " + shown(file["name"]) + ": " + *problem);
    else
        plan.name = file["name"].get<std::string>();
    if (file.contains("description") && !file["description"].is_string())
        problems.add("campaign: 'description' = " + shown(file["description"]) + ": must be a string");

    int max_attempts = 3;
    if (file.contains("max_attempts")) {
        const json& v = file["max_attempts"];
        if (!v.is_number_integer() || v.get<long long>() < 1 || v.get<long long>() > 1000)
            problems.add("campaign: 'max_attempts' = " + shown(v) + ": must be an integer in [1, 1000]");
        else
            max_attempts = v.get<int>();
    }
    return max_attempts;
}

// shapes[k]; nothing where it is not an object of the known keys. `labels`: those seen so far.
std::optional<Shape> read_shape(const json& s, std::size_t k, const Matrix& matrix, std::set<std::string>& labels,
                                Problems& problems) {
    Shape shape;
    shape.field = "shapes[" + std::to_string(k) + "]";
    shape.matrix = matrix;
    if (!check_object(s, shape.field, {"label", "particles", "base", "fill_runs", "discharge_runs", "matrix"},
                      problems))
        return std::nullopt;
    if (!s.contains("label") || !s["label"].is_string() || !valid_label(s["label"].get<std::string>())) {
        problems.add("campaign: " + quoted(shape.field + ".label") + " = " +
                     (s.contains("label") ? shown(s["label"]) : std::string("(missing)")) +
                     ": must be 1 to 40 letters, digits, '-', '_' or '.', starting with a letter or digit");
    } else {
        shape.label = s["label"].get<std::string>();
        if (!labels.insert(shape.label).second)
            problems.add("campaign: " + quoted(shape.field + ".label") + " = \"" + shape.label +
                         "\": another shape has the same label");
    }
    if (!s.contains("particles") || !s["particles"].is_object()) {
        problems.add("campaign: " + quoted(shape.field + ".particles") +
                     " is required: an object with at least \"shape\" (sphere or spherocylinder)");
    } else {
        shape.particles = s["particles"];
        if (!shape.particles.contains("shape"))
            problems.add("campaign: " + quoted(shape.field + ".particles.shape") +
                         " is required (\"sphere\" or \"spherocylinder\")");
    }
    if (s.contains("base")) {
        check_fragment(s["base"], shape.field + ".base", false, problems);
        if (s["base"].is_object()) shape.base = s["base"];
    }
    for (const char* key : {"fill_runs", "discharge_runs"}) {
        if (!s.contains(key)) continue;
        check_fragment(s[key], shape.field + "." + key, true, problems);
        if (s[key].is_object()) (std::string(key) == "fill_runs" ? shape.fill_runs : shape.discharge_runs) = s[key];
    }
    if (s.contains("matrix")) shape.matrix = read_matrix(s["matrix"], shape.field + ".matrix", &matrix, problems);
    return shape;
}

std::vector<Shape> read_shapes(const json& file, const Matrix& matrix, Problems& problems) {
    std::vector<Shape> shapes;
    if (!file.contains("shapes") || !file["shapes"].is_array() || file["shapes"].empty()) {
        problems.add("campaign: 'shapes' " +
                     std::string(file.contains("shapes") ? "= " + shown(file["shapes"]) + ": must be"
                                                         : "is required:") +
                     " a non-empty array of {\"label\": ..., \"particles\": {...}}");
        return shapes;
    }
    std::set<std::string> labels;
    for (std::size_t k = 0; k < file["shapes"].size(); ++k)
        if (std::optional<Shape> shape = read_shape(file["shapes"][k], k, matrix, labels, problems))
            shapes.push_back(std::move(*shape));
    return shapes;
}

// What the tasks are put together from, besides the file and its shapes.
struct Expansion {
    const json& file;
    // The file with the in-run analysis as the discharges' lowest-precedence fragment, validated
    // with the rest of the run (parse_run_config).
    json discharge_file;
    json analysis_json;
    int max_attempts = 3;
    std::vector<db::TaskSpec> fills, discharges;
};

Expansion start_expansion(const json& file, const AnalysisOptions& analysis, int max_attempts) {
    Expansion e{file, file, to_json(analysis), max_attempts, {}, {}};
    if (analysis.in_run.enabled && (!file.contains("discharge_runs") || file["discharge_runs"].is_object())) {
        json block = {{"analysis", run_analysis_block(analysis)}};
        if (file.contains("discharge_runs")) overlay(block, file["discharge_runs"]);
        e.discharge_file["discharge_runs"] = block;
    }
    return e;
}

// The fill of `shape` with `seed` and the discharges from it, one per point of its matrix.
void expand_fill(Expansion& e, const Shape& shape, std::uint64_t seed, Problems& problems) {
    const CampaignPoint fill_point{shape.label, 1.0, 0.0, 0.0, static_cast<int64_t>(seed)};
    RunRequest fill_run{&shape, db::TaskKind::fill, fill_point};
    json fill_resolved;
    double aspect_ratio = 1.0;
    if (!resolve_run(e.file, fill_run, fill_resolved, aspect_ratio, problems)) return;
    db::TaskSpec fill;
    fill.kind = db::TaskKind::fill;
    fill.params = {{"kind", "fill"}, {"label", task_label(fill_run)}, {"run", fill_resolved}};
    fill.id = task_id_of(fill.params);
    fill.point = fill_point;
    fill.point.aspect_ratio = aspect_ratio;
    fill.max_attempts = e.max_attempts;
    fill.run_dir = layout::task_dir_relative(fill.id);
    for (const MatrixPoint& mp : matrix_points(shape.matrix, seed)) {
        CampaignPoint point = fill.point;
        point.orifice_mm = mp.orifice_mm;
        point.rotation_hz = mp.rotation_hz;
        RunRequest run{&shape, db::TaskKind::discharge, point, mp.orifice_field, mp.rotation_field, mp.block};
        json resolved;
        double ignored = 0;
        if (!resolve_run(e.discharge_file, run, resolved, ignored, problems)) continue;
        check_precision_window(resolved, e.analysis_json, task_label(run), problems);
        db::TaskSpec d;
        d.kind = db::TaskKind::discharge;
        d.params = {{"kind", "discharge"}, {"label", task_label(run)}, {"run", resolved},
                    {"analysis", e.analysis_json}, {"fill_task", fill.id}};
        d.id = task_id_of(d.params);
        d.point = point;
        d.depends_on = fill.id;
        d.max_attempts = e.max_attempts;
        d.run_dir = layout::task_dir_relative(d.id);
        e.discharges.push_back(std::move(d));
    }
    e.fills.push_back(std::move(fill));
}

}  // namespace

CampaignPlan plan_campaign(const json& file) {
    Problems problems;
    CampaignPlan plan;
    plan.source = file;
    if (!check_object(file, "",
                      {"name", "description", "base", "fill_runs", "discharge_runs", "shapes",
                       "matrix", "max_attempts", "analysis"},
                      problems))
        problems.throw_all();
    const int max_attempts = read_header(file, plan, problems);
    for (const char* key : {"base", "fill_runs", "discharge_runs"})
        if (file.contains(key)) check_fragment(file[key], key, std::string(key) != "base", problems);
    Matrix matrix;
    if (!file.contains("matrix"))
        problems.add("campaign: 'matrix' is required ({\"orifice_mm\": [...], \"rotation_hz\": [...], \"seeds\": [...]})");
    else
        matrix = read_matrix(file["matrix"], "matrix", nullptr, problems);
    const AnalysisOptions analysis =
        file.contains("analysis") ? read_analysis_block(file["analysis"], problems) : AnalysisOptions{};
    const std::vector<Shape> shapes = read_shapes(file, matrix, problems);
    // The structure must be sound before runs can be put together from it.
    if (!problems.empty()) problems.throw_all();
    constexpr std::size_t kRunsShownAtMost = std::size_t{1} << 50;  // no overflow however many shapes
    std::size_t runs = 0;
    for (const Shape& s : shapes) runs = std::min(runs + matrix_runs_bound(s.matrix), kRunsShownAtMost);
    if (runs > kMaxCampaignRuns)
        problems.add("campaign: 'matrix' (with the shapes' own) expands to " + std::to_string(runs) + " runs over " +
                     std::to_string(shapes.size()) + " shapes, at most " + std::to_string(kMaxCampaignRuns));
    if (!problems.empty()) problems.throw_all();

    Expansion e = start_expansion(file, analysis, max_attempts);
    std::vector<std::vector<std::uint64_t>> shape_seeds;
    std::size_t max_seeds = 0;
    for (const Shape& s : shapes) {
        shape_seeds.push_back(matrix_seeds(s.matrix));
        max_seeds = std::max(max_seeds, shape_seeds.back().size());
    }
    // Ordered so that the first results to arrive cover the whole matrix once (all of seed 1)
    // before the repeats.
    for (std::size_t seed_index = 0; seed_index < max_seeds; ++seed_index)
        for (std::size_t si = 0; si < shapes.size(); ++si)
            if (seed_index < shape_seeds[si].size()) expand_fill(e, shapes[si], shape_seeds[si][seed_index], problems);
    if (!problems.empty()) problems.throw_all();

    plan.fills = static_cast<int>(e.fills.size());
    plan.discharges = static_cast<int>(e.discharges.size());
    plan.tasks = std::move(e.fills);
    plan.tasks.insert(plan.tasks.end(), std::make_move_iterator(e.discharges.begin()),
                      std::make_move_iterator(e.discharges.end()));
    return plan;
}

CampaignPlan load_campaign_file(const std::filesystem::path& path) {
    json file;
    try {
        file = read_json_strictly(path);
    } catch (const JsonInputError& e) {
        throw CampaignError({"campaign: '" + printable(path.string(), 200) + "' is not valid JSON: " + e.what()});
    }
    return plan_campaign(file);
}

}  // namespace silo::campaign
