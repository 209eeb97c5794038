// `silo campaign submit`: the pending tasks into job arrays, their sbatch scripts and manifests,
// and sbatch (slurm.hpp).

#include <algorithm>
#include <cctype>
#include <map>
#include <optional>
#include <ostream>
#include <regex>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "campaign/batching.hpp"
#include "campaign/child_process.hpp"
#include "campaign/format.hpp"
#include "campaign/layout.hpp"
#include "campaign/slurm.hpp"
#include "campaign/slurm_internal.hpp"
#include "db/campaign_db.hpp"
#include "engine/core/names.hpp"

namespace silo::campaign::slurm {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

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

namespace {

// The campaign's name and its tasks as the database has them.
struct CampaignTasks {
    std::string name = "campaign";
    std::vector<db::Task> pending;
    std::map<std::string, db::TaskState> state_of;
};

CampaignTasks read_tasks(const fs::path& dir) {
    CampaignTasks c;
    db::CampaignDb db = db::CampaignDb::open(campaign::layout::database(dir));
    if (auto info = db.campaign()) c.name = info->name;
    for (const auto& t : db.tasks()) {
        c.state_of[t.id] = t.state;
        if (t.state == db::TaskState::pending) c.pending.push_back(t);
    }
    return c;
}

// What goes out now: the pending tasks neither in Slurm nor finished, a discharge only where its
// fill is done, goes out now, or is in flight (then its job is a dependency).
struct Selection {
    std::vector<db::Task> fills, discharges;
    std::set<std::string> fill_dependencies;  // job ids of fills submitted earlier, still in flight
    int skipped_in_flight = 0, skipped_blocked = 0;
};

Selection select_tasks(const fs::path& dir, const CampaignTasks& c, const std::map<std::string, std::string>& in_flight) {
    Selection sel;
    const auto gone = [&](const db::Task& t) {
        return in_flight.count(t.id) || fs::exists(layout::result(campaign::layout::task_dir(dir, t.id)));
    };
    std::set<std::string> fills_now;
    for (const auto& t : c.pending) {
        if (gone(t)) {
            ++sel.skipped_in_flight;
            continue;
        }
        if (t.kind == db::TaskKind::fill) {
            sel.fills.push_back(t);
            fills_now.insert(t.id);
        }
    }
    for (const auto& t : c.pending) {
        if (t.kind != db::TaskKind::discharge || gone(t)) continue;
        const std::string fill = t.depends_on.value_or("");
        if (!fill.empty() && !fills_now.count(fill)) {
            const auto s = c.state_of.find(fill);
            const bool done = s != c.state_of.end() && s->second == db::TaskState::done;
            if (!done) {
                if (auto f = in_flight.find(fill); f != in_flight.end()) {
                    sel.fill_dependencies.insert(f->second);
                } else {
                    ++sel.skipped_blocked;  // its fill failed (or waits for a sync): not now
                    continue;
                }
            }
        }
        sel.discharges.push_back(t);
    }
    return sel;
}

// The name is checked when the campaign file is read (engine/core/names.hpp); a database from
// before that rule may hold anything, and the name goes into script text: keep only the safe
// characters (docs/security.md).
std::string script_safe_name(const std::string& name) {
    std::string safe;
    for (char ch : name) safe += std::isalnum(static_cast<unsigned char>(ch)) || ch == '-' || ch == '.' ? ch : '_';
    if (safe.size() > kMaxNameLength) safe.resize(kMaxNameLength);
    return safe;
}

// The job names' prefix: letters and digits of the name only.
std::string job_name_prefix(const std::string& safe_name) {
    std::string prefix = "silo-";
    for (char ch : safe_name) prefix += std::isalnum(static_cast<unsigned char>(ch)) ? ch : '_';
    return prefix;
}

// What one submission shares between its arrays.
struct Submission {
    const SubmitOptions& o;
    fs::path dir;
    std::string campaign_name, job_prefix, exe;
    int per_element = 1;
    Selection selection;
    json jobs;
    std::vector<std::string> fill_jobs;  // of this submission
};

// One job array: elements [begin, end) of one pass.
struct JobArray {
    int number = 0;
    const char* kind = "fill";
    bool discharges = false;
    json manifest;
    std::size_t tasks = 0;
    int elements = 0;
    std::string dependency, what;
};

JobArray plan_array(const Submission& sub, int number, bool discharges, const std::vector<Element>& elements,
                    std::size_t begin, std::size_t end) {
    const SubmitOptions& o = sub.o;
    JobArray a;
    a.number = number;
    a.discharges = discharges;
    a.kind = discharges ? "discharge" : "fill";
    a.manifest = {{"campaign_dir", sub.dir.string()}, {"array", number}, {"kind", a.kind},
                  {"threads", o.cpus_per_task}, {"backend", o.gpus_per_task > 0 ? "cuda" : "cpu"},
                  {"runs_per_element", sub.per_element}, {"tasks", json::array()}};
    for (std::size_t k = begin; k < end; ++k) {
        for (const db::Task& t : elements[k]) {
            json e = task_to_json(t);
            e["index"] = static_cast<int>(k - begin);
            a.manifest["tasks"].push_back(e);
            ++a.tasks;
        }
    }
    a.elements = static_cast<int>(end - begin);
    if (discharges) {
        std::set<std::string> deps = sub.selection.fill_dependencies;
        for (const auto& j : sub.fill_jobs) deps.insert(j);
        // afterany, not afterok: one failed fill must not block every discharge of the array;
        // the worker checks that its own fill is finished (exit 3 if not).
        for (const auto& j : deps) a.dependency += (a.dependency.empty() ? "afterany:" : ":") + j;
        if (o.dry_run && !sub.selection.fills.empty())
            a.dependency += (a.dependency.empty() ? "afterany:" : ":") + std::string("<job id of the fill array(s)>");
    }
    const int count = a.elements;
    a.what = std::to_string(a.tasks) + " " + a.kind + (a.tasks == 1 ? "" : "s") +
             (static_cast<int>(a.tasks) == count
                  ? std::string()
                  : " in " + std::to_string(count) + (count == 1 ? " element (" : " elements (") +
                        std::to_string(sub.per_element) + " runs batched per element)");
    return a;
}

std::string sbatch_script(const Submission& sub, const JobArray& a) {
    const SubmitOptions& o = sub.o;
    const fs::path& dir = sub.dir;
    const int n = a.number;
    std::ostringstream s;
    s << "#!/bin/bash\n"
      << "# silo campaign " << sub.campaign_name << ": " << a.what << ", array " << n
      << " (written by `silo campaign submit`)\n"
      << "# array index -> task id: " << layout::manifest(dir, n).string() << "\n";
    if (!a.dependency.empty()) s << "# submitted with --dependency=" << a.dependency << "\n";
    s << "#SBATCH --job-name=" << sub.job_prefix << "-" << a.kind << "-" << n << "\n"
      << "#SBATCH --array=0-" << a.elements - 1;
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
      << "exec " << shell_quote(sub.exe) << " campaign worker " << shell_quote(dir.string())
      << " --index \"$SLURM_ARRAY_TASK_ID\" --manifest " << shell_quote(layout::manifest(dir, n).string()) << "\n";
    return s.str();
}

void print_dry_run(const Submission& sub, const JobArray& a, const std::string& script, std::ostream& out) {
    out << "==== " << layout::script(sub.dir, a.number).string() << " (dry run: not written, not submitted)\n"
        << script;
    for (const auto& e : a.manifest["tasks"])
        out << "#   index " << e["index"].get<int>() << " -> " << e["id"].get<std::string>() << " "
            << printable(e["params"].value("label", "")) << "\n";
}

// sbatch's job id, or nothing with the reason on `err`.
std::optional<std::string> run_sbatch(const fs::path& script, const std::string& dependency, std::ostream& err) {
    std::vector<std::string> argv = {"sbatch", "--parsable"};
    if (!dependency.empty()) argv.push_back("--dependency=" + dependency);
    argv.push_back(script.string());
    const Captured c = run_program(argv);
    if (!c.ok()) {
        err << "silo: campaign submit: sbatch failed for " << script.string() << " ("
            << (c.started ? describe_wait_status(c.status) : "not started") << "): " << trim(c.err) << "\n";
        return std::nullopt;
    }
    std::string job = trim(c.out);
    if (const auto semi = job.find(';'); semi != std::string::npos) job.resize(semi);
    if (job.empty() || job.find_first_not_of("0123456789") != std::string::npos) {
        err << "silo: campaign submit: cannot read the job id from sbatch's output '" << trim(c.out) << "'\n";
        return std::nullopt;
    }
    return job;
}

// The array's entry in jobs.json: one element key per task, "INDEX", or "INDEX/K" for the K-th
// run of a batched element.
json jobs_entry(const Submission& sub, const JobArray& a, const std::string& job) {
    const int n = a.number;
    json entry = {{"array", n}, {"job_id", job}, {"kind", a.kind},
                  {"script", layout::script(sub.dir, n).string()}, {"manifest", layout::manifest(sub.dir, n).string()},
                  {"dependency", a.dependency.empty() ? json(nullptr) : json(a.dependency)},
                  {"submitted_at", utc_now()}, {"elements", json::object()}};
    std::map<int, int> runs_of;
    for (const auto& e : a.manifest["tasks"]) ++runs_of[e["index"].get<int>()];
    std::map<int, int> next;
    for (const auto& e : a.manifest["tasks"]) {
        const int index = e["index"].get<int>();
        const std::string key = runs_of[index] == 1 ? std::to_string(index)
                                                    : std::to_string(index) + "/" + std::to_string(next[index]++);
        entry["elements"][key] = {{"task", e["id"]}, {"state", "submitted"}};
    }
    return entry;
}

// Writes the manifest and the script, submits, and records the job: 0, or 1 where sbatch failed.
int submit_array(Submission& sub, const JobArray& a, std::ostream& out, std::ostream& err) {
    const std::string script = sbatch_script(sub, a);
    if (sub.o.dry_run) {
        print_dry_run(sub, a, script, out);
        return 0;
    }
    const int n = a.number;
    write_atomically(layout::manifest(sub.dir, n), a.manifest.dump(2) + "\n");
    write_atomically(layout::script(sub.dir, n), script);
    const std::optional<std::string> job = run_sbatch(layout::script(sub.dir, n), a.dependency, err);
    if (!job) return 1;
    if (!a.discharges) sub.fill_jobs.push_back(*job);
    sub.jobs["submissions"].push_back(jobs_entry(sub, a, *job));
    save_jobs(sub.dir, sub.jobs);
    {
        db::CampaignDb db = db::CampaignDb::open(campaign::layout::database(sub.dir));
        db.log_event("slurm_submitted", "job " + *job + ": array " + std::to_string(n) + " of " + a.what +
                                            (a.dependency.empty() ? "" : ", --dependency=" + a.dependency));
    }
    out << "submitted job " << *job << ": " << a.what << " (" << layout::script(sub.dir, n).string() << ")\n";
    return 0;
}

}  // namespace

int submit(const SubmitOptions& o, std::ostream& out, std::ostream& err) {
    validate(o);
    const fs::path dir = fs::absolute(o.campaign_dir).lexically_normal();
    if (!fs::exists(campaign::layout::database(dir)))
        throw std::runtime_error("no campaign in '" + dir.string() + "' (no campaign.db): run `silo campaign init` first");
    // Results of earlier arrays first, and the lost elements: only what is not done goes out.
    if (!o.dry_run && fs::exists(layout::jobs(dir))) (void)sync(dir, out);
    const CampaignTasks tasks = read_tasks(dir);
    json jobs = load_jobs(dir);
    Selection sel = select_tasks(dir, tasks, tasks_in_flight(jobs));
    if (sel.fills.empty() && sel.discharges.empty()) {
        out << "nothing to submit: " << sel.skipped_in_flight << " tasks in Slurm or waiting for `silo campaign sync`, "
            << sel.skipped_blocked << " waiting for a fill that is not done\n";
        return 0;
    }
    const int max_array = o.max_array_size > 0 ? o.max_array_size : site_max_array_size();
    const std::string exe =
        o.silo_executable.empty() ? fs::read_symlink("/proc/self/exe").string() : o.silo_executable;
    const std::string name = script_safe_name(tasks.name);
    const int per_element = o.runs_per_element > 0 ? o.runs_per_element : (o.gpus_per_task > 0 ? 16 : 1);
    Submission sub{o, dir, name, job_name_prefix(name), exe, per_element, std::move(sel), std::move(jobs), {}};
    if (!o.dry_run) fs::create_directories(layout::dir(dir) / "logs");
    int number = next_array_number(dir);
    int arrays = 0;
    const Selection& chosen = sub.selection;
    for (const bool discharges : {false, true}) {
        const std::vector<Element> elements =
            group_into_elements(discharges ? chosen.discharges : chosen.fills, per_element);
        for (std::size_t begin = 0; begin < elements.size(); begin += static_cast<std::size_t>(max_array)) {
            const std::size_t end = std::min(elements.size(), begin + static_cast<std::size_t>(max_array));
            ++arrays;
            if (submit_array(sub, plan_array(sub, number++, discharges, elements, begin, end), out, err) != 0) return 1;
        }
    }
    if (o.dry_run)
        out << "dry run: " << arrays << " array(s), " << chosen.fills.size() << " fills and " << chosen.discharges.size()
            << " discharges; nothing written or submitted (MaxArraySize " << max_array << ")\n";
    return 0;
}

}  // namespace silo::campaign::slurm
