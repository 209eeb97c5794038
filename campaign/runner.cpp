// The workers of `silo campaign run`: each claims a task (or a batch), runs it, records it, and
// claims the next until nothing is left, the claims are spent or the runner stops.
#include "campaign/runner.hpp"

#include <sqlite3.h>

#include <csignal>
#include <cstdlib>
#include <system_error>

#include "campaign/campaign_dir.hpp"
#include "campaign/child_process.hpp"
#include "campaign/format.hpp"
#include "campaign/layout.hpp"
#include "campaign/recovery.hpp"
#include "campaign/runner_internal.hpp"

namespace silo::campaign::runner_internal {

namespace {

// Test aid (docs/campaign.md, "Testing aids"): SILO_CAMPAIGN_CRASH_AT=OPERATION[:N] kills the
// whole runner with SIGKILL just before the N-th (default first) commit of that database
// operation ("complete", "claim_next", "heartbeat", "fail"), i.e. while it holds the write lock.
void install_crash_hook(db::CampaignDb& db) {
    const char* spec = std::getenv("SILO_CAMPAIGN_CRASH_AT");
    if (!spec || !*spec) return;
    std::string text = spec;
    int nth = 1;
    if (const auto colon = text.find(':'); colon != std::string::npos) {
        nth = std::max(1, std::atoi(text.c_str() + colon + 1));
        text.resize(colon);
    }
    static std::atomic<int> seen{0};
    db.set_fault_hook([operation = text, nth](std::string_view op) {
        if (op == operation && seen.fetch_add(1) + 1 == nth) ::kill(getpid(), SIGKILL);
    });
}

}  // namespace

RunnerReport Runner::run() {
    const fs::path db_path = layout::database(options_.campaign_dir);
    db::CampaignDb db = db::CampaignDb::open(db_path);
    // Every claim writes: a runner that cannot write would only retry forever.
    require_writable(db.read_only(), db_path, "run", "records every step there");
    const auto info = db.campaign();
    report_.requeued_at_start = static_cast<int>(recover(db));
    const db::StateCounts counts = db.counts_by_state();
    if (!quiet_) {
        display_ << "campaign " << (info ? info->name : "?") << " in " << options_.campaign_dir.string()
                 << ": " << counts.total() << " tasks (" << counts.done << " done, " << counts.pending
                 << " pending, " << counts.running << " running elsewhere, " << counts.failed
                 << " failed); " << options_.workers << " worker" << (options_.workers == 1 ? "" : "s")
                 << ", backend " << options_.backend;
        if (!options_.devices.empty()) {
            display_ << ", devices";
            for (int d : options_.devices) display_ << " " << d;
            if (options_.fake_devices) display_ << " (fake: SILO_FAKE_GPUS, on the CPU)";
        }
        display_ << ", " << options_.threads_per_task << " thread" << (options_.threads_per_task == 1 ? "" : "s")
                 << " per task\n";
        if (report_.requeued_at_start > 0)
            display_ << "resuming " << report_.requeued_at_start
                     << " tasks left running by a worker that is gone\n";
        display_.flush();
    }
    active_workers_ = options_.workers;
    std::vector<std::thread> workers;
    try {
        for (int k = 0; k < options_.workers; ++k) workers.emplace_back([this, k] { worker_main(k); });
    } catch (const std::system_error& e) {
        // No more threads to be had: the started workers put back what they claimed and stop.
        g_stop.store(true);
        {
            std::lock_guard lock(mutex_);
            active_workers_ = static_cast<int>(workers.size());
        }
        for (auto& t : workers) t.join();
        throw std::runtime_error("cannot start " + std::to_string(options_.workers) + " workers (" +
                                 std::to_string(workers.size()) + " started: " + e.what() + "); use fewer --workers");
    }
    supervise(db);
    for (auto& t : workers) t.join();
    report_.stopped = g_stop.load();
    report_.budget_spent = g_budget_spent.load();
    report_.disk_full = g_disk_full.load();
    if (!g_cannot_start) report_.cannot_start.clear();
    report_.counts = db.counts_by_state();
    return report_;
}

std::size_t Runner::recover(db::CampaignDb& db) {
    std::size_t n = 0;
    try {
        n += requeue_dead_workers(db).size();
        n += db.requeue_stale(options_.stale_after).size();
    } catch (const std::exception& e) {
        if (is_disk_full(e))
            stop_for_full_disk(e.what());
        else
            post(std::string("warning: could not look for tasks of dead workers: ") + e.what());
    }
    return n;
}

void Runner::worker_main(int index) {
    const std::string worker = make_worker_id(index);
    try {
        db::CampaignDb db = db::CampaignDb::open(layout::database(options_.campaign_dir));
        install_crash_hook(db);
        while (!g_stop) {
            if (!take_claim()) break;  // --max-tasks reached
            std::optional<db::Task> task;
            try {
                task = db.claim_next(worker, std::nullopt, nullptr, options_.claim_order);
            } catch (const db::SqliteError& e) {
                // Read-only since the start (remounted, permissions changed): no retry helps.
                if ((e.code() & 0xff) == SQLITE_READONLY) {
                    post("error: w" + std::to_string(index) + " stopped: the campaign database became read-only (" +
                         e.sqlite_message() + ")");
                    g_stop.store(true);
                    break;
                }
                // The database cannot grow: pause as a full disk does anywhere else, instead of
                // retrying the claim forever.
                if (is_disk_full(e)) {
                    pause_for_full_disk(db, worker, e.what());
                    break;
                }
                post("warning: w" + std::to_string(index) + " could not claim: " + e.what());
            }
            if (!task) {
                claims_left_.fetch_add(1);
                if (nothing_left_to_wait_for(db)) break;
                // Waiting for a fill run elsewhere (or for a busy database).
                std::this_thread::sleep_for(options_.poll_interval);
                continue;
            }
            const Ending ending = run_task_safely(db, worker, index, claim_batch_mates(db, worker, *task));
            if (ending == Ending::stopped) break;
        }
        if (g_stop) requeue_tasks_of_worker(db, worker, stop_note());
    } catch (const std::exception& e) {
        // A full disk is said once (the tasks it kept running are a dead worker's at the next
        // start, their attempts given back by the recovery).
        if (is_disk_full(e))
            stop_for_full_disk(e.what());
        else
            post("error: worker w" + std::to_string(index) + " stopped: " + e.what());
    }
    {
        std::lock_guard lock(mutex_);
        --active_workers_;
    }
    wake_.notify_all();
}

Ending Runner::pause_for_unstartable_child(db::CampaignDb& db, const std::string& worker,
                                           const std::vector<db::Task>& tasks, const std::string& reason) {
    const bool first = !g_cannot_start.exchange(true);
    g_stop.store(true);
    {
        std::lock_guard lock(mutex_);
        if (first) report_.cannot_start = reason;
    }
    try {
        for (const db::Task& t : tasks) db.log_event("not_started", reason + "; given back, no attempt charged", t.id, worker);
        requeue_tasks_of_worker(db, worker, stop_note());
    } catch (const std::exception&) {
        // The next start gives the tasks back (recovery of a dead worker's tasks).
    }
    if (first) post("paused: " + reason);
    return Ending::stopped;
}

bool Runner::nothing_left_to_wait_for(db::CampaignDb& db) {
    try {
        return pending_tasks_that_can_run(db) == 0;
    } catch (const db::SqliteError&) {
        return false;
    }
}

Ending Runner::run_task_safely(db::CampaignDb& db, const std::string& worker, int index,
                               const std::vector<db::Task>& tasks) {
    {
        std::lock_guard lock(mutex_);
        Slot& slot = slots_[static_cast<std::size_t>(index)];
        slot.busy = true;
        slot.tasks = tasks;
        slot.device = device_of(index);
        slot.since = SteadyClock::now();
        slot.batch.clear();
        slot.joining.clear();
    }
    Ending ending = Ending::lost;
    try {
        // Stopped while its batch was claimed (a full disk, a signal): no child is started, the
        // worker gives the tasks back.
        const std::vector<db::Task> prepared = g_stop ? std::vector<db::Task>{} : prepare_resumes(db, worker, tasks);
        if (g_stop) {
            ending = Ending::stopped;
        } else if (prepared.empty()) {
            // All given back (their checkpoints changed): claimed again on their own.
        } else if (prepared.size() == 1) {
            ending = run_task(db, worker, index, prepared[0]);
            count_ending(ending);
        } else {
            ending = run_batch(db, worker, index, prepared);  // counts its members itself
        }
    } catch (const ChildNotStarted& e) {
        ending = pause_for_unstartable_child(db, worker, tasks, e.what());
    } catch (const std::exception& e) {
        if (is_disk_full(e)) {
            ending = pause_for_full_disk(db, worker, e.what());
        } else {
            // A problem of the runner, not of the task's physics; still recorded so that a
            // broken task cannot loop forever.
            const std::string reason = std::string("runner error: ") + e.what();
            ending = Ending::failed;
            count_ending(ending);
            for (const db::Task& task : tasks) {
                try {
                    if (!db.fail(task.id, worker, reason) && tasks.size() == 1) ending = Ending::lost;
                } catch (const std::exception&) {
                }
                post("failed " + task_label(task) + " (" + task.id + "): " + reason);
            }
        }
    }
    {
        std::lock_guard lock(mutex_);
        slots_[static_cast<std::size_t>(index)].busy = false;
    }
    wake_.notify_all();
    return ending;
}

}  // namespace silo::campaign::runner_internal

namespace silo::campaign {
namespace fs = std::filesystem;

RunnerReport run_campaign(const RunnerOptions& options, std::ostream& display) {
    if (!fs::exists(layout::database(options.campaign_dir)))
        throw std::runtime_error("no campaign in '" + options.campaign_dir.string() +
                                 "' (no campaign.db): run `silo campaign init CONFIG.json --dir " +
                                 options.campaign_dir.string() + "` first");
    if (options.workers < 1) throw std::invalid_argument("--workers must be at least 1");
    if (options.stale_after <= 2 * options.heartbeat_interval)
        throw std::invalid_argument("the stale limit must be well above the heartbeat interval");
    runner_internal::g_stop.store(false);
    runner_internal::g_budget_spent.store(false);
    runner_internal::g_disk_full.store(false);
    runner_internal::g_cannot_start.store(false);
    runner_internal::Runner runner(options, display);
    return runner.run();
}

}  // namespace silo::campaign
