// Putting one run of a campaign together: its fragments merged in order of precedence, its
// point set, the result validated by parse_run_config and written out in full; a run-level
// error traced back to the campaign field it came from.
#include "campaign/campaign_file_internal.hpp"
#include "engine/core/config.hpp"

namespace silo::campaign::campaign_file_internal {

namespace {

// parse_run_config checks that a discharge's initial state exists. At planning time the fill
// has not run yet, so validation points it at a file that always exists; the real path is
// filled in when the task runs (simulate_config_of).
constexpr const char* kInitialStateStandIn = "/dev/null";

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
               quoted(run.orifice_field) +
               " = " + number_text(run.point.orifice_mm) + " (mm, " + what + "): " + message;
    if (run.kind == db::TaskKind::discharge && field == "silo.rotation_hz")
        return "campaign: " +
               quoted(run.rotation_field) +
               " = " + number_text(run.point.rotation_hz) + " (Hz, " + what + "): " + message;
    // The highest-precedence fragment that sets the field is the one whose value was used.
    for (auto it = fragments.rbegin(); it != fragments.rend(); ++it) {
        if (find_path(*it->value, field))
            return "campaign: " + quoted(it->field + "." + field) + " (" + what + "): " + message;
    }
    return "campaign: " + what + ": " + message;
}

}  // namespace

std::string task_label(const RunRequest& r) {
    const std::string seed = "s" + std::to_string(r.point.seed);
    if (r.kind == db::TaskKind::fill) return r.point.shape + "/fill/" + seed;
    return r.point.shape + "/D" + number_text(r.point.orifice_mm) + "/f" + number_text(r.point.rotation_hz) + "/" + seed;
}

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
    if (!fill && r.block && !r.block->discharge_runs.empty())
        fragments.push_back({r.block->field + ".discharge_runs", &r.block->discharge_runs});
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

}  // namespace silo::campaign::campaign_file_internal
