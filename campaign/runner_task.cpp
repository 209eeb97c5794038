// One task's `silo simulate` child: its directory lock, its arguments, the wait with a
// heartbeat, resuming or starting afresh, and the record of its result or failure.
#include <sys/wait.h>

#include <csignal>
#include <cstdio>
#include <sstream>

#include "campaign/campaign_dir.hpp"
#include "campaign/campaign_file.hpp"
#include "campaign/child_process.hpp"
#include "campaign/format.hpp"
#include "campaign/layout.hpp"
#include "campaign/recovery.hpp"
#include "campaign/resume_state.hpp"
#include "campaign/run_analysis.hpp"
#include "campaign/runner_internal.hpp"
#include "engine/io/json_file.hpp"

namespace silo::campaign::runner_internal {
using nlohmann::json;

namespace {

std::string describe_result(const db::Task& task, const db::TaskOutput& out) {
    const db::ResultRecord& r = out.result;
    std::ostringstream s;
    s << "done   " << task_label(task) << " (" << task.id << ")";
    if (task.kind == db::TaskKind::fill) {
        const json& run = r.json.value("run", json::object());
        if (run.contains("packing_fraction"))
            s << ": packing fraction " << run["packing_fraction"].get<double>() << ", column "
              << 100 * run.value("column_height", 0.0) << " cm";
        return s.str();
    }
    char q[96];
    if (r.q_kg_s)
        std::snprintf(q, sizeof q, ": Q = %.2f +- %.2f g/s", 1e3 * *r.q_kg_s, 1e3 * r.q_err_kg_s.value_or(0));
    else
        std::snprintf(q, sizeof q, ": no flow rate");
    s << q << ", " << r.classification.value_or("?") << ", " << r.exits.value_or(0) << " out";
    return s.str();
}

}  // namespace

bool Runner::beat(db::CampaignDb& db, const std::string& task_id, const std::string& worker) {
    try {
        return db.heartbeat(task_id, worker);
    } catch (const db::SqliteError& e) {
        // The database cannot grow: stop (the children checkpoint) rather than warn forever.
        if (is_disk_full(e))
            stop_for_full_disk(e.what());
        else
            post(std::string("warning: heartbeat failed, will retry: ") + e.what());
        return true;
    }
}

void Runner::note_event(db::CampaignDb& db, std::string_view kind, const std::string& message, const db::Task& task,
                        const std::string& worker) {
    try {
        db.log_event(kind, message, task.id, worker);
    } catch (const db::SqliteError& e) {
        if (is_disk_full(e)) stop_for_full_disk(e.what());
    }
}

void Runner::append_common_args(std::vector<std::string>& args, int index) const {
    for (const std::string a : {"--resume", "--quiet", "--threads"}) args.push_back(a);
    args.push_back(std::to_string(options_.threads_per_task));
    args.push_back("--backend");
    args.push_back(child_backend());
    if (const int device = device_of(index); device >= 0) {
        args.push_back("--device");
        args.push_back(std::to_string(device));
    }
}

std::vector<std::string> Runner::simulate_args(int index, const std::string& id) const {
    std::vector<std::string> args = {"simulate", layout::config_from_tasks_root(id), "--out",
                                     layout::run_dir_from_tasks_root(id)};
    append_common_args(args, index);
    return args;
}

std::optional<Ending> Runner::acquire_task_lock(db::CampaignDb& db, const std::string& worker, const db::Task& task,
                                                const fs::path& task_dir, std::optional<RunLock>& lock) {
    const Wait locked = wait_heartbeating(
        db, task, worker,
        [&] {
            if (auto acquired = RunLock::try_acquire(layout::task_lock(task_dir))) lock.emplace(std::move(*acquired));
            return lock.has_value();
        },
        options_.stale_after);
    if (locked == Wait::lost) return Ending::lost;
    if (locked == Wait::stopped) return Ending::stopped;
    if (locked == Wait::timed_out)
        return record_failure(db, worker, task, task_dir,
                              "the run directory is still locked by another process (pid in " +
                                  layout::task_lock(task_dir).string() + ")");
    return std::nullopt;
}

std::optional<Ending> Runner::start_and_wait(db::CampaignDb& db, const std::string& worker, int index,
                                             const db::Task& task, const fs::path& task_dir, RunLock& lock,
                                             bool resuming, int& status) {
    const fs::path log = layout::task_log(task_dir);
    const auto args = simulate_args(index, task.id);
    std::string command = options_.simulate_executable;
    for (const auto& a : args) command += " " + a;
    append_line(log, "== " + utc_now() + " attempt " + std::to_string(task.attempts) + " by " + worker +
                         (resuming ? ", resuming" : "") + ": " + command);
    ChildProcess child = ChildProcess::spawn(
        {options_.simulate_executable, args, layout::tasks_root(options_.campaign_dir), log, {lock.fd()}});
    lock.note_holder(child.pid());
    const int device = device_of(index);
    note_event(db, "started",
               "pid " + std::to_string(child.pid()) + ", backend " + child_backend() +
                   (device >= 0 ? ", device " + std::to_string(device) : std::string()) +
                   (resuming ? ", resuming" : ""),
               task, worker);
    std::optional<int> polled;
    const Wait waited = wait_heartbeating(db, task, worker, [&] { return (polled = child.poll()).has_value(); });
    if (waited == Wait::lost) {
        child.kill(SIGKILL);
        child.wait();
        post("lost   " + task_label(task) + " (" + task.id + "): requeued by another runner; stopped here");
        return Ending::lost;
    }
    if (waited == Wait::stopped) {
        // The child checkpoints on SIGTERM at the end of its current chunk; give it time.
        child.terminate(kStopGraceMs);
        return Ending::stopped;
    }
    status = *polled;
    return std::nullopt;
}

Ending Runner::requeue_interrupted(db::CampaignDb& db, const std::string& worker, const db::Task& task) {
    // It checkpointed on a SIGTERM that came from outside (the runner's own stop
    // was handled above, but the signal may reach both at once).
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    if (g_stop) return Ending::stopped;
    requeue_tasks_of_worker(db, worker, stop_note());
    post("note   " + task_label(task) + " (" + task.id + "): interrupted by a signal; requeued");
    return Ending::lost;
}

std::optional<Ending> Runner::run_attempts(db::CampaignDb& db, const std::string& worker, int index,
                                           const db::Task& task, const fs::path& task_dir, RunLock& lock,
                                           std::optional<json>& result, std::string& failure) {
    const fs::path run = layout::run_dir(task_dir);
    for (int start = 0; !result && start < 2; ++start) {
        const bool resuming = fs::exists(run);
        int status = 0;
        if (const auto ended = start_and_wait(db, worker, index, task, task_dir, lock, resuming, status)) return ended;
        if (WIFSIGNALED(status)) {
            // A Ctrl-C reaches the runner and its children together; give the handler a
            // moment so that an interruption is not recorded as a failure.
            std::this_thread::sleep_for(std::chrono::milliseconds(300));
            if (g_stop) return Ending::stopped;
        }
        result = read_json_file(run / "result.json");
        if (result) break;
        if (WIFEXITED(status) && WEXITSTATUS(status) == kSimulateInterrupted)
            return requeue_interrupted(db, worker, task);
        const std::string why = describe_wait_status(status) + ": " + last_error_line(layout::task_log(task_dir));
        // No space to write: not the run's fault, and starting it afresh would lose its checkpoints.
        if (is_disk_full(why)) return pause_for_full_disk(db, worker, why);
        if (resuming && start == 0 && WIFEXITED(status) && WEXITSTATUS(status) == 2) {
            // It could not continue from its checkpoint (say, run.h5 damaged by a kill in
            // the middle of a write). Starting over gives the same result, only later.
            archive_run(task_dir, "unresumable");
            note_event(db, "resume_failed", why + "; starting the run afresh", task, worker);
            if (g_stop) return Ending::stopped;
            post("note   " + task_label(task) + " (" + task.id + "): could not resume (" + why +
                 "); starting afresh");
            continue;
        }
        failure = why;
    }
    return std::nullopt;
}

Ending Runner::analyse_beside_heartbeat(db::CampaignDb& db, const std::string& worker, const db::Task& task,
                                        const fs::path& task_dir, const json& result) {
    // The analysis of a large run (coarse graining its snapshots, hashing its files) can take
    // minutes: it runs beside the heartbeat, or the task would look dead meanwhile.
    auto analysis =
        std::async(std::launch::async, [&] { return analyse_finished_run(task, options_.campaign_dir, result); });
    // A stop request waits for it: the run is finished, only its record is missing.
    const Wait analysed = wait_heartbeating(
        db, task, worker,
        [&] { return analysis.wait_for(std::chrono::seconds(0)) == std::future_status::ready; },
        std::nullopt, /*stoppable=*/false);
    analysis.wait();  // cannot be cancelled; it only reads
    if (analysed == Wait::lost) return Ending::lost;
    return record_analysis(db, worker, task, task_dir, analysis);
}

Ending Runner::run_task(db::CampaignDb& db, const std::string& worker, int index, const db::Task& task) {
    const fs::path task_dir = layout::task_dir(options_.campaign_dir, task.id);
    const fs::path run = layout::run_dir(task_dir);
    fs::create_directories(task_dir);

    std::optional<RunLock> lock;
    if (const auto ended = acquire_task_lock(db, worker, task, task_dir, lock)) return *ended;

    write_json_atomically(layout::task_config(task_dir), simulate_config_of(task));
    // A result.json already there: an earlier worker finished the run and died before
    // recording it. The run is not repeated, only analysed.
    std::optional<json> result = read_json_file(run / "result.json");
    std::string failure;
    if (const auto ended = run_attempts(db, worker, index, task, task_dir, *lock, result, failure)) return *ended;
    if (result && result->value("status", "") == "failed")
        failure = "run failed: " + result->value("stop_reason", std::string("(no reason given)"));
    if (!failure.empty()) return record_failure(db, worker, task, task_dir, failure);
    return analyse_beside_heartbeat(db, worker, task, task_dir, *result);
}

std::vector<db::Task> Runner::prepare_resumes(db::CampaignDb& db, const std::string& worker,
                                              const std::vector<db::Task>& tasks) {
    std::vector<db::Task> ready;
    for (const db::Task& task : tasks) {
        if (layout::task_id_problem(task.id)) {  // refused by name in run_task / run_batch
            ready.push_back(task);
            continue;
        }
        const fs::path task_dir = layout::task_dir(options_.campaign_dir, task.id);
        const fs::path run = layout::run_dir(task_dir);
        // Looked at only under the run's lock: a child of a runner that died may still write.
        std::optional<RunLock> lock =
            fs::exists(run) ? RunLock::try_acquire(layout::task_lock(task_dir)) : std::optional<RunLock>();
        if (!lock) {
            ready.push_back(task);
            continue;
        }
        const auto [event, note] = prepare_resume(task_dir);
        lock.reset();
        if (!event.empty()) {
            note_event(db, event, note, task, worker);
            post("note   " + task_label(task) + " (" + task.id + "): " + note);
            if (tasks.size() > 1) {
                // Its starting step is no longer the batch's: it runs on its own, claimed anew.
                requeue_task(db, task.id, worker, "its checkpoints changed before the start: " + note);
                continue;
            }
        }
        ready.push_back(task);
    }
    return ready;
}

Ending Runner::record_analysis(db::CampaignDb& db, const std::string& worker, const db::Task& task,
                               const fs::path& task_dir, std::future<db::TaskOutput>& analysis) {
    db::TaskOutput output;
    try {
        output = analysis.get();
    } catch (const std::exception& e) {
        return record_failure(db, worker, task, task_dir, std::string("analysis failed: ") + e.what());
    }
    bool recorded = false;
    try {
        recorded = db.complete(task.id, worker, output);
    } catch (const db::SqliteError& e) {
        if (!is_disk_full(e)) throw;
        // Rolled back as a whole: the run stays finished on disk (result.json, its checkpoints)
        // and the next start analyses and records it without running it again.
        stop_for_full_disk(e.what());
        return Ending::stopped;
    }
    if (!recorded) {
        post("lost   " + task_label(task) + " (" + task.id + "): requeued by another runner; result dropped");
        return Ending::lost;
    }
    std::error_code ignored;
    fs::remove_all(layout::run_dir(task_dir) / "checkpoints", ignored);
    post(describe_result(task, output));
    return Ending::done;
}

void Runner::stop_for_full_disk(const std::string& reason) {
    const bool first = !g_disk_full.exchange(true);
    g_stop.store(true);
    if (first) post("paused: the disk is full (" + reason + ")");
}

Ending Runner::pause_for_full_disk(db::CampaignDb& db, const std::string& worker, const std::string& reason) {
    stop_for_full_disk(reason);
    try {
        requeue_tasks_of_worker(db, worker, stop_note());
    } catch (const std::exception&) {
        // The database may be on the full disk too: the next start gives the task back (recovery).
    }
    return Ending::stopped;
}

Ending Runner::record_failure(db::CampaignDb& db, const std::string& worker, const db::Task& task,
                              const fs::path& task_dir, const std::string& reason) {
    // A run's own stop reason ("run failed: ...", from its result.json) is the physics' verdict:
    // it fails the attempt whatever its words.
    if (reason.rfind("run failed: ", 0) != 0 && is_disk_full(reason))
        return pause_for_full_disk(db, worker, reason);
    archive_run(task_dir, "failed");
    std::optional<db::TaskState> state;
    try {
        state = db.fail(task.id, worker, reason);
    } catch (const db::SqliteError& e) {
        // The failure is not recorded and the attempt not charged: the run, archived as failed,
        // starts afresh at the next start.
        if (is_disk_full(e)) return pause_for_full_disk(db, worker, e.what());
        throw;
    }
    if (!state) return Ending::lost;
    post(std::string(*state == db::TaskState::failed ? "FAILED " : "failed ") + task_label(task) + " (" +
         task.id + "), attempt " + std::to_string(task.attempts) + " of " + std::to_string(task.max_attempts) +
         (*state == db::TaskState::failed ? ", giving up" : ", will retry") + ": " + reason);
    return Ending::failed;
}

}  // namespace silo::campaign::runner_internal
