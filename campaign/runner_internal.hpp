// The runner of `silo campaign run` (runner.hpp), shared by its sources: runner.cpp (the
// workers: claims, one task or a batch per claim, recovery of dead workers' tasks),
// runner_task.cpp (one task's `silo simulate` child, its heartbeat and record), runner_batch.cpp
// (batched children), runner_supervisor.cpp (display, wall budget, periodic recovery) and
// runner_stop.cpp (stop requests, `--for`). Internal to campaign/.
#pragma once

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <cstring>
#include <deque>
#include <filesystem>
#include <future>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <ostream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "campaign/batching.hpp"
#include "campaign/run_lock.hpp"
#include "campaign/runner.hpp"
#include "db/campaign_db.hpp"
#include "db/disk_full.hpp"

namespace silo::campaign::runner_internal {
namespace fs = std::filesystem;
using SteadyClock = std::chrono::steady_clock;

// Set from a signal handler: a lock-free atomic store is async-signal-safe.
extern std::atomic<bool> g_stop;
// Set with g_stop when the stop is the wall budget's (`--for`), not a signal's.
extern std::atomic<bool> g_budget_spent;

// Set with g_stop when a write failed for want of space (db::is_disk_full): the runner pauses,
// its tasks go back to pending without an attempt charged.
extern std::atomic<bool> g_disk_full;
// Set with g_stop when a `silo simulate` child could not be started (ChildNotStarted): the
// binary or the campaign directory is the problem, the same for every task, so the runner
// pauses as for a full disk instead of failing task after task.
extern std::atomic<bool> g_cannot_start;
using db::is_disk_full;

// Why a stopped runner gave a task back, for its record and `campaign status`.
std::string stop_note();
// How long a stopped runner waits for a child to write its checkpoint before killing it.
constexpr int kStopGraceMs = 60000;
static_assert(std::atomic<bool>::is_always_lock_free);

enum class Ending { done, failed, lost, stopped };

class BatchRun;  // the steps of Runner::run_batch (runner_batch.cpp)

// What one worker is doing, for the display.
struct Slot {
    bool busy = false;
    std::vector<db::Task> tasks;  // one, or the members of a batch
    int device = -1;
    SteadyClock::time_point since{};
    // A batch's name, and the tasks claimed to join it that its child has not taken in yet (no
    // place is free until a member finishes), by id, with when each was asked to join.
    std::string batch;
    std::map<std::string, SteadyClock::time_point> joining;
};

class Runner {
    friend class BatchRun;

public:
    Runner(const RunnerOptions& options, std::ostream& display)
        : options_(options), display_(display), slots_(static_cast<std::size_t>(options.workers)) {
        claims_left_.store(options.max_tasks > 0 ? options.max_tasks : std::numeric_limits<int>::max());
        live_ = options.display == RunnerOptions::Display::live ||
                (options.display == RunnerOptions::Display::automatic && isatty(STDERR_FILENO));
        quiet_ = options.display == RunnerOptions::Display::none;
    }

    RunnerReport run();

private:
    // Tasks of dead workers go back to pending: on this host at once, elsewhere once their
    // heartbeat is stale.
    std::size_t recover(db::CampaignDb& db);

    void post(std::string message) {
        {
            std::lock_guard lock(mutex_);
            messages_.push_back(std::move(message));
        }
        wake_.notify_all();
    }

    void worker_main(int index);

    // A busy database is no reason to stop: that question is asked again.
    static bool nothing_left_to_wait_for(db::CampaignDb& db);

    Ending run_task_safely(db::CampaignDb& db, const std::string& worker, int index,
                           const std::vector<db::Task>& tasks);

    void count_ending(Ending ending) {
        std::lock_guard lock(mutex_);
        if (ending == Ending::done) ++report_.completed;
        if (ending == Ending::failed) ++report_.failed_attempts;
    }

    // One unit of the --max-tasks budget; false when it is spent.
    bool take_claim() {
        if (claims_left_.fetch_sub(1) > 0) return true;
        claims_left_.fetch_add(1);
        return false;
    }

    // ---- Batches (runner_batch.cpp) ---------------------------------------------------------

    std::int64_t resume_step(const std::string& id) const { return campaign::resume_step(options_.campaign_dir, id); }

    // `first` and, with batch_size > 1, more pending tasks that can run in the same process.
    std::vector<db::Task> claim_batch_mates(db::CampaignDb& db, const std::string& worker, const db::Task& first);

    // Runs the tasks as one batched `silo simulate --batch` process. Each finished member is
    // analysed and recorded as soon as its result.json appears, while the others go on.
    Ending run_batch(db::CampaignDb& db, const std::string& worker, int index, std::vector<db::Task> tasks);

    // ---- One task (runner_task.cpp) ---------------------------------------------------------

    int device_of(int index) const {
        if (options_.devices.empty()) return -1;
        return options_.devices[static_cast<std::size_t>(index) % options_.devices.size()];
    }

    // Heartbeat; false when the task was taken away from this worker (requeued as stale).
    // A busy database is not a lost task: the next beat tries again.
    bool beat(db::CampaignDb& db, const std::string& task_id, const std::string& worker);

    enum class Wait { ended, lost, stopped, timed_out };

