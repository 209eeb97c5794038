#include "campaign/slurm.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <optional>
#include <ostream>
#include <regex>
#include <set>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "campaign/batching.hpp"
#include "campaign/campaign_file.hpp"
#include "campaign/child_process.hpp"
#include "campaign/campaign_dir.hpp"
#include "campaign/format.hpp"
#include "campaign/layout.hpp"
#include "campaign/run_analysis.hpp"
#include "db/campaign_db.hpp"
#include "db/sqlite.hpp"
#include "db/timestamp.hpp"
#include "engine/core/names.hpp"
#include "engine/io/json_file.hpp"

extern char** environ;

namespace silo::campaign::slurm {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {


// Results of the elements, and the files submit and sync keep, are written durably.
void write_atomically(const fs::path& path, const std::string& text) {
    write_text_atomically(path, text, Durability::to_disk);
}

// ---- Running programs (argv arrays, no shell) -------------------------------------------------

struct Captured {
    bool started = false;
    int status = -1;  // wait status
    std::string out, err;
    bool ok() const { return started && WIFEXITED(status) && WEXITSTATUS(status) == 0; }
};

Captured run_program(const std::vector<std::string>& argv) {
    Captured c;
    int out_pipe[2], err_pipe[2];
    if (pipe2(out_pipe, O_CLOEXEC) != 0) return c;
    if (pipe2(err_pipe, O_CLOEXEC) != 0) {
        close(out_pipe[0]);
        close(out_pipe[1]);
        return c;
    }
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_adddup2(&actions, out_pipe[1], 1);
    posix_spawn_file_actions_adddup2(&actions, err_pipe[1], 2);
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    pid_t pid = -1;
    const int rc = posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    close(out_pipe[1]);
    close(err_pipe[1]);
    if (rc == 0) {
        c.started = true;
        // Read both pipes without deadlocking on a full one.
        std::thread err_reader([&] {
            char buf[4096];
            ssize_t n;
            while ((n = read(err_pipe[0], buf, sizeof buf)) > 0) c.err.append(buf, static_cast<std::size_t>(n));
        });
        char buf[4096];
        ssize_t n;
        while ((n = read(out_pipe[0], buf, sizeof buf)) > 0) c.out.append(buf, static_cast<std::size_t>(n));
        err_reader.join();
        while (waitpid(pid, &c.status, 0) < 0 && errno == EINTR) {
        }
    } else {
        c.err = std::string("cannot run ") + argv[0] + ": " + std::strerror(rc);
    }
    close(out_pipe[0]);
    close(err_pipe[0]);
    return c;
}

std::string trim(std::string s) {
    const auto b = s.find_first_not_of(" \t\r\n");
    if (b == std::string::npos) return "";
    const auto e = s.find_last_not_of(" \t\r\n");
    return s.substr(b, e - b + 1);
}

// MaxArraySize of the site (`scontrol show config`), else Slurm's default 1001.
int site_max_array_size() {
    const Captured c = run_program({"scontrol", "show", "config"});
    if (c.ok()) {
        static const std::regex line(R"(MaxArraySize\s*=\s*(\d+))");
        std::smatch m;
        if (std::regex_search(c.out, m, line)) return std::max(1, std::stoi(m[1]));
    }
    return 1001;
}

// A single-quoted shell word (for the paths written into the sbatch script).
std::string shell_quote(const std::string& s) {
    std::string q = "'";
    for (char ch : s) {
        if (ch == '\'') q += "'\\''";
        else q += ch;
    }
    return q + "'";
}

// ---- Tasks ----------------------------------------------------------------------------------

json task_to_json(const db::Task& t) {
    json j = {{"id", t.id}, {"kind", std::string(db::to_string(t.kind))}, {"params", t.params}};
    if (t.depends_on) j["depends_on"] = *t.depends_on;
    return j;
}

db::Task task_from_json(const json& j) {
    db::Task t;
    t.id = j.at("id").get<std::string>();
    t.kind = db::task_kind_from_string(j.at("kind").get<std::string>());
    t.params = j.at("params");
    if (j.contains("depends_on")) t.depends_on = j["depends_on"].get<std::string>();
    return t;
}

template <class T>
void put(json& j, const char* key, const std::optional<T>& v) {
    if (v) j[key] = *v;
}
template <class T>
void get(const json& j, const char* key, std::optional<T>& v) {
    if (j.contains(key) && !j[key].is_null()) v = j[key].get<T>();
}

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
// {"submissions": [{"array": N, "job_id": "123", "kind": "fill", "script": ..., "manifest": ...,
//   "dependency": "afterany:122" | null, "submitted_at": ...,
//   "elements": {"0": {"task": id, "state": "submitted" | "done" | "failed" | "lost"}, ...}}]}

json load_jobs(const fs::path& dir) {
    auto j = read_json_file(layout::jobs(dir));
    if (!j || !j->contains("submissions")) return json{{"submissions", json::array()}};
    return *j;
}

void save_jobs(const fs::path& dir, const json& jobs) { write_atomically(layout::jobs(dir), jobs.dump(2) + "\n"); }

// Tasks of elements not yet resolved by a sync: they may still run.
std::map<std::string, std::string> tasks_in_flight(const json& jobs) {
    std::map<std::string, std::string> in_flight;  // task -> job id
    for (const auto& s : jobs["submissions"])
        for (const auto& [index, e] : s["elements"].items())
            if (e.value("state", "") == "submitted") in_flight[e.at("task").get<std::string>()] = s.at("job_id").get<std::string>();
    return in_flight;
}

// The tasks one array element runs: one, or a batch advanced by one `silo simulate --batch`.
using Element = std::vector<db::Task>;

// Consecutive elements of up to `per_element` tasks that may share a batch (batching.hpp), in
// the order of the list.
std::vector<Element> group_into_elements(const std::vector<db::Task>& tasks, int per_element) {
    std::vector<Element> elements;
    std::map<std::string, std::size_t> open;  // signature -> element still taking tasks
    for (const db::Task& t : tasks) {
        const std::string signature = batch_signature(t).dump();
        auto it = open.find(signature);
        if (it == open.end() || static_cast<int>(elements[it->second].size()) >= per_element) {
            elements.emplace_back();
            it = open.insert_or_assign(signature, elements.size() - 1).first;
        }
        elements[it->second].push_back(t);
    }
    return elements;
}

// jobs.json keys a task of an element "INDEX", or "INDEX/K" in a batched element: Slurm's index.
std::string array_index_of(const std::string& key) { return key.substr(0, key.find('/')); }

int next_array_number(const fs::path& dir) {
    int n = 1;
    while (fs::exists(layout::script(dir, n)) || fs::exists(layout::manifest(dir, n))) ++n;
    return n;
}

bool fill_finished_on_disk(const fs::path& campaign_dir, const std::string& fill_id) {
    const fs::path run = campaign::layout::run_dir(campaign::layout::task_dir(campaign_dir, fill_id));
    const auto result = read_json_file(run / "result.json");
    if (!result) return false;
    const std::string status = result->value("status", "");
    return (status == "completed" || status == "clogged") && fs::exists(run / "final_state.ckpt");
}

// The flock of the task directory, as the local runner takes it; kept by the child (fd 3).
// Slurm signals a job's processes (SIGTERM) at its time limit or at scancel: the worker passes it
// on to its `silo simulate`, which checkpoints and exits, and waits for that instead of dying
// first (the child dies with its parent).
std::atomic<bool> g_worker_stop{false};
void on_worker_stop(int) { g_worker_stop.store(true); }

int wait_forwarding_stop(ChildProcess& child) {
    struct sigaction action {};
    action.sa_handler = on_worker_stop;
    sigemptyset(&action.sa_mask);
    sigaction(SIGTERM, &action, nullptr);
    sigaction(SIGINT, &action, nullptr);
    bool forwarded = false;
    for (;;) {
        if (const auto status = child.poll()) return *status;
        if (g_worker_stop.load() && !forwarded) {
            child.kill(SIGTERM);
            forwarded = true;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
}

int lock_task_dir(const fs::path& task_dir, int wait_s) {
    const fs::path path = campaign::layout::task_lock(task_dir);
    const int fd = open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) throw std::runtime_error("cannot open '" + path.string() + "': " + std::strerror(errno));
    for (int k = 0; k < 10 * wait_s; ++k) {
        if (flock(fd, LOCK_EX | LOCK_NB) == 0) return fd;
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    close(fd);
    return -1;
}


std::string env_or(const char* name, const std::string& fallback) {
    const char* v = std::getenv(name);
    return v && *v ? std::string(v) : fallback;
}

}  // namespace

// ---- submit -----------------------------------------------------------------------------------

void validate(const SubmitOptions& o) {
    if (o.scheduler != "slurm")
        throw std::invalid_argument("--scheduler " + o.scheduler + ": unknown scheduler (supported: slurm)");
    static const std::regex name(R"([A-Za-z0-9_.,+-]+)");
    if (!o.partition.empty() && !std::regex_match(o.partition, name))
        throw std::invalid_argument("--partition '" + o.partition +
                                    "': a partition name (letters, digits, '_', '.', ',', '+', '-')");
    if (!o.account.empty() && !std::regex_match(o.account, name))
        throw std::invalid_argument("--account '" + o.account + "': an account name (letters, digits, '_', '.', '-')");
    static const std::regex time(R"((\d+-)?\d+(:\d+){0,2}|UNLIMITED|unlimited|infinite)");
    if (!o.time.empty() && !std::regex_match(o.time, time))
        throw std::invalid_argument("--time '" + o.time +
                                    "': a Slurm time limit: MINUTES, MM:SS, HH:MM:SS, D-HH, D-HH:MM or D-HH:MM:SS");
    if (o.gpus_per_task < 0 || o.gpus_per_task > 64)
        throw std::invalid_argument("--gpus-per-task " + std::to_string(o.gpus_per_task) + ": must be 0 to 64");
    if (o.cpus_per_task < 1 || o.cpus_per_task > 4096)
        throw std::invalid_argument("--cpus-per-task " + std::to_string(o.cpus_per_task) + ": must be at least 1");
    if (o.max_running < 0)
        throw std::invalid_argument("--max-running " + std::to_string(o.max_running) + ": must be at least 1");
    if (o.max_array_size < 0) throw std::invalid_argument("--max-array-size must be at least 1");
    if (o.runs_per_element < 0 || o.runs_per_element > 4096)  // 0: the default, chosen by the backend
        throw std::invalid_argument("--runs-per-element " + std::to_string(o.runs_per_element) + ": must be 1 to 4096");
    const std::string dir = fs::absolute(o.campaign_dir).string();
    const bool control = std::any_of(dir.begin(), dir.end(), [](char c) {
        return static_cast<unsigned char>(c) < 0x20 || c == 0x7f;
    });
    if (control || dir.find_first_of(" \t\n'\"\\%$`") != std::string::npos)
        throw std::invalid_argument("campaign directory '" + printable(dir) +
                                    "': Slurm's #SBATCH lines cannot hold a path with blanks, quotes, control characters, '%' or '$'");
}

int submit(const SubmitOptions& o, std::ostream& out, std::ostream& err) {
    validate(o);
    const fs::path dir = fs::absolute(o.campaign_dir).lexically_normal();
    if (!fs::exists(campaign::layout::database(dir)))
        throw std::runtime_error("no campaign in '" + dir.string() + "' (no campaign.db): run `silo campaign init` first");
    // Results of earlier arrays first, and the lost elements: only what is not done goes out.
    if (!o.dry_run && fs::exists(layout::jobs(dir))) {
        const SyncReport r = sync(dir, out);
        (void)r;
    }
    std::string campaign_name = "campaign";
    std::vector<db::Task> pending;
    std::map<std::string, db::TaskState> state_of;
    {
        db::CampaignDb db = db::CampaignDb::open(campaign::layout::database(dir));
        if (auto info = db.campaign()) campaign_name = info->name;
        for (const auto& t : db.tasks()) {
            state_of[t.id] = t.state;
            if (t.state == db::TaskState::pending) pending.push_back(t);
        }
    }
    json jobs = load_jobs(dir);
    const auto in_flight = tasks_in_flight(jobs);

    std::vector<db::Task> fills, discharges;
    std::set<std::string> fill_dependencies;  // job ids of fills submitted earlier, still in flight
    int skipped_in_flight = 0, skipped_blocked = 0;
    std::set<std::string> fills_now;
    for (const auto& t : pending) {
        if (in_flight.count(t.id) || fs::exists(layout::result(campaign::layout::task_dir(dir, t.id)))) {
            ++skipped_in_flight;
            continue;
        }
        if (t.kind == db::TaskKind::fill) {
            fills.push_back(t);
            fills_now.insert(t.id);
        }
    }
    for (const auto& t : pending) {
        if (t.kind != db::TaskKind::discharge) continue;
        if (in_flight.count(t.id) || fs::exists(layout::result(campaign::layout::task_dir(dir, t.id)))) continue;
        const std::string fill = t.depends_on.value_or("");
        if (!fill.empty() && !fills_now.count(fill)) {
            const auto s = state_of.find(fill);
            const bool done = s != state_of.end() && s->second == db::TaskState::done;
            if (!done) {
                if (auto f = in_flight.find(fill); f != in_flight.end()) {
                    fill_dependencies.insert(f->second);
                } else {
                    ++skipped_blocked;  // its fill failed (or waits for a sync): not now
                    continue;
                }
            }
        }
        discharges.push_back(t);
    }
    if (fills.empty() && discharges.empty()) {
        out << "nothing to submit: " << skipped_in_flight << " tasks in Slurm or waiting for `silo campaign sync`, "
            << skipped_blocked << " waiting for a fill that is not done\n";
        return 0;
    }

    const int max_array = o.max_array_size > 0 ? o.max_array_size : site_max_array_size();
    std::string exe = o.silo_executable;
    if (exe.empty()) exe = fs::read_symlink("/proc/self/exe").string();
    const std::string threads = std::to_string(o.cpus_per_task);
    // The name is checked when the campaign file is read (engine/core/names.hpp); a database
    // from before that rule may hold anything, and the name goes into script text: keep only
    // the safe characters (docs/security.md).
    std::string safe_name;
    for (char ch : campaign_name)
        safe_name += std::isalnum(static_cast<unsigned char>(ch)) || ch == '-' || ch == '.' ? ch : '_';
    if (safe_name.size() > kMaxNameLength) safe_name.resize(kMaxNameLength);
    campaign_name = safe_name;
    std::string job_prefix = "silo-";
    for (char ch : campaign_name) job_prefix += std::isalnum(static_cast<unsigned char>(ch)) ? ch : '_';

    if (!o.dry_run) fs::create_directories(layout::dir(dir) / "logs");
    int number = next_array_number(dir);
    std::vector<std::string> fill_jobs;  // of this submission
    int arrays = 0;
    const int per_element = o.runs_per_element > 0 ? o.runs_per_element : (o.gpus_per_task > 0 ? 16 : 1);
    for (int pass = 0; pass < 2; ++pass) {
        const std::vector<Element> elements = group_into_elements(pass == 0 ? fills : discharges, per_element);
        const char* kind = pass == 0 ? "fill" : "discharge";
        for (std::size_t begin = 0; begin < elements.size(); begin += static_cast<std::size_t>(max_array)) {
            const std::size_t end = std::min(elements.size(), begin + static_cast<std::size_t>(max_array));
            const int n = number++;
            ++arrays;
            json manifest = {{"campaign_dir", dir.string()}, {"array", n}, {"kind", kind},
                             {"threads", o.cpus_per_task}, {"backend", o.gpus_per_task > 0 ? "cuda" : "cpu"},
                             {"runs_per_element", per_element}, {"tasks", json::array()}};
            std::size_t tasks = 0;
            for (std::size_t k = begin; k < end; ++k) {
                for (const db::Task& t : elements[k]) {
                    json e = task_to_json(t);
                    e["index"] = static_cast<int>(k - begin);
                    manifest["tasks"].push_back(e);
                    ++tasks;
                }
            }
            const int count = static_cast<int>(end - begin);  // elements
            std::string dependency;
            if (pass == 1) {
                std::set<std::string> deps = fill_dependencies;
                for (const auto& j : fill_jobs) deps.insert(j);
                // afterany, not afterok: one failed fill must not block every discharge of the
                // array; the worker checks that its own fill is finished (exit 3 if not).
                for (const auto& j : deps) dependency += (dependency.empty() ? "afterany:" : ":") + j;
                if (o.dry_run && !fills.empty())
                    dependency += (dependency.empty() ? "afterany:" : ":") + std::string("<job id of the fill array(s)>");
            }
            const fs::path manifest_path = layout::manifest(dir, n);
            std::ostringstream s;
            const std::string what = std::to_string(tasks) + " " + kind + (tasks == 1 ? "" : "s") +
                                     (static_cast<int>(tasks) == count ? std::string()
                                                                       : " in " + std::to_string(count) + (count == 1 ? " element (" : " elements (") +
                                                                             std::to_string(per_element) + " runs batched per element)");
            s << "#!/bin/bash\n"
              << "# silo campaign " << campaign_name << ": " << what << ", array " << n << " (written by `silo campaign submit`)\n"
              << "# array index -> task id: " << manifest_path.string() << "\n";
            if (!dependency.empty()) s << "# submitted with --dependency=" << dependency << "\n";
            s << "#SBATCH --job-name=" << job_prefix << "-" << kind << "-" << n << "\n"
              << "#SBATCH --array=0-" << count - 1;
            if (o.max_running > 0) s << "%" << o.max_running;
            s << "\n"
              << "#SBATCH --ntasks=1\n"
              << "#SBATCH --cpus-per-task=" << o.cpus_per_task << "\n";
            if (o.gpus_per_task > 0) s << "#SBATCH --gpus-per-task=" << o.gpus_per_task << "\n";
            if (!o.partition.empty()) s << "#SBATCH --partition=" << o.partition << "\n";
            if (!o.account.empty()) s << "#SBATCH --account=" << o.account << "\n";
            if (!o.time.empty()) s << "#SBATCH --time=" << o.time << "\n";
            s << "#SBATCH --output=" << (layout::dir(dir) / "logs").string() << "/array-" << n << "_%a.out\n"
              << "#SBATCH --chdir=" << dir.string() << "\n"
              << "exec " << shell_quote(exe) << " campaign worker " << shell_quote(dir.string())
              << " --index \"$SLURM_ARRAY_TASK_ID\" --manifest " << shell_quote(manifest_path.string()) << "\n";
            const std::string script = s.str();
            if (o.dry_run) {
                out << "==== " << layout::script(dir, n).string() << " (dry run: not written, not submitted)\n"
                    << script;
                for (const auto& e : manifest["tasks"])
                    out << "#   index " << e["index"].get<int>() << " -> " << e["id"].get<std::string>() << " "
                        << printable(e["params"].value("label", "")) << "\n";
                continue;
            }
            write_atomically(manifest_path, manifest.dump(2) + "\n");
            write_atomically(layout::script(dir, n), script);
            std::vector<std::string> argv = {"sbatch", "--parsable"};
            if (!dependency.empty()) argv.push_back("--dependency=" + dependency);
            argv.push_back(layout::script(dir, n).string());
            const Captured c = run_program(argv);
            if (!c.ok()) {
                err << "silo: campaign submit: sbatch failed for " << layout::script(dir, n).string() << " ("
                    << (c.started ? describe_wait_status(c.status) : "not started") << "): " << trim(c.err) << "\n";
                return 1;
            }
            std::string job = trim(c.out);
            if (const auto semi = job.find(';'); semi != std::string::npos) job.resize(semi);
            if (job.empty() || job.find_first_not_of("0123456789") != std::string::npos) {
                err << "silo: campaign submit: cannot read the job id from sbatch's output '" << trim(c.out) << "'\n";
                return 1;
            }
            if (pass == 0) fill_jobs.push_back(job);
            json entry = {{"array", n}, {"job_id", job}, {"kind", kind},
                          {"script", layout::script(dir, n).string()}, {"manifest", manifest_path.string()},
                          {"dependency", dependency.empty() ? json(nullptr) : json(dependency)},
                          {"submitted_at", utc_now()}, {"elements", json::object()}};
            {
                // One key per task: "INDEX", or "INDEX/K" for the K-th run of a batched element.
                std::map<int, int> runs_of;
                for (const auto& e : manifest["tasks"]) ++runs_of[e["index"].get<int>()];
                std::map<int, int> next;
                for (const auto& e : manifest["tasks"]) {
                    const int index = e["index"].get<int>();
                    const std::string key = runs_of[index] == 1 ? std::to_string(index)
                                                                : std::to_string(index) + "/" + std::to_string(next[index]++);
                    entry["elements"][key] = {{"task", e["id"]}, {"state", "submitted"}};
                }
            }
            jobs["submissions"].push_back(entry);
            save_jobs(dir, jobs);
            {
                db::CampaignDb db = db::CampaignDb::open(campaign::layout::database(dir));
                db.log_event("slurm_submitted",
                             "job " + job + ": array " + std::to_string(n) + " of " + what +
                                 (dependency.empty() ? "" : ", --dependency=" + dependency));
            }
            out << "submitted job " << job << ": " << what << " (" << layout::script(dir, n).string() << ")\n";
        }
    }
    if (o.dry_run)
        out << "dry run: " << arrays << " array(s), " << fills.size() << " fills and " << discharges.size()
            << " discharges; nothing written or submitted (MaxArraySize " << max_array << ")\n";
    return 0;
}

// ---- worker -----------------------------------------------------------------------------------

namespace {

// One task of the element, its directory locked (the fd is kept by the children).
struct Member {
    db::Task task;
    fs::path task_dir;
    int lock = -1;
};

struct WorkerContext {
    fs::path dir;       // campaign directory
    std::string job;    // JOB_INDEX
    std::string worker; // slurm:JOB_INDEX:HOST
    int threads = 1;
    std::string backend;
    std::ostream& err;
};

// The task's slurm_result.json (analysis of its finished run, or why it failed) and its marker.
void write_task_result(const WorkerContext& w, const Member& m, const std::optional<json>& result,
                       std::string failure) {
    if (result && result->value("status", "") == "failed")
        failure = "run failed: " + result->value("stop_reason", std::string("(no reason given)"));
    json out = {{"task", m.task.id}, {"job", w.job}, {"worker", w.worker}, {"finished_at", utc_now()}};
    if (!failure.empty()) {
        archive_run(m.task_dir, "failed");
        out["status"] = "failed";
        out["reason"] = failure;
    } else {
        try {
            out["output"] = output_to_json(analyse_finished_run(m.task, w.dir, *result));
            out["status"] = "done";
        } catch (const std::exception& e) {
            archive_run(m.task_dir, "failed");
            out["status"] = "failed";
            out["reason"] = std::string("analysis failed: ") + e.what();
        }
    }
    write_atomically(layout::result(m.task_dir), out.dump(2) + "\n");
    write_atomically(layout::marker(m.task_dir), w.job + "\n");
    if (out["status"] == "done") {
        std::error_code ignored;
        fs::remove_all(campaign::layout::run_dir(m.task_dir) / "checkpoints", ignored);  // never resumes
    }
    w.err << "silo campaign worker: " << m.task.id << " " << out["status"].get<std::string>()
          << (failure.empty() ? "" : ": " + failure) << "\n";
}

std::vector<std::string> simulate_tail(const WorkerContext& w) {
    return {"--resume", "--quiet", "--threads", std::to_string(w.threads), "--backend", w.backend};
}

// A `silo simulate` call: `args` then the worker's common tail, and its command line as logged.
struct SimulateCall {
    std::vector<std::string> args;
    std::string command;
};

SimulateCall simulate_call(const WorkerContext& w, std::vector<std::string> args) {
    for (auto& a : simulate_tail(w)) args.push_back(a);
    std::string command = "silo";
    for (const auto& a : args) command += " " + a;
    return {std::move(args), std::move(command)};
}

bool interrupted(int status) {
    return WIFSIGNALED(status) || (WIFEXITED(status) && WEXITSTATUS(status) == kSimulateInterrupted);
}

// One task in its own `silo simulate`. False when it was stopped or killed without a result
// (scancel, time limit, OOM, SIGTERM after a checkpoint): sync then sees the element lost and the
// task resumes from its checkpoints when submitted again.
bool run_single(const WorkerContext& w, const Member& m) {
    const fs::path run = campaign::layout::run_dir(m.task_dir);
    const fs::path log = campaign::layout::task_log(m.task_dir);
    write_atomically(campaign::layout::task_config(m.task_dir), simulate_config_of(m.task).dump(2) + "\n");
    std::optional<json> result = read_json_file(run / "result.json");
    std::string failure;
    for (int start = 0; !result && start < 2; ++start) {
        if (g_worker_stop.load()) return false;
        const bool resuming = fs::exists(run);
        const SimulateCall call = simulate_call(w, {"simulate", campaign::layout::config_from_tasks_root(m.task.id), "--out",
                                                    campaign::layout::run_dir_from_tasks_root(m.task.id)});
        append_line(log, "== " + utc_now() + " slurm " + w.worker + (resuming ? ", resuming" : "") + ": " + call.command);
        ChildProcess child =
            ChildProcess::spawn({"/proc/self/exe", call.args, campaign::layout::tasks_root(w.dir), log, {m.lock}});
        const int status = wait_forwarding_stop(child);
        result = read_json_file(run / "result.json");
        if (result) break;
        const std::string why = describe_wait_status(status) + ": " + last_error_line(log);
        if (resuming && start == 0 && WIFEXITED(status) && WEXITSTATUS(status) == 2) {
            archive_run(m.task_dir, "unresumable");
            continue;
        }
        if (interrupted(status)) {
            w.err << "silo: campaign worker: simulate of " << m.task.id << " " << why << "\n";
            return false;
        }
        failure = why;
    }
    write_task_result(w, m, result, failure);
    return true;
}

// The members advanced together by one `silo simulate --batch` (same bits per run as alone).
// A member left without a result by a batch that was not stopped runs again alone (the
// single-run rules: a checkpoint that does not resume is set aside, a crash is a failure).
// `resume_from`: the checkpoint step they all continue from (0: the start).
bool run_batch(const WorkerContext& w, const std::vector<Member>& members, std::int64_t resume_from) {
    std::vector<db::Task> tasks;
    for (const Member& m : members) tasks.push_back(m.task);
    const fs::path batch_file = write_batch_file(w.dir, tasks);
    const fs::path batch_log = fs::path(batch_file).replace_extension(".log");
    const SimulateCall call = simulate_call(w, {"simulate", "--batch", batch_file.string()});
    const std::string& command = call.command;
    for (const Member& m : members)
        append_line(campaign::layout::task_log(m.task_dir),
                    "== " + utc_now() + " slurm " + w.worker + ", in a batch of " + std::to_string(members.size()) +
                        (resume_from > 0 ? ", resuming" : "") + " (output in batches/" +
                        batch_log.filename().string() + "): " + command);
    append_line(batch_log, "== " + utc_now() + " slurm " + w.worker + ": " + command);
    std::vector<int> fds;
    for (const Member& m : members) fds.push_back(m.lock);
    ChildProcess child =
        ChildProcess::spawn({"/proc/self/exe", call.args, campaign::layout::tasks_root(w.dir), batch_log, fds});
    const int status = wait_forwarding_stop(child);
    const bool stopped = interrupted(status);
    bool all = true;
    for (const Member& m : members) {
        const std::optional<json> result = read_json_file(campaign::layout::run_dir(m.task_dir) / "result.json");
        if (result) {
            write_task_result(w, m, result, "");
        } else if (stopped) {
            w.err << "silo: campaign worker: batch " << describe_wait_status(status) << " before " << m.task.id
                  << " finished\n";
            all = false;
        } else {
            w.err << "silo campaign worker: the batch ended without finishing " << m.task.id << " ("
                  << describe_wait_status(status) << ": " << last_error_line(batch_log) << "); running it alone\n";
            all = run_single(w, m) && all;
        }
    }
    return all;
}

}  // namespace

int run_worker(const WorkerOptions& o, std::ostream& err) {
    const fs::path dir = fs::absolute(o.campaign_dir).lexically_normal();
    fs::path manifest_path = o.manifest;
    if (manifest_path.empty()) {
        int n = next_array_number(dir) - 1;
        while (n > 0 && !fs::exists(layout::manifest(dir, n))) --n;
        if (n <= 0) throw std::invalid_argument("no manifest in " + layout::dir(dir).string());
        manifest_path = layout::manifest(dir, n);
    }
    const auto manifest = read_json_file(manifest_path);
    if (!manifest) throw std::invalid_argument("--manifest " + manifest_path.string() + ": cannot read it");
    std::vector<db::Task> tasks;
    std::set<int> indices;
    for (const auto& e : manifest->at("tasks")) {
        indices.insert(e.value("index", -1));
        if (e.value("index", -1) == o.index) tasks.push_back(task_from_json(e));
    }
    if (tasks.empty())
        throw std::invalid_argument("--index " + std::to_string(o.index) + ": not in " + manifest_path.string() +
                                    " (" + std::to_string(indices.size()) + " elements)");
    const std::string job = env_or("SLURM_ARRAY_JOB_ID", env_or("SLURM_JOB_ID", "nojob")) + "_" +
                            env_or("SLURM_ARRAY_TASK_ID", std::to_string(o.index));
    const int threads = std::max(
        1, std::atoi(env_or("SLURM_CPUS_PER_TASK", std::to_string(manifest->value("threads", 1))).c_str()));
    const WorkerContext w{dir, job, "slurm:" + job + ":" + host_name(), threads, manifest->value("backend", "cpu"), err};

    // The tasks that can run now, their directories locked.
    std::vector<Member> members;
    int waiting = 0;
    for (const db::Task& t : tasks) {
        Member m{t, campaign::layout::task_dir(dir, t.id), -1};
        fs::create_directories(m.task_dir);
        err << "silo campaign worker: task " << t.id << " (" << t.params.value("label", "") << ") as " << w.worker
            << "\n";
        if (fs::exists(layout::result(m.task_dir))) {
            err << "silo campaign worker: " << t.id << " already finished (result waiting for `silo campaign sync`)\n";
            continue;
        }
        if (t.kind == db::TaskKind::discharge && t.depends_on && !fill_finished_on_disk(dir, *t.depends_on)) {
            err << "silo: campaign worker: the fill " << *t.depends_on << " of " << t.id
                << " is not finished; not run (sync, then submit again)\n";
            ++waiting;
            continue;
        }
        m.lock = lock_task_dir(m.task_dir, 120);
        if (m.lock < 0) {
            err << "silo: campaign worker: " << campaign::layout::task_lock(m.task_dir).string()
                << " is held by another process; " << t.id << " not run\n";
            ++waiting;
            continue;
        }
        members.push_back(m);
    }

    // Finished runs are only analysed; the others go in batches of runs continuing from the same
    // step (a batch advances its runs together), each batch after the other.
    bool all = true;
    std::vector<std::pair<std::int64_t, std::vector<Member>>> batches;
    for (const Member& m : members) {
        const std::int64_t step = resume_step(dir, m.task.id);
        if (step < 0) {
            write_task_result(w, m, read_json_file(campaign::layout::run_dir(m.task_dir) / "result.json"), "");
            continue;
        }
        auto it = std::find_if(batches.begin(), batches.end(), [&](const auto& b) { return b.first == step; });
        if (it == batches.end()) it = batches.insert(batches.end(), {step, {}});
        it->second.push_back(m);
    }
    for (const auto& [step, batch] : batches) {
        if (g_worker_stop.load()) {
            all = false;
            break;
        }
        all = (batch.size() == 1 ? run_single(w, batch[0]) : run_batch(w, batch, step)) && all;
    }
    for (const Member& m : members) close(m.lock);
    if (!all) return 1;
    return waiting > 0 ? 3 : 0;
}

// ---- sync -------------------------------------------------------------------------------------

namespace {

// Slurm's state of the elements that jobs.json lists as submitted: squeue (-t all also shows
// those that ended within MinJobAge), then sacct for the ones that left the queue.
struct QueueStates {
    bool known = true;                         // false: squeue could not be asked
    std::map<std::string, std::string> state;  // "job_index" (or "job" / "job_[a-b]") -> state
};

QueueStates query_queue(const json& jobs) {
    QueueStates r;
    std::set<std::string> job_ids;
    for (const auto& s : jobs["submissions"])
        for (const auto& [i, e] : s["elements"].items())
            if (e.value("state", "") == "submitted") job_ids.insert(s.at("job_id").get<std::string>());
    if (job_ids.empty()) return r;
    std::string list;
    for (const auto& j : job_ids) list += (list.empty() ? "" : ",") + j;
    const Captured q = run_program({"squeue", "-h", "-r", "-t", "all", "-o", "%i %T", "-j", list});
    // squeue fails ("Invalid job id specified") once every job has left.
    if (!q.started || (!q.ok() && q.err.find("Invalid job id") == std::string::npos)) r.known = false;
    std::istringstream lines(q.out);
    std::string id, state;
    while (lines >> id >> state) r.state[id] = state;
    const Captured a = run_program({"sacct", "-n", "-P", "-X", "-o", "JobID,State", "-j", list});
    if (a.ok()) {
        std::istringstream al(a.out);
        std::string line;
        while (std::getline(al, line)) {
            const auto bar = line.find('|');
            if (bar == std::string::npos) continue;
            const std::string jid = line.substr(0, bar);
            std::string st = line.substr(bar + 1);
            if (const auto sp = st.find(' '); sp != std::string::npos) st.resize(sp);  // "CANCELLED by 0"
            if (!r.state.count(jid)) r.state[jid] = st;
        }
    }
    return r;
}

// The state Slurm gives element `index` of `job`: its own line, the whole array's, or a
// non-expanded pending range.
std::string element_state(const QueueStates& q, const std::string& job, const std::string& index) {
    if (auto it = q.state.find(job + "_" + index); it != q.state.end()) return it->second;
    if (auto it = q.state.find(job); it != q.state.end()) return it->second;
    for (const auto& [id, st] : q.state)
        if (id.rfind(job + "_[", 0) == 0) return st;
    return q.known ? "gone from the queue" : "unknown (squeue unavailable)";
}

}  // namespace

void print_status(const fs::path& campaign_dir, std::ostream& out) {
    const fs::path dir = fs::absolute(campaign_dir).lexically_normal();
    if (!fs::exists(layout::jobs(dir))) return;
    const json jobs = load_jobs(dir);
    const QueueStates queue = query_queue(jobs);
    std::map<std::string, int> by_state;  // jobs.json state, or Slurm's for submitted elements
    std::vector<std::string> running;
    int total = 0;
    for (const auto& s : jobs["submissions"]) {
        const std::string job = s.at("job_id").get<std::string>();
        for (const auto& [index, e] : s["elements"].items()) {
            ++total;
            std::string st = e.value("state", "?");
            if (st == "submitted") {
                st = element_state(queue, job, array_index_of(index));
                const bool has_result = fs::exists(layout::result(campaign::layout::task_dir(dir, e.value("task", ""))));
                if (has_result) st += ", result waiting for sync";
                if (st == "RUNNING")
                    running.push_back("  " + job + "_" + array_index_of(index) + "  task " + e.value("task", "?"));
            } else {
                st = "synced: " + st;
            }
            ++by_state[st];
        }
    }
    out << "\nSlurm (" << jobs["submissions"].size() << " submission" << (jobs["submissions"].size() == 1 ? "" : "s")
        << ", " << total << " elements):";
    for (const auto& [st, n] : by_state) out << "\n  " << n << " " << st;
    out << "\n";
    if (!running.empty()) {
        out << "running in Slurm:\n";
        for (const auto& line : running) out << line << "\n";
    }
    if (by_state.count("gone from the queue"))
        out << "elements gone from the queue without a result: `silo campaign sync " << campaign_dir.string()
            << "` marks them lost, `submit` sends them again\n";
}


SyncReport sync(const fs::path& campaign_dir, std::ostream& out) {
    const fs::path dir = fs::absolute(campaign_dir).lexically_normal();
    if (!fs::exists(campaign::layout::database(dir)))
        throw std::runtime_error("no campaign in '" + dir.string() + "' (no campaign.db)");
    SyncReport report;
    json jobs = load_jobs(dir);

    // Ask Slurm first, read the results after: an element that is not in the queue any more and
    // has left no result then really ended without one.
    const QueueStates queue = query_queue(jobs);
    const std::map<std::string, std::string>& queue_state = queue.state;
    const bool queue_known = queue.known;
    static const std::set<std::string> active = {"PENDING", "RUNNING", "CONFIGURING", "COMPLETING", "REQUEUED",
                                                 "RESIZING", "SUSPENDED", "REQUEUE_HOLD", "REQUEUE_FED", "SIGNALING",
                                                 "STAGE_OUT", "RESV_DEL_HOLD"};

    db::CampaignDb db = db::CampaignDb::open(campaign::layout::database(dir));
    // 1. Results in task directories, whether or not jobs.json knows them.
    for (const db::Task& t : db.tasks()) {
        const fs::path task_dir = campaign::layout::task_dir(dir, t.id);
        const auto r = read_json_file(layout::result(task_dir));
        if (!r) continue;
        const std::string worker = r->value("worker", std::string("slurm"));
        bool ingested = false;
        if (t.state == db::TaskState::pending) {
            // Running under the element's synthetic worker id, then complete / fail as the local
            // runner's workers do (same checks, same single transaction for the results).
            db::Connection& c = db.connection();
            {
                db::Transaction tx(c);
                const std::string now = utc_now();
                c.prepare("UPDATE tasks SET state = 'running', attempts = attempts + 1, worker = ?1, "
                          "started_at = ?2, heartbeat_at = ?2, finished_at = NULL WHERE id = ?3 AND state = 'pending'")
                    .bind_all(worker, now, t.id)
                    .run();
                if (c.changes() != 1) continue;  // taken meanwhile (a local runner): left alone
                c.prepare("INSERT INTO events (at, task_id, worker, kind, message) VALUES (?1, ?2, ?3, ?4, ?5)")
                    .bind_all(now, t.id, worker, std::string("slurm_ingest"),
                              "result of Slurm job " + r->value("job", std::string("?")))
                    .run();
                tx.commit();
            }
            if (r->value("status", "") == "done") {
                ingested = db.complete(t.id, worker, output_from_json(r->at("output")));
                if (ingested) {
                    ++report.done;
                    out << "done   " << t.params.value("label", "") << " (" << t.id << ")\n";
                }
            } else {
                const auto state = db.fail(t.id, worker, r->value("reason", std::string("failed in Slurm")));
                ingested = state.has_value();
                if (ingested) {
                    ++report.failed;
                    out << "failed " << t.params.value("label", "") << " (" << t.id << "): "
                        << r->value("reason", std::string("")) << "\n";
                }
            }
        } else if (t.state == db::TaskState::done || t.state == db::TaskState::failed) {
            ingested = true;  // recorded already (an earlier sync stopped before the rename)
        }
        if (ingested) {
            fs::rename(layout::result(task_dir), layout::ingested(task_dir));
            std::error_code ignored;
            fs::remove(layout::marker(task_dir), ignored);
        }
    }

    // 2. Elements still listed as submitted.
    std::map<std::string, db::TaskState> state_of;
    for (const auto& t : db.tasks()) state_of[t.id] = t.state;
    for (auto& s : jobs["submissions"]) {
        const std::string job = s.at("job_id").get<std::string>();
        for (auto& [index, e] : s["elements"].items()) {
            if (e.value("state", "") != "submitted") continue;
            const std::string task = e.at("task").get<std::string>();
            const auto st = state_of.find(task);
            if (st != state_of.end() && st->second == db::TaskState::done) {
                e["state"] = "done";
                continue;
            }
            if (st != state_of.end() && st->second == db::TaskState::failed) {
                e["state"] = "failed";
                continue;
            }
            const std::string element = job + "_" + array_index_of(index);
            auto q = queue_state.find(element);
            if (q == queue_state.end()) q = queue_state.find(job);  // a whole array still pending
            if (q == queue_state.end()) {
                // squeue -r lists pending array elements one by one; a non-expanded "123_[0-4]"
                // shows up when the array is held: treat any entry of the job as in flight.
                for (auto it = queue_state.begin(); it != queue_state.end(); ++it)
                    if (it->first.rfind(job + "_[", 0) == 0) q = it;
            }
            const bool pending_now = st != state_of.end() && st->second == db::TaskState::pending;
            if (q != queue_state.end() && active.count(q->second)) {
                ++report.in_flight;
                continue;
            }
            if (!queue_known) {
                ++report.in_flight;  // squeue unavailable: cannot tell
                continue;
            }
            if (!pending_now) continue;  // running under a local runner, say
            const std::string why = q != queue_state.end() ? q->second : std::string("gone from the queue");
            e["state"] = "lost";
            e["slurm_state"] = why;
            ++report.lost;
            const std::string message = "Slurm job " + element + " ended without a result (" + why +
                                        "); pending again, `silo campaign submit` sends it again and it resumes "
                                        "from its checkpoints";
            db.log_event("slurm_lost", message, task);
            {
                db::Connection& c = db.connection();
                c.prepare("UPDATE tasks SET error = ?1 WHERE id = ?2 AND state = 'pending'").bind_all(message, task).run();
            }
            out << "lost   " << element << " (task " << task << "): " << why << "\n";
        }
    }
    if (fs::exists(layout::jobs(dir))) save_jobs(dir, jobs);
    const db::StateCounts c = db.counts_by_state();
    out << "sync: " << report.done << " done, " << report.failed << " failed, " << report.in_flight
        << " in Slurm, " << report.lost << " lost; campaign: " << c.done << "/" << c.total() << " done, " << c.pending
        << " pending, " << c.failed << " failed\n";
    return report;
}

}  // namespace silo::campaign::slurm
