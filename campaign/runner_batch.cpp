// Batches: compatible pending tasks claimed together and advanced by one
// `silo simulate --batch` child; each member recorded as soon as it finishes.
#include <sys/wait.h>

#include "campaign/batching.hpp"
#include "campaign/child_process.hpp"
#include "campaign/format.hpp"
#include "campaign/layout.hpp"
#include "campaign/recovery.hpp"
#include "campaign/run_analysis.hpp"
#include "campaign/runner_internal.hpp"
#include "engine/io/json_file.hpp"

namespace silo::campaign::runner_internal {
using nlohmann::json;

std::vector<db::Task> Runner::claim_batch_mates(db::CampaignDb& db, const std::string& worker, const db::Task& first) {
    std::vector<db::Task> batch = {first};
    if (options_.batch_size <= 1) return batch;
    const std::int64_t step = resume_step(first.id);
    const json signature = batch_signature(first);
    while (static_cast<int>(batch.size()) < options_.batch_size && !g_stop && take_claim()) {
        std::optional<db::Task> mate;
        try {
            mate = db.claim_next(worker, first.kind, [&](const db::Task& t) {
                const std::int64_t s = resume_step(t.id);
                return same_start(s, step) && batch_signature(t) == signature;
            });
        } catch (const db::SqliteError&) {
            claims_left_.fetch_add(1);
            break;  // busy: run what we have
        }
        if (!mate) {
            claims_left_.fetch_add(1);
            break;
        }
        batch.push_back(*mate);
    }
    return batch;
}

Ending Runner::run_batch(db::CampaignDb& db, const std::string& worker, int index, std::vector<db::Task> tasks) {
    // Each member's directory lock, held by this worker and the child (fds 3, 4, ...). A
    // member whose directory is busy waits for another batch.
    std::vector<RunLock> locks;
    std::vector<db::Task> members;
    for (const db::Task& t : tasks) {
        const fs::path task_dir = layout::task_dir(options_.campaign_dir, t.id);
        fs::create_directories(task_dir);
        if (auto lock = RunLock::try_acquire(layout::task_lock(task_dir))) {
            locks.push_back(std::move(*lock));
            members.push_back(t);
        } else {
            requeue_task(db, t.id, worker, "its run directory was locked by another process; it waits");
        }
    }
    if (members.empty()) return Ending::lost;
    const fs::path batch_file = write_batch_file(options_.campaign_dir, members);
    const std::string name = batch_file.stem().string();
    const fs::path batch_log = fs::path(batch_file).replace_extension(".log");
    std::vector<std::string> args = {"simulate", "--batch", fs::absolute(batch_file).string()};
    append_common_args(args, index);
    std::string command = options_.simulate_executable;
    for (const auto& a : args) command += " " + a;
    for (const db::Task& t : members)
        append_line(layout::task_log(layout::task_dir(options_.campaign_dir, t.id)),
                    "== " + utc_now() + " attempt " + std::to_string(t.attempts) + " by " + worker + ", in a batch of " +
                        std::to_string(members.size()) + " (output in batches/" + name + ".log): " + command);
    append_line(batch_log, "== " + utc_now() + " by " + worker + ": " + command);
    std::vector<int> fds;
    for (const RunLock& l : locks) fds.push_back(l.fd());
    ChildProcess child = ChildProcess::spawn(
        {options_.simulate_executable, args, layout::tasks_root(options_.campaign_dir), batch_log, fds});
    for (const RunLock& l : locks) l.note_holder(child.pid());
    for (const db::Task& t : members) {
        try {
            const int device = device_of(index);
            db.log_event("started",
                         "pid " + std::to_string(child.pid()) + ", backend " + child_backend() +
                             (device >= 0 ? ", device " + std::to_string(device) : std::string()) + ", batch of " +
                             std::to_string(members.size()) + (resume_step(t.id) > 0 ? ", resuming" : ""),
                         t.id, worker);
        } catch (const db::SqliteError&) {
        }
    }

    // Members: pending -> analysing (its result.json appeared) -> recorded.
    std::vector<bool> recorded(members.size(), false);
    std::vector<std::optional<std::future<db::TaskOutput>>> analyses(members.size());
    bool any_failed = false, any_done = false;
    auto record = [&](std::size_t k) {
        recorded[k] = true;
        const Ending e = record_analysis(db, worker, members[k],
                                         layout::task_dir(options_.campaign_dir, members[k].id), *analyses[k]);
        count_ending(e);
        any_done = any_done || e == Ending::done;
        any_failed = any_failed || e == Ending::failed;
    };
    // Starts the analysis of members whose result.json appeared; records those analysed.
    auto harvest = [&] {
        for (std::size_t k = 0; k < members.size(); ++k) {
            if (recorded[k]) continue;
            const db::Task& t = members[k];
            const fs::path task_dir = layout::task_dir(options_.campaign_dir, t.id);
            if (!analyses[k]) {
                const auto result = read_json_file(layout::run_dir(task_dir) / "result.json");
                if (!result) continue;
                if (result->value("status", "") == "failed") {
                    recorded[k] = true;
                    record_failure(db, worker, t, task_dir,
                                   "run failed: " + result->value("stop_reason", std::string("(no reason given)")));
                    count_ending(Ending::failed);
                    any_failed = true;
                    continue;
                }
                analyses[k] = std::async(std::launch::async, [this, t, r = *result] {
                    return analyse_finished_run(t, options_.campaign_dir, r);
                });
            }
            if (analyses[k]->wait_for(std::chrono::seconds(0)) == std::future_status::ready) record(k);
        }
    };
    auto next_beat = SteadyClock::now() + options_.heartbeat_interval;
    std::optional<int> status;
    bool lost = false;
    for (;;) {
        status = child.poll();
        harvest();
        if (status) break;
        if (g_stop) {
            // The child checkpoints on SIGTERM at the end of its current chunk.
            child.terminate(kStopGraceMs);
            for (std::size_t k = 0; k < members.size(); ++k)
                if (analyses[k] && !recorded[k]) record(k);
            return Ending::stopped;
        }
        if (SteadyClock::now() >= next_beat) {
            for (std::size_t k = 0; k < members.size(); ++k)
                if (!recorded[k] && !beat(db, members[k].id, worker)) lost = true;
            next_beat = SteadyClock::now() + options_.heartbeat_interval;
        }
        if (lost) {
            // Another runner took a member over (this worker looked dead): stop the batch,
            // give the others back; all of them resume from their checkpoints.
            child.terminate(kStopGraceMs);
            for (std::size_t k = 0; k < members.size(); ++k)
                if (!recorded[k]) requeue_task(db, members[k].id, worker, "its batch was stopped (a member was taken over)");
            post("lost   batch " + name + ": a member was requeued by another runner; the batch was stopped");
            return Ending::lost;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    // Wait for the last analyses, heartbeating (they can take minutes).
    for (;;) {
        harvest();
        bool pending = false;
        for (std::size_t k = 0; k < members.size(); ++k) pending = pending || (analyses[k] && !recorded[k]);
        if (!pending) break;
        if (SteadyClock::now() >= next_beat) {
            for (std::size_t k = 0; k < members.size(); ++k)
                if (!recorded[k]) beat(db, members[k].id, worker);
            next_beat = SteadyClock::now() + options_.heartbeat_interval;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    // Members without a result.json.
    std::vector<db::Task> unfinished;
    for (std::size_t k = 0; k < members.size(); ++k)
        if (!recorded[k]) unfinished.push_back(members[k]);
    if (unfinished.empty()) return any_failed && !any_done ? Ending::failed : Ending::done;
    const std::string why = describe_wait_status(*status) + ": " + last_error_line(batch_log);
    if (WIFEXITED(*status) && WEXITSTATUS(*status) == kSimulateInterrupted) {
        std::this_thread::sleep_for(std::chrono::milliseconds(300));
        if (g_stop) return Ending::stopped;
        for (const db::Task& t : unfinished)
            requeue_task(db, t.id, worker, stop_note());
        post("note   batch " + name + ": interrupted by a signal; its runs were requeued");
        return Ending::lost;
    }
    if (WIFSIGNALED(*status)) {
        std::this_thread::sleep_for(std::chrono::milliseconds(300));
        if (g_stop) return Ending::stopped;
    }
    // The batch could not run (a member's checkpoint unreadable, a config refused, a crash):
    // its unfinished members run one by one, each with the single-run recovery rules.
    post("note   batch " + name + " ended without finishing " + std::to_string(unfinished.size()) + " run(s) (" + why +
         "); running them one by one");
    locks.clear();
    Ending last = Ending::done;
    for (const db::Task& t : unfinished) {
        if (g_stop) return Ending::stopped;
        last = run_task(db, worker, index, t);
        count_ending(last);
        if (last == Ending::stopped) return last;
    }
    return last;
}

}  // namespace silo::campaign::runner_internal
