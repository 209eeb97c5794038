// The Slurm files' shared pieces (slurm_internal.hpp): running sbatch / squeue / sacct /
// scontrol, tasks and results as JSON, jobs.json.

#include <sys/wait.h>

#include <cstring>
#include <optional>

#include "campaign/layout.hpp"
#include "campaign/slurm.hpp"
#include "campaign/slurm_internal.hpp"
#include "engine/io/json_file.hpp"
#include "process/child_process.hpp"

namespace silo::campaign::slurm {
namespace fs = std::filesystem;
using nlohmann::json;

void write_atomically(const fs::path& path, const std::string& text) {
    write_text_atomically(path, text, Durability::to_disk);
}

// ---- Running programs (argv arrays, no shell) -------------------------------------------------

bool Captured::ok() const { return started && WIFEXITED(status) && WEXITSTATUS(status) == 0; }

Captured run_program(const std::vector<std::string>& argv) {
    Captured c;
    try {
        static_cast<ChildOutputText&>(c) = run_to_end(captured_command(argv));
        c.started = true;
    } catch (const ChildNotStarted& e) {
        c.err = "cannot run " + argv[0] + ": " + std::strerror(e.error());
    } catch (const std::exception& e) {  // /dev/null could not be opened
        c.err = "cannot run " + argv[0] + ": " + e.what();
    }
    return c;
}

std::string trim(std::string s) {
    const auto b = s.find_first_not_of(" \t\r\n");
    if (b == std::string::npos) return "";
    const auto e = s.find_last_not_of(" \t\r\n");
    return s.substr(b, e - b + 1);
}

// ---- Tasks ----------------------------------------------------------------------------------

json task_to_json(const db::Task& t) {
    json j = {{"id", t.id}, {"kind", std::string(db::to_string(t.kind))}, {"params", t.params}};
    if (t.depends_on) j["depends_on"] = *t.depends_on;
    return j;
}

db::Task task_from_json(const json& j) {
    db::Task t;
    t.id = campaign::layout::checked_task_id(j.at("id").get<std::string>());
    t.kind = db::task_kind_from_string(j.at("kind").get<std::string>());
    t.params = j.at("params");
    if (j.contains("depends_on")) t.depends_on = campaign::layout::checked_task_id(j["depends_on"].get<std::string>());
    return t;
}

namespace {
template <class T>
void put(json& j, const char* key, const std::optional<T>& v) {
    if (v) j[key] = *v;
}
template <class T>
void get(const json& j, const char* key, std::optional<T>& v) {
    if (j.contains(key) && !j[key].is_null()) v = j[key].get<T>();
}
}  // namespace

json output_to_json(const db::TaskOutput& o) {
    const db::ResultRecord& r = o.result;
    json res = json::object();
    put(res, "q_kg_s", r.q_kg_s);
    put(res, "q_err_kg_s", r.q_err_kg_s);
    put(res, "q_particles_s", r.q_particles_s);
    put(res, "window_begin", r.window_begin);
    put(res, "window_end", r.window_end);
    put(res, "excluded_time", r.excluded_time);
    put(res, "clog_count", r.clog_count);
    put(res, "flowing_fraction", r.flowing_fraction);
    put(res, "exits", r.exits);
    put(res, "classification", r.classification);
    put(res, "wall_time_s", r.wall_time_s);
    put(res, "particle_steps_per_s", r.particle_steps_per_s);
    res["json"] = r.json;
    json j = {{"result", res}, {"orifice_averages", json::array()}, {"aeff_profile", json::array()},
              {"artifacts", json::array()}};
    for (const auto& a : o.orifice_averages) {
        json e = {{"quantity", a.quantity}, {"value", a.value}};
        put(e, "error", a.error);
        j["orifice_averages"].push_back(e);
    }
    for (const auto& p : o.aeff_profile)
        j["aeff_profile"].push_back({{"z_over_d", p.z_over_d}, {"a_eff_over_g", p.a_eff_over_g}, {"count", p.count}});
    for (const auto& a : o.artifacts)
        j["artifacts"].push_back({{"kind", a.kind}, {"path", a.path}, {"size_bytes", a.size_bytes}, {"sha256", a.sha256}});
    return j;
}

db::TaskOutput output_from_json(const json& j) {
    db::TaskOutput o;
    const json& res = j.at("result");
    db::ResultRecord& r = o.result;
    get(res, "q_kg_s", r.q_kg_s);
    get(res, "q_err_kg_s", r.q_err_kg_s);
    get(res, "q_particles_s", r.q_particles_s);
    get(res, "window_begin", r.window_begin);
    get(res, "window_end", r.window_end);
    get(res, "excluded_time", r.excluded_time);
    get(res, "clog_count", r.clog_count);
    get(res, "flowing_fraction", r.flowing_fraction);
    get(res, "exits", r.exits);
    get(res, "classification", r.classification);
    get(res, "wall_time_s", r.wall_time_s);
    get(res, "particle_steps_per_s", r.particle_steps_per_s);
    r.json = res.value("json", json::object());
    for (const auto& e : j.at("orifice_averages")) {
        db::OrificeAverage a;
        a.quantity = e.at("quantity").get<std::string>();
        a.value = e.at("value").get<double>();
        get(e, "error", a.error);
        o.orifice_averages.push_back(a);
    }
    for (const auto& e : j.at("aeff_profile"))
        o.aeff_profile.push_back({e.at("z_over_d").get<double>(), e.at("a_eff_over_g").get<double>(),
                                  e.at("count").get<int64_t>()});
    for (const auto& e : j.at("artifacts"))
        o.artifacts.push_back({e.at("kind").get<std::string>(), e.at("path").get<std::string>(),
                               e.at("size_bytes").get<int64_t>(), e.at("sha256").get<std::string>()});
    return o;
}

// ---- jobs.json --------------------------------------------------------------------------------

json load_jobs(const fs::path& dir) {
    auto j = read_json_file(layout::jobs(dir));
    if (!j || !j->contains("submissions")) return json{{"submissions", json::array()}};
    return *j;
}

void save_jobs(const fs::path& dir, const json& jobs) { write_atomically(layout::jobs(dir), jobs.dump(2) + "\n"); }

std::map<std::string, std::string> tasks_in_flight(const json& jobs) {
    std::map<std::string, std::string> in_flight;  // task -> job id
    for (const auto& s : jobs["submissions"])
        for (const auto& [index, e] : s["elements"].items())
            if (e.value("state", "") == "submitted") in_flight[e.at("task").get<std::string>()] = s.at("job_id").get<std::string>();
    return in_flight;
}

std::string array_index_of(const std::string& key) { return key.substr(0, key.find('/')); }

int next_array_number(const fs::path& dir) {
    int n = 1;
    while (fs::exists(layout::script(dir, n)) || fs::exists(layout::manifest(dir, n))) ++n;
    return n;
}

}  // namespace silo::campaign::slurm