    // Calls `ready` every 100 ms, heartbeating, until it returns true, the task is lost, the
    // runner stops, or `limit` passes.
    // With `stoppable` false a stop request is ignored (work that only needs finishing).
    template <class Ready>
    Wait wait_heartbeating(db::CampaignDb& db, const db::Task& task, const std::string& worker,
                           Ready ready, std::optional<SteadyClock::duration> limit = std::nullopt,
                           bool stoppable = true) {
        const auto start = SteadyClock::now();
        auto next_beat = start + options_.heartbeat_interval;
        for (;;) {
            if (ready()) return Wait::ended;
            if (stoppable && g_stop) return Wait::stopped;
            const auto now = SteadyClock::now();
            if (limit && now - start > *limit) return Wait::timed_out;
            if (now >= next_beat) {
                if (!beat(db, task.id, worker)) return Wait::lost;
                next_beat = now + options_.heartbeat_interval;
            }
            std::this_thread::sleep_for(std::chrono::milliseconds(100));
        }
    }

    // Fake devices (SILO_FAKE_GPUS) exist only for the assignment: their runs use the CPU.
    std::string child_backend() const { return options_.fake_devices ? "cpu" : options_.backend; }

    // What every child gets after its run(s): resume, quiet, threads, backend, device.
    void append_common_args(std::vector<std::string>& args, int index) const;

    // Run from DIR/tasks (layout.hpp).
    std::vector<std::string> simulate_args(int index, const std::string& id) const;

    Ending run_task(db::CampaignDb& db, const std::string& worker, int index, const db::Task& task);

    // The steps of run_task. The task directory's lock, waited for with a heartbeat; the
    // task's end here when it cannot be had (lost, stopped, or a failure recorded).
    std::optional<Ending> acquire_task_lock(db::CampaignDb& db, const std::string& worker, const db::Task& task,
                                            const fs::path& task_dir, std::optional<RunLock>& lock);
    // Up to two starts of the child (the second after an unresumable checkpoint or a failure):
    // the run's result or the last failure's reason, or the task's end here.
    std::optional<Ending> run_attempts(db::CampaignDb& db, const std::string& worker, int index, const db::Task& task,
                                       const fs::path& task_dir, RunLock& lock, std::optional<nlohmann::json>& result,
                                       std::string& failure);
    // One start of the child, logged, waited for: its wait status, or the task's end here.
    std::optional<Ending> start_and_wait(db::CampaignDb& db, const std::string& worker, int index, const db::Task& task,
                                         const fs::path& task_dir, RunLock& lock, bool resuming, int& status);
    // A child that checkpointed on a SIGTERM from outside: its worker's tasks go back to pending.
    Ending requeue_interrupted(db::CampaignDb& db, const std::string& worker, const db::Task& task);
    // The finished run's analysis, beside the heartbeat, and its record.
    Ending analyse_beside_heartbeat(db::CampaignDb& db, const std::string& worker, const db::Task& task,
                                    const fs::path& task_dir, const nlohmann::json& result);

    // Before a child resumes them (resume_state.hpp): a run whose checkpoint state is gone or
    // unreadable is archived as unresumable-K and starts afresh, a damaged newest checkpoint
    // is set aside so that the run continues from the older one; each is an event and a note,
    // never a silent restart. A batch member whose starting point changed so is given back, to
    // be claimed apart from its batch. Returns the tasks to run.
    std::vector<db::Task> prepare_resumes(db::CampaignDb& db, const std::string& worker,
                                          const std::vector<db::Task>& tasks);

    // A finished run's analysis, recorded: its results and the state done in one transaction,
    // or a failed attempt if the analysis threw. A finished run never resumes: its checkpoints go.
    Ending record_analysis(db::CampaignDb& db, const std::string& worker, const db::Task& task,
                           const fs::path& task_dir, std::future<db::TaskOutput>& analysis);

    // A failed attempt, recorded; unless the reason is a full disk (is_disk_full): then the
    // runner pauses (pause_for_full_disk) and the attempt is not charged.
    Ending record_failure(db::CampaignDb& db, const std::string& worker, const db::Task& task,
                          const fs::path& task_dir, const std::string& reason);

    // Stops the runner once, with one message: the tasks of `worker` go back to pending with
    // their attempts given back, a finished run's directory stays as it is (the next start
    // only analyses it again). Where the database cannot take even that, the tasks stay
    // running under this worker, and the next start gives them back as a dead worker's
    // (recovery.hpp), the attempt given back as well.
    Ending pause_for_full_disk(db::CampaignDb& db, const std::string& worker, const std::string& reason);
    // The stop of pause_for_full_disk alone (the flags and its one message), where the caller
    // winds down by itself: a batch whose child must checkpoint first, a heartbeat, an event.
    void stop_for_full_disk(const std::string& reason);
    // An event of the task's history. One that cannot be written is only a missing line, but a
    // full disk stops the runner as anywhere else (stop_for_full_disk).
    void note_event(db::CampaignDb& db, std::string_view kind, const std::string& message, const db::Task& task,
                    const std::string& worker);

    // The same when a child could not be started (g_cannot_start): the reason goes into the
    // report and the event log of each task given back.
    Ending pause_for_unstartable_child(db::CampaignDb& db, const std::string& worker,
                                       const std::vector<db::Task>& tasks, const std::string& reason);

    // ---- Display (runner_supervisor.cpp) ----------------------------------------------------

    std::string slot_line(int index, const Slot& slot, const db::Task& task) const;

    std::vector<std::string> board(const db::StateCounts& c);

    void supervise(db::CampaignDb& db);

    const RunnerOptions& options_;
    std::ostream& display_;
    bool live_ = false, quiet_ = false;
    std::mutex mutex_;
    std::condition_variable wake_;
    std::deque<std::string> messages_;
    std::vector<Slot> slots_;
    int active_workers_ = 0;
    std::atomic<int> claims_left_{0};
    RunnerReport report_;
    SteadyClock::time_point started_{};
};

}  // namespace silo::campaign::runner_internal
