// `silo campaign worker`: one array element's tasks in their task directories, results written
// there for sync; never opens the database (slurm.hpp).

#include <fcntl.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <optional>
#include <ostream>
#include <set>
#include <thread>

#include <nlohmann/json.hpp>

#include "campaign/batching.hpp"
#include "campaign/campaign_dir.hpp"
#include "campaign/campaign_file.hpp"
#include "campaign/child_process.hpp"
#include "campaign/format.hpp"
#include "campaign/layout.hpp"
#include "campaign/resume_state.hpp"
#include "campaign/run_analysis.hpp"
#include "campaign/run_lock.hpp"
#include "campaign/slurm.hpp"
#include "campaign/slurm_internal.hpp"
#include "campaign/slurm_notes.hpp"
#include "db/campaign_db.hpp"
#include "engine/io/json_file.hpp"

namespace silo::campaign::slurm {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

bool fill_finished_on_disk(const fs::path& campaign_dir, const std::string& fill_id) {
    const fs::path run = campaign::layout::run_dir(campaign::layout::task_dir(campaign_dir, fill_id));
    const auto result = read_json_file(run / "result.json");
    if (!result) return false;
    const std::string status = result->value("status", "");
    return (status == "completed" || status == "clogged") && fs::exists(run / "final_state.ckpt");
}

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

std::string env_or(const char* name, const std::string& fallback) {
    const char* v = std::getenv(name);
    return v && *v ? std::string(v) : fallback;
}

// One task of the element, its directory locked (the fd is kept by the children).
struct Member {
    db::Task task;
    fs::path task_dir;
    std::shared_ptr<const RunLock> lock;  // shared by the copies of the member in a batch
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

// What the worker did with a task's run directory, where the local runner would write an event:
// in the Slurm log, the task's log and its notes, which `campaign sync` makes events
// (slurm_notes.hpp). A note that cannot be written is not worth the run: the logs still say it.
void note(const WorkerContext& w, const Member& m, const std::string& event, const std::string& text) {
    append_line(campaign::layout::task_log(m.task_dir),
                "== " + utc_now() + " slurm " + w.worker + ", " + event + ": " + text);
    w.err << "silo campaign worker: note " << m.task.id << ": " << text << "\n";
    try {
        add_worker_note(m.task_dir, w.worker, {event, text});
    } catch (const std::exception& e) {
        w.err << "silo: campaign worker: " << e.what() << "\n";
    }
}

// Before its child starts, under its lock: a run whose checkpoint state is gone or unreadable is
// archived and starts afresh, a damaged newest checkpoint is set aside, as the local runner does
// (resume_state.hpp), and the Slurm log and the task's log say so; `silo simulate --resume` alone
// would start such a run afresh without a word.
void prepare_member(const WorkerContext& w, const Member& m) {
    if (!fs::exists(campaign::layout::run_dir(m.task_dir))) return;
    const ResumePreparation done = prepare_resume(m.task_dir);
    if (!done.event.empty()) note(w, m, done.event, done.note);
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
        ChildProcess child = ChildProcess::spawn(
            {"/proc/self/exe", call.args, campaign::layout::tasks_root(w.dir), log, {m.lock->fd()}});
        const int status = wait_forwarding_stop(child);
        result = read_json_file(run / "result.json");
        if (result) break;
        const std::string why = describe_wait_status(status) + ": " + last_error_line(log);
        if (resuming && start == 0 && WIFEXITED(status) && WEXITSTATUS(status) == 2) {
            archive_run(m.task_dir, "unresumable");
            note(w, m, "resume_failed", why + "; starting the run afresh");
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
// The members may continue from different steps (each keeps its own in the batch).
bool run_batch(const WorkerContext& w, const std::vector<Member>& members) {
    std::vector<db::Task> tasks;
    for (const Member& m : members) tasks.push_back(m.task);
    const fs::path batch_file = write_batch_file(w.dir, tasks);
    const fs::path batch_log = fs::path(batch_file).replace_extension(".log");
    const SimulateCall call = simulate_call(w, {"simulate", "--batch", batch_file.string()});
    const std::string& command = call.command;
    for (const Member& m : members)
        append_line(campaign::layout::task_log(m.task_dir),
                    "== " + utc_now() + " slurm " + w.worker + ", in a batch of " + std::to_string(members.size()) +
                        (resume_step(w.dir, m.task.id) > 0 ? ", resuming" : "") + " (output in batches/" +
                        batch_log.filename().string() + "): " + command);
    append_line(batch_log, "== " + utc_now() + " slurm " + w.worker + ": " + command);
    std::vector<int> fds;
    for (const Member& m : members) fds.push_back(m.lock->fd());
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
        Member m{t, campaign::layout::task_dir(dir, t.id), nullptr};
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
        auto lock = RunLock::acquire_within(campaign::layout::task_lock(m.task_dir), std::chrono::seconds(120));
        if (!lock) {
            err << "silo: campaign worker: " << campaign::layout::task_lock(m.task_dir).string()
                << " is held by another process; " << t.id << " not run\n";
            ++waiting;
            continue;
        }
        m.lock = std::make_shared<const RunLock>(std::move(*lock));
        members.push_back(m);
    }

    // Finished runs are only analysed; the others go in one batch, whatever step each continues
    // from (a batch keeps each run's own step).
    bool all = true;
    std::vector<Member> batch;
    for (const Member& m : members) {
        prepare_member(w, m);
        if (resume_step(dir, m.task.id) < 0) {
            write_task_result(w, m, read_json_file(campaign::layout::run_dir(m.task_dir) / "result.json"), "");
            continue;
        }
        batch.push_back(m);
    }
    if (!batch.empty()) {
        if (g_worker_stop.load()) all = false;
        else all = batch.size() == 1 ? run_single(w, batch[0]) : run_batch(w, batch);
    }
    if (!all) return 1;
    return waiting > 0 ? 3 : 0;
}

}  // namespace silo::campaign::slurm
