#include "campaign/campaign_file.hpp"

#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <functional>
#include <set>
#include <type_traits>

#include "campaign/layout.hpp"
#include "db/sha256.hpp"
#include "engine/core/config.hpp"
#include "engine/core/names.hpp"
#include "engine/io/json_input.hpp"

namespace silo::campaign {
namespace {

using nlohmann::json;

// Validation keeps going after a problem so that one pass reports all of them; the list is
// capped because one mistake in `base` can repeat in every run.
constexpr std::size_t kMaxProblems = 20;

// parse_run_config checks that a discharge's initial state exists. At planning time the fill
// has not run yet, so validation points it at a file that always exists; the real path is
// filled in when the task runs (simulate_config_of).
constexpr const char* kInitialStateStandIn = "/dev/null";

class Problems {
public:
    void add(std::string problem) {
        if (seen_.insert(problem).second) list_.push_back(std::move(problem));
    }
    bool empty() const { return list_.empty(); }
    [[noreturn]] void throw_all() const { throw CampaignError(list_); }

private:
    std::vector<std::string> list_;
    std::set<std::string> seen_;
};

std::string quoted(const std::string& field) { return "'" + printable(field, 200) + "'"; }

// A value quoted in a message: as JSON, non-ASCII escaped, long text cut.
std::string shown(const json& v) {
    return printable(v.dump(-1, ' ', true, json::error_handler_t::replace), 120);
}

std::string number_text(double value) {
    char text[32];
    const auto [end, ec] = std::to_chars(text, text + sizeof text, value);
    return ec == std::errc() ? std::string(text, end) : std::string("?");
}

std::string join(const std::vector<std::string>& items) {
    std::string out;
    for (const auto& item : items) out += (out.empty() ? "" : ", ") + item;
    return out;
}

// Unknown keys are the commonest mistake (a typo silently ignored would run the wrong physics).
bool check_object(const json& j, const std::string& field, const std::vector<std::string>& allowed,
                  Problems& problems) {
    if (!j.is_object()) {
        problems.add("campaign: " + quoted(field) + " = " + shown(j) + ": must be a JSON object");
        return false;
    }
    for (auto it = j.begin(); it != j.end(); ++it) {
        bool known = false;
        for (const auto& key : allowed) known = known || key == it.key();
        if (!known)
            problems.add("campaign: unknown key " +
                         quoted(field.empty() ? it.key() : field + "." + it.key()) +
                         " (allowed here: " + join(allowed) + ")");
    }
    return true;
}

std::string child(const std::string& parent, const std::string& key) {
    return parent.empty() ? key : parent + "." + key;
}

// ---- Reading the pieces -------------------------------------------------------------------------

struct NumberList {
    std::vector<double> values;
    std::string field;  // where they came from, for messages: "matrix.orifice_mm"
};

struct SeedList {
    std::vector<std::uint64_t> values;
    std::string field;
};

NumberList read_number_list(const json& j, const std::string& field, double minimum,
                            bool minimum_allowed, const std::string& unit, Problems& problems) {
    NumberList list{{}, field};
    if (!j.is_array() || j.empty()) {
        problems.add("campaign: " + quoted(field) + " = " + shown(j) +
                     ": must be a non-empty array of numbers (" + unit + ")");
        return list;
    }
    for (std::size_t k = 0; k < j.size(); ++k) {
        const std::string item = field + "[" + std::to_string(k) + "]";
        const json& v = j[k];
        if (!v.is_number()) {
            problems.add("campaign: " + quoted(item) + " = " + shown(v) + ": must be a number (" +
                         unit + ")");
            continue;
        }
        const double x = v.get<double>();
        if (!std::isfinite(x) || x < minimum || (!minimum_allowed && x == minimum)) {
            problems.add("campaign: " + quoted(item) + " = " + shown(v) + ": must be " +
                         (minimum_allowed ? ">= " : "> ") + number_text(minimum) + " (" + unit + ")");
            continue;
        }
        for (std::size_t e = 0; e < list.values.size(); ++e)
            if (list.values[e] == x)
                problems.add("campaign: " + quoted(item) + " = " + shown(v) +
                             ": appears twice in " + quoted(field) + " (a duplicate run)");
        list.values.push_back(x);
    }
    return list;
}

SeedList read_seed_list(const json& j, const std::string& field, Problems& problems) {
    SeedList list{{}, field};
    if (!j.is_array() || j.empty()) {
        problems.add("campaign: " + quoted(field) + " = " + shown(j) +
                     ": must be a non-empty array of non-negative integers");
        return list;
    }
    for (std::size_t k = 0; k < j.size(); ++k) {
        const std::string item = field + "[" + std::to_string(k) + "]";
        if (!j[k].is_number_unsigned() || j[k].get<std::uint64_t>() > kMaxSeed) {
            problems.add("campaign: " + quoted(item) + " = " + shown(j[k]) +
                         ": must be an integer in [0, " + std::to_string(kMaxSeed) + "]");
            continue;
        }
        const auto seed = j[k].get<std::uint64_t>();
        for (auto s : list.values)
            if (s == seed)
                problems.add("campaign: " + quoted(item) + " = " + shown(j[k]) +
                             ": appears twice in " + quoted(field) + " (a duplicate run)");
        list.values.push_back(seed);
    }
    return list;
}

struct Matrix {
    NumberList orifice_mm, rotation_hz;
    SeedList seeds;
};

// Reads `matrix` objects; `fallback` supplies what a shape's own matrix leaves out.
Matrix read_matrix(const json& j, const std::string& field, const Matrix* fallback,
                   Problems& problems) {
    Matrix m;
    if (fallback) m = *fallback;
    if (!check_object(j, field, {"orifice_mm", "rotation_hz", "seeds"}, problems)) return m;
    auto need = [&](const char* key) {
        if (fallback || j.contains(key)) return true;
        problems.add("campaign: " + quoted(child(field, key)) + " is required");
        return false;
    };
    if (need("orifice_mm") && j.contains("orifice_mm"))
        m.orifice_mm = read_number_list(j["orifice_mm"], child(field, "orifice_mm"), 0.0, false,
                                        "orifice diameters in mm", problems);
    if (need("rotation_hz") && j.contains("rotation_hz"))
        m.rotation_hz = read_number_list(j["rotation_hz"], child(field, "rotation_hz"), 0.0, true,
                                         "bottom rotation frequencies in Hz", problems);
    if (need("seeds") && j.contains("seeds"))
        m.seeds = read_seed_list(j["seeds"], child(field, "seeds"), problems);
    return m;
}

// Run parameters the campaign sets itself; a fragment that sets them would be overridden
// silently, so it is an error instead.
struct Reserved {
    const char* path;
    const char* why;
};
constexpr Reserved kReserved[] = {
    {"name", "the campaign names every run after its task"},
    {"protocol", "the campaign makes one fill per shape and seed and one discharge per D and f"},
    {"seed", "seeds come from 'matrix.seeds'"},
    {"silo.orifice_diameter", "orifice diameters come from 'matrix.orifice_mm'"},
    {"silo.rotation_hz", "rotation frequencies come from 'matrix.rotation_hz'"},
    {"discharge.initial_state", "a discharge starts from the final state of its fill"},
};

const json* find_path(const json& j, const std::string& dotted) {
    const json* node = &j;
    std::size_t begin = 0;
    while (true) {
        const std::size_t dot = dotted.find('.', begin);
        const std::string key = dotted.substr(begin, dot == std::string::npos ? dotted.npos : dot - begin);
        if (!node->is_object()) return nullptr;
        auto it = node->find(key);
        if (it == node->end()) return nullptr;
        node = &*it;
        if (dot == std::string::npos) return node;
        begin = dot + 1;
    }
}

// A fragment of a run config (base, fill_runs, ...); its contents are checked by
// parse_run_config once merged, here only what the campaign reserves.
void check_fragment(const json& j, const std::string& field, bool kind_specific, Problems& problems) {
    if (!j.is_object()) {
        problems.add("campaign: " + quoted(field) + " = " + shown(j) +
                     ": must be a JSON object of run parameters (see docs/campaign.md)");
        return;
    }
    for (const Reserved& r : kReserved)
        if (find_path(j, r.path))
            problems.add("campaign: " + quoted(child(field, r.path)) + " must not be set: " + r.why);
    if (kind_specific) {
        // A discharge continues its fill's packing: the particles and the silo must be the same.
        if (j.contains("particles"))
            problems.add("campaign: " + quoted(child(field, "particles")) +
                         " must not be set here: a fill and its discharges share their particles; "
                         "set them in 'base' or in the shape");
        if (find_path(j, "silo.diameter"))
            problems.add("campaign: " + quoted(child(field, "silo.diameter")) +
                         " must not be set here: a fill and its discharges share their silo; "
                         "set it in 'base' or in the shape's 'base'");
    }
}

struct Shape {
    std::string label;
    std::string field;  // "shapes[2]"
    json particles = json::object();
    json base = json::object(), fill_runs = json::object(), discharge_runs = json::object();
    Matrix matrix;
};

// A shape label becomes the first part of every task label (and of report file names).
constexpr std::size_t kMaxShapeLabel = 40;
bool valid_label(const std::string& label) {
    return label.size() <= kMaxShapeLabel && !name_problem(label, NameRule::component);
}

AnalysisOptions read_analysis(const json& j, Problems& problems) {
    AnalysisOptions a;
    if (!check_object(j, "analysis", {"flow_rate", "orifice", "fields"}, problems)) return a;
    auto number = [&](const json& obj, const std::string& field, const char* key, double& out,
                      const std::function<bool(double)>& ok, const char* allowed) {
        if (!obj.contains(key)) return;
        const json& v = obj[key];
        if (!v.is_number() || !ok(v.get<double>()))
            problems.add("campaign: " + quoted(child(field, key)) + " = " + shown(v) + ": " + allowed);
        else
            out = v.get<double>();
    };
    auto integer = [&](const json& obj, const std::string& field, const char* key, auto& out,
                       long long minimum) {
        if (!obj.contains(key)) return;
        const json& v = obj[key];
        if (!v.is_number_integer() || v.get<long long>() < minimum)
            problems.add("campaign: " + quoted(child(field, key)) + " = " + shown(v) +
                         ": must be an integer >= " + std::to_string(minimum));
        else
            out = static_cast<std::remove_reference_t<decltype(out)>>(v.get<long long>());
    };
    if (j.contains("flow_rate")) {
        const json& f = j["flow_rate"];
        const std::string field = "analysis.flow_rate";
        if (check_object(f, field,
                         {"clog_gap_threshold", "start_mass_fraction", "end_mass_fraction",
                          "min_start_time", "max_end_time", "blocks", "min_exits"},
                         problems)) {
            auto positive = [](double x) { return x > 0 && std::isfinite(x); };
            auto fraction = [](double x) { return x >= 0 && x <= 1; };
            auto non_negative = [](double x) { return x >= 0 && std::isfinite(x); };
            number(f, field, "clog_gap_threshold", a.flow_rate.clog_gap_threshold, positive, "must be > 0 (s)");
            number(f, field, "start_mass_fraction", a.flow_rate.start_mass_fraction, fraction, "must be in [0, 1]");
            number(f, field, "end_mass_fraction", a.flow_rate.end_mass_fraction, fraction, "must be in [0, 1]");
            number(f, field, "min_start_time", a.flow_rate.min_start_time, non_negative, "must be >= 0 (s)");
            number(f, field, "max_end_time", a.flow_rate.max_end_time, positive, "must be > 0 (s)");
            integer(f, field, "blocks", a.flow_rate.blocks, 2);
            integer(f, field, "min_exits", a.flow_rate.min_exits, 1);
            if (a.flow_rate.start_mass_fraction >= a.flow_rate.end_mass_fraction)
                problems.add("campaign: 'analysis.flow_rate.start_mass_fraction' = " +
                             number_text(a.flow_rate.start_mass_fraction) +
                             ": must be below 'analysis.flow_rate.end_mass_fraction' = " +
                             number_text(a.flow_rate.end_mass_fraction));
        }
    }
    if (j.contains("orifice")) {
        const json& o = j["orifice"];
        const std::string field = "analysis.orifice";
        if (check_object(o, field, {"enabled", "height", "aeff_bins", "aeff_z_over_d_max"}, problems)) {
            if (o.contains("enabled")) {
                if (!o["enabled"].is_boolean())
                    problems.add("campaign: 'analysis.orifice.enabled' = " + shown(o["enabled"]) +
                                 ": must be true or false");
                else
                    a.orifice.enabled = o["enabled"].get<bool>();
            }
            auto positive = [](double x) { return x > 0 && std::isfinite(x); };
            number(o, field, "height", a.orifice.height, positive, "must be > 0 (m)");
            number(o, field, "aeff_z_over_d_max", a.orifice.aeff_z_over_d_max, positive, "must be > 0");
            integer(o, field, "aeff_bins", a.orifice.aeff_bins, 1);
        }
    }
    if (j.contains("fields")) {
        const json& f = j["fields"];
        const std::string field = "analysis.fields";
        if (check_object(f, field, {"enabled", "frames", "times", "half_width", "nr", "nz"}, problems)) {
            if (f.contains("enabled")) {
                if (!f["enabled"].is_boolean())
                    problems.add("campaign: 'analysis.fields.enabled' = " + shown(f["enabled"]) +
                                 ": must be true or false");
                else
                    a.fields.enabled = f["enabled"].get<bool>();
            }
            auto positive = [](double x) { return x > 0 && std::isfinite(x); };
            number(f, field, "half_width", a.fields.half_width, positive, "must be > 0 (s)");
            integer(f, field, "frames", a.fields.frames, 1);
            if (f.contains("times")) {
                // The paper's instants (e.g. 0.5, 2, 4 s), the same for every run of the campaign.
                const json& t = f["times"];
                bool ok = t.is_array() && !t.empty() && t.size() <= 50;
                std::vector<double> times;
                for (std::size_t k = 0; ok && k < t.size(); ++k) {
                    ok = t[k].is_number() && std::isfinite(t[k].get<double>()) && t[k].get<double>() >= 0 &&
                         (k == 0 || t[k].get<double>() > times.back());
                    if (ok) times.push_back(t[k].get<double>());
                }
                if (ok)
                    a.fields.times = times;
                else
                    problems.add("campaign: 'analysis.fields.times' = " + shown(t) +
                                 ": must be an increasing list of 1 to 50 times >= 0 (s since the discharge started)");
            }
            integer(f, field, "nr", a.fields.nr, 2);
            integer(f, field, "nz", a.fields.nz, 2);
        }
    }
    return a;
}

// ---- Resolving one run --------------------------------------------------------------------------

// Objects merge key by key, anything else is replaced: a later fragment changes only what it
// names.
void merge_into(json& target, const json& patch) {
    for (auto it = patch.begin(); it != patch.end(); ++it) {
        if (it.value().is_object() && target.contains(it.key()) && target[it.key()].is_object())
            merge_into(target[it.key()], it.value());
        else
            target[it.key()] = it.value();
    }
}

struct Fragment {
    std::string field;  // "shapes[1].base"
    const json* value;
};

// One run to put together: its shape's fragments and its point (the L/d is known once the
// run's config is resolved).
struct RunRequest {
    const Shape* shape;
    db::TaskKind kind;
    CampaignPoint point;
    std::size_t orifice_index = 0, rotation_index = 0;
};

// Turns a run-level error ("config: 'time.dt' = ...") into one that names the campaign field
// the value came from.
std::string campaign_problem(const std::string& config_error, const RunRequest& run,
                             const std::vector<Fragment>& fragments) {
    std::string message = config_error;
    if (message.rfind("config: ", 0) == 0) message = message.substr(8);
    const std::string what = "shape '" + run.shape->label + "', " +
                             std::string(db::to_string(run.kind)) + " runs";
    const auto open = config_error.find('\'');
    const auto close = open == std::string::npos ? open : config_error.find('\'', open + 1);
    if (close == std::string::npos) return "campaign: " + what + ": " + message;
    const std::string field = config_error.substr(open + 1, close - open - 1);

    if (run.kind == db::TaskKind::discharge && field == "silo.orifice_diameter")
        return "campaign: " +
               quoted(run.shape->matrix.orifice_mm.field + "[" + std::to_string(run.orifice_index) + "]") +
               " = " + number_text(run.point.orifice_mm) + " (mm, " + what + "): " + message;
    if (run.kind == db::TaskKind::discharge && field == "silo.rotation_hz")
        return "campaign: " +
               quoted(run.shape->matrix.rotation_hz.field + "[" + std::to_string(run.rotation_index) + "]") +
               " = " + number_text(run.point.rotation_hz) + " (Hz, " + what + "): " + message;
    // The highest-precedence fragment that sets the field is the one whose value was used.
    for (auto it = fragments.rbegin(); it != fragments.rend(); ++it) {
        if (find_path(*it->value, field))
            return "campaign: " + quoted(it->field + "." + field) + " (" + what + "): " + message;
    }
    return "campaign: " + what + ": " + message;
}

std::string task_label(const RunRequest& r) {
    const std::string seed = "s" + std::to_string(r.point.seed);
    if (r.kind == db::TaskKind::fill) return r.point.shape + "/fill/" + seed;
    return r.point.shape + "/D" + number_text(r.point.orifice_mm) + "/f" + number_text(r.point.rotation_hz) + "/" + seed;
}

// Builds, validates (parse_run_config) and writes out in full one run's config. Returns false
// after recording the problem.
bool resolve_run(const json& file, const RunRequest& r, json& resolved, double& aspect_ratio,
                 Problems& problems) {
    const Shape& shape = *r.shape;
    const bool fill = r.kind == db::TaskKind::fill;
    static const json empty = json::object();
    auto top = [&](const char* key) -> const json& { return file.contains(key) ? file[key] : empty; };
    const char* kind_key = fill ? "fill_runs" : "discharge_runs";
    // Precedence, lowest first.
    std::vector<Fragment> fragments = {
        {"base", &top("base")},
        {kind_key, &top(kind_key)},
        {shape.field + ".base", &shape.base},
        {shape.field + "." + kind_key, fill ? &shape.fill_runs : &shape.discharge_runs},
    };
    json cfg = json::object();
    for (const Fragment& f : fragments) merge_into(cfg, *f.value);
    json particles_patch = json{{"particles", shape.particles}};
    merge_into(cfg, particles_patch);
    fragments.push_back({shape.field, &particles_patch});  // "shapes[i].particles.count"

    // A fill never reads the discharge block and a discharge never reads the fill block (its
    // fill's id stands for it): leaving them out keeps, say, a change of clog_time from
    // renaming, and so re-running, every fill.
    cfg.erase(fill ? "discharge" : "fill");
    cfg["name"] = task_label(r);
    cfg["protocol"] = fill ? "fill" : "discharge";
    cfg["seed"] = static_cast<std::uint64_t>(r.point.seed);
    if (!fill) {
        cfg["silo"]["orifice_diameter"] = r.point.orifice_mm / 1000.0;  // division: the nearest double
        cfg["silo"]["rotation_hz"] = r.point.rotation_hz;
        cfg["discharge"]["initial_state"] = kInitialStateStandIn;
    }
    try {
        const RunConfig config = parse_run_config(cfg, ".");
        resolved = to_json(config);
        resolved["discharge"]["initial_state"] = "";
        aspect_ratio = config.particles.shape == ShapeKind::kSphere ? 1.0 : config.particles.aspect_ratio;
        return true;
    } catch (const ConfigError& e) {
        problems.add(campaign_problem(e.what(), r, fragments));
        return false;
    }
}

}  // namespace

// ---- Public -----------------------------------------------------------------------------------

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
    return {{"flow_rate", flow},
            {"orifice", {{"enabled", a.orifice.enabled},
                         {"height", a.orifice.height},
                         {"aeff_bins", a.orifice.aeff_bins},
                         {"aeff_z_over_d_max", a.orifice.aeff_z_over_d_max}}},
            {"fields", fields}};
}

AnalysisOptions analysis_options_from_json(const json& j) {
    Problems problems;
    AnalysisOptions a = read_analysis(j, problems);
    if (!problems.empty())
        throw std::invalid_argument("stored analysis options are not valid: " + j.dump());
    return a;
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

CampaignPlan plan_campaign(const json& file) {
    Problems problems;
    CampaignPlan plan;
    plan.source = file;
    if (!check_object(file, "",
                      {"name", "description", "base", "fill_runs", "discharge_runs", "shapes",
                       "matrix", "max_attempts", "analysis"},
                      problems))
        problems.throw_all();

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

    for (const char* key : {"base", "fill_runs", "discharge_runs"})
        if (file.contains(key)) check_fragment(file[key], key, std::string(key) != "base", problems);

    Matrix matrix;
    if (!file.contains("matrix"))
        problems.add("campaign: 'matrix' is required ({\"orifice_mm\": [...], \"rotation_hz\": [...], \"seeds\": [...]})");
    else
        matrix = read_matrix(file["matrix"], "matrix", nullptr, problems);

    const AnalysisOptions analysis =
        file.contains("analysis") ? read_analysis(file["analysis"], problems) : AnalysisOptions{};

    std::vector<Shape> shapes;
    if (!file.contains("shapes") || !file["shapes"].is_array() || file["shapes"].empty()) {
        problems.add("campaign: 'shapes' " +
                     std::string(file.contains("shapes") ? "= " + shown(file["shapes"]) + ": must be"
                                                         : "is required:") +
                     " a non-empty array of {\"label\": ..., \"particles\": {...}}");
    } else {
        std::set<std::string> labels;
        for (std::size_t k = 0; k < file["shapes"].size(); ++k) {
            const json& s = file["shapes"][k];
            Shape shape;
            shape.field = "shapes[" + std::to_string(k) + "]";
            shape.matrix = matrix;
            if (!check_object(s, shape.field,
                              {"label", "particles", "base", "fill_runs", "discharge_runs", "matrix"},
                              problems))
                continue;
            if (!s.contains("label") || !s["label"].is_string() ||
                !valid_label(s["label"].get<std::string>())) {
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
            if (s.contains("matrix"))
                shape.matrix = read_matrix(s["matrix"], shape.field + ".matrix", &matrix, problems);
            shapes.push_back(std::move(shape));
        }
    }
    // The structure must be sound before runs can be put together from it.
    if (!problems.empty()) problems.throw_all();

    const json analysis_json = to_json(analysis);
    std::vector<db::TaskSpec> fills, discharges;
    std::uint64_t max_seeds = 0;
    for (const Shape& s : shapes) max_seeds = std::max<std::uint64_t>(max_seeds, s.matrix.seeds.values.size());
    // Ordered so that the first results to arrive cover the whole matrix once (all of seed 1)
    // before the repeats.
    for (std::size_t seed_index = 0; seed_index < max_seeds; ++seed_index) {
        for (const Shape& shape : shapes) {
            if (seed_index >= shape.matrix.seeds.values.size()) continue;
            const std::uint64_t seed = shape.matrix.seeds.values[seed_index];
            // The seed was checked against kMaxSeed, the largest int64_t.
            const CampaignPoint fill_point{shape.label, 1.0, 0.0, 0.0, static_cast<int64_t>(seed)};
            RunRequest fill_run{&shape, db::TaskKind::fill, fill_point};
            json fill_resolved;
            double aspect_ratio = 1.0;
            if (!resolve_run(file, fill_run, fill_resolved, aspect_ratio, problems)) continue;
            db::TaskSpec fill;
            fill.kind = db::TaskKind::fill;
            fill.params = {{"kind", "fill"}, {"label", task_label(fill_run)}, {"run", fill_resolved}};
            fill.id = task_id_of(fill.params);
            fill.point = fill_point;
            fill.point.aspect_ratio = aspect_ratio;
            fill.max_attempts = max_attempts;
            fill.run_dir = layout::task_dir_relative(fill.id);
            for (std::size_t di = 0; di < shape.matrix.orifice_mm.values.size(); ++di) {
                for (std::size_t fi = 0; fi < shape.matrix.rotation_hz.values.size(); ++fi) {
                    CampaignPoint point = fill.point;
                    point.orifice_mm = shape.matrix.orifice_mm.values[di];
                    point.rotation_hz = shape.matrix.rotation_hz.values[fi];
                    RunRequest run{&shape, db::TaskKind::discharge, point, di, fi};
                    json resolved;
                    double ignored = 0;
                    if (!resolve_run(file, run, resolved, ignored, problems)) continue;
                    db::TaskSpec d;
                    d.kind = db::TaskKind::discharge;
                    d.params = {{"kind", "discharge"}, {"label", task_label(run)}, {"run", resolved},
                                {"analysis", analysis_json}, {"fill_task", fill.id}};
                    d.id = task_id_of(d.params);
                    d.point = point;
                    d.depends_on = fill.id;
                    d.max_attempts = max_attempts;
                    d.run_dir = layout::task_dir_relative(d.id);
                    discharges.push_back(std::move(d));
                }
            }
            fills.push_back(std::move(fill));
        }
    }
    if (!problems.empty()) problems.throw_all();

    plan.fills = static_cast<int>(fills.size());
    plan.discharges = static_cast<int>(discharges.size());
    plan.tasks = std::move(fills);
    plan.tasks.insert(plan.tasks.end(), std::make_move_iterator(discharges.begin()),
                      std::make_move_iterator(discharges.end()));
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
