#include "campaign/runner.hpp"
#include "engine/io/json_file.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/ioctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <condition_variable>
#include <cctype>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <fstream>
#include <future>
#include <limits>
#include <mutex>
#include <ostream>
#include <sstream>
#include <thread>

#include "campaign/campaign_file.hpp"
#include "campaign/child_process.hpp"
#include "campaign/batching.hpp"
#include "campaign/campaign_dir.hpp"
#include "campaign/format.hpp"
#include "campaign/layout.hpp"
#include "campaign/recovery.hpp"
#include "campaign/run_analysis.hpp"

namespace silo::campaign {
namespace fs = std::filesystem;
using nlohmann::json;
using SteadyClock = std::chrono::steady_clock;

namespace {

// Set from a signal handler: a lock-free atomic store is async-signal-safe.
std::atomic<bool> g_stop{false};
// Set with g_stop when the stop is the wall budget's (`--for`), not a signal's.
std::atomic<bool> g_budget_spent{false};

// Why a stopped runner gave a task back, for its record and `campaign status`.
std::string stop_note() {
    return g_budget_spent ? "paused: the wall budget (--for) was spent; it resumes from its checkpoint"
                          : "interrupted by a signal; it resumes from its checkpoint";
}
// How long a stopped runner waits for a child to write its checkpoint before killing it.
constexpr int kStopGraceMs = 60000;
static_assert(std::atomic<bool>::is_always_lock_free);

// How often the supervisor looks for tasks of dead workers while the campaign runs (another
// runner on this directory may have been killed).
constexpr auto kRecoveryInterval = std::chrono::seconds(10);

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

// The run directory's lock, held by the runner's worker and by its `silo simulate` child (the
// child inherits it as fd 3). flock locks belong to the open file, so it stays held until both
// are gone: a new attempt cannot start while a child of a dead runner is still writing.
class RunLock {
public:
    static std::optional<RunLock> try_acquire(const fs::path& path) {
        const int fd = open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
        if (fd < 0) throw std::runtime_error("cannot open '" + path.string() + "': " + std::strerror(errno));
        if (flock(fd, LOCK_EX | LOCK_NB) != 0) {
            close(fd);
            return std::nullopt;
        }
        return RunLock(fd);
    }
    RunLock(RunLock&& other) noexcept : fd_(other.fd_) { other.fd_ = -1; }
    RunLock& operator=(RunLock&&) = delete;
    ~RunLock() {
        if (fd_ >= 0) close(fd_);
    }
    int fd() const { return fd_; }
    // For people looking at a stuck directory: who holds it.
    void note_holder(pid_t pid) const {
        const std::string text = std::to_string(pid) + "\n";
        if (ftruncate(fd_, 0) == 0) (void)!pwrite(fd_, text.data(), text.size(), 0);
    }

private:
    explicit RunLock(int fd) : fd_(fd) {}
    int fd_;
};

enum class Ending { done, failed, lost, stopped };

// What one worker is doing, for the display.
struct Slot {
    bool busy = false;
    std::vector<db::Task> tasks;  // one, or the members of a batch
    int device = -1;
    SteadyClock::time_point since{};
};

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

int terminal_width() {
    struct winsize w {};
    if (ioctl(STDERR_FILENO, TIOCGWINSZ, &w) == 0 && w.ws_col > 20) return w.ws_col;
    return 120;
}

class Runner {
public:
    Runner(const RunnerOptions& options, std::ostream& display)
        : options_(options), display_(display), slots_(static_cast<std::size_t>(options.workers)) {
        claims_left_.store(options.max_tasks > 0 ? options.max_tasks : std::numeric_limits<int>::max());
        live_ = options.display == RunnerOptions::Display::live ||
                (options.display == RunnerOptions::Display::automatic && isatty(STDERR_FILENO));
        quiet_ = options.display == RunnerOptions::Display::none;
    }

    RunnerReport run() {
        const fs::path db_path = layout::database(options_.campaign_dir);
        db::CampaignDb db = db::CampaignDb::open(db_path);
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
        for (int k = 0; k < options_.workers; ++k) workers.emplace_back([this, k] { worker_main(k); });
        supervise(db);
        for (auto& t : workers) t.join();
        report_.stopped = g_stop.load();
        report_.budget_spent = g_budget_spent.load();
        report_.counts = db.counts_by_state();
        return report_;
    }

private:
    // Tasks of dead workers go back to pending: on this host at once, elsewhere once their
    // heartbeat is stale.
    std::size_t recover(db::CampaignDb& db) {
        std::size_t n = 0;
        try {
            n += requeue_dead_workers(db).size();
            n += db.requeue_stale(options_.stale_after).size();
        } catch (const std::exception& e) {
            post(std::string("warning: could not look for tasks of dead workers: ") + e.what());
        }
        return n;
    }

    void post(std::string message) {
        {
            std::lock_guard lock(mutex_);
            messages_.push_back(std::move(message));
        }
        wake_.notify_all();
    }

    void worker_main(int index) {
        const std::string worker = make_worker_id(index);
        try {
            db::CampaignDb db = db::CampaignDb::open(layout::database(options_.campaign_dir));
            install_crash_hook(db);
            while (!g_stop) {
                if (!take_claim()) break;  // --max-tasks reached
                std::optional<db::Task> task;
                try {
                    task = db.claim_next(worker);
                } catch (const db::SqliteError& e) {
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
            post("error: worker w" + std::to_string(index) + " stopped: " + e.what());
        }
        {
            std::lock_guard lock(mutex_);
            --active_workers_;
        }
        wake_.notify_all();
    }

    // A busy database is no reason to stop: that question is asked again.
    static bool nothing_left_to_wait_for(db::CampaignDb& db) {
        try {
            return pending_tasks_that_can_run(db) == 0;
        } catch (const db::SqliteError&) {
            return false;
        }
    }

    Ending run_task_safely(db::CampaignDb& db, const std::string& worker, int index,
                           const std::vector<db::Task>& tasks) {
        {
            std::lock_guard lock(mutex_);
            Slot& slot = slots_[static_cast<std::size_t>(index)];
            slot.busy = true;
            slot.tasks = tasks;
            slot.device = device_of(index);
            slot.since = SteadyClock::now();
        }
        Ending ending;
        try {
            if (tasks.size() == 1) {
                ending = run_task(db, worker, index, tasks[0]);
                count_ending(ending);
            } else {
                ending = run_batch(db, worker, index, tasks);  // counts its members itself
            }
        } catch (const std::exception& e) {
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
        {
            std::lock_guard lock(mutex_);
            slots_[static_cast<std::size_t>(index)].busy = false;
        }
        wake_.notify_all();
        return ending;
    }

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

    // ---- Batches ----------------------------------------------------------------------------

    std::int64_t resume_step(const std::string& id) const { return campaign::resume_step(options_.campaign_dir, id); }

    // `first` and, with batch_size > 1, more pending tasks that can run in the same process.
    std::vector<db::Task> claim_batch_mates(db::CampaignDb& db, const std::string& worker, const db::Task& first) {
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

    // Runs the tasks as one batched `silo simulate --batch` process. Each finished member is
    // analysed and recorded as soon as its result.json appears, while the others go on.
    Ending run_batch(db::CampaignDb& db, const std::string& worker, int index, std::vector<db::Task> tasks) {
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

    int device_of(int index) const {
        if (options_.devices.empty()) return -1;
        return options_.devices[static_cast<std::size_t>(index) % options_.devices.size()];
    }

    // Heartbeat; false when the task was taken away from this worker (requeued as stale).
    // A busy database is not a lost task: the next beat tries again.
    bool beat(db::CampaignDb& db, const std::string& task_id, const std::string& worker) {
        try {
            return db.heartbeat(task_id, worker);
        } catch (const db::SqliteError& e) {
            post(std::string("warning: heartbeat failed, will retry: ") + e.what());
            return true;
        }
    }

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
    void append_common_args(std::vector<std::string>& args, int index) const {
        for (const std::string a : {"--resume", "--quiet", "--threads"}) args.push_back(a);
        args.push_back(std::to_string(options_.threads_per_task));
        args.push_back("--backend");
        args.push_back(child_backend());
        if (const int device = device_of(index); device >= 0) {
            args.push_back("--device");
            args.push_back(std::to_string(device));
        }
    }

    // Run from DIR/tasks (layout.hpp).
    std::vector<std::string> simulate_args(int index, const std::string& id) const {
        std::vector<std::string> args = {"simulate", layout::config_from_tasks_root(id), "--out",
                                         layout::run_dir_from_tasks_root(id)};
        append_common_args(args, index);
        return args;
    }

    Ending run_task(db::CampaignDb& db, const std::string& worker, int index, const db::Task& task) {
        const fs::path task_dir = layout::task_dir(options_.campaign_dir, task.id);
        const fs::path run = layout::run_dir(task_dir);
        const fs::path log = layout::task_log(task_dir);
        fs::create_directories(task_dir);

        std::optional<RunLock> lock;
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

        write_json_atomically(layout::task_config(task_dir), simulate_config_of(task));
        // A result.json already there: an earlier worker finished the run and died before
        // recording it. The run is not repeated, only analysed.
        std::optional<json> result = read_json_file(run / "result.json");
        std::string failure;
        for (int start = 0; !result && start < 2; ++start) {
            const bool resuming = fs::exists(run);
            const auto args = simulate_args(index, task.id);
            std::string command = options_.simulate_executable;
            for (const auto& a : args) command += " " + a;
            append_line(log, "== " + utc_now() + " attempt " + std::to_string(task.attempts) + " by " + worker +
                                 (resuming ? ", resuming" : "") + ": " + command);
            ChildProcess child = ChildProcess::spawn(
                {options_.simulate_executable, args, layout::tasks_root(options_.campaign_dir), log, {lock->fd()}});
            lock->note_holder(child.pid());
            try {
                const int device = device_of(index);
                db.log_event("started",
                             "pid " + std::to_string(child.pid()) + ", backend " + child_backend() +
                                 (device >= 0 ? ", device " + std::to_string(device) : std::string()) +
                                 (resuming ? ", resuming" : ""),
                             task.id, worker);
            } catch (const db::SqliteError&) {
                // Only the history misses a line; the run goes on.
            }
            std::optional<int> status;
            const Wait waited = wait_heartbeating(db, task, worker, [&] { return (status = child.poll()).has_value(); });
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
            if (WIFSIGNALED(*status)) {
                // A Ctrl-C reaches the runner and its children together; give the handler a
                // moment so that an interruption is not recorded as a failure.
                std::this_thread::sleep_for(std::chrono::milliseconds(300));
                if (g_stop) return Ending::stopped;
            }
            result = read_json_file(run / "result.json");
            if (result) break;
            if (WIFEXITED(*status) && WEXITSTATUS(*status) == kSimulateInterrupted) {
                // It checkpointed on a SIGTERM that came from outside (the runner's own stop
                // was handled above, but the signal may reach both at once).
                std::this_thread::sleep_for(std::chrono::milliseconds(300));
                if (g_stop) return Ending::stopped;
                requeue_tasks_of_worker(db, worker, stop_note());
                post("note   " + task_label(task) + " (" + task.id + "): interrupted by a signal; requeued");
                return Ending::lost;
            }
            const std::string why = describe_wait_status(*status) + ": " + last_error_line(log);
            if (resuming && start == 0 && WIFEXITED(*status) && WEXITSTATUS(*status) == 2) {
                // It could not continue from its checkpoint (say, run.h5 damaged by a kill in
                // the middle of a write). Starting over gives the same result, only later.
                archive_run(task_dir, "unresumable");
                db.log_event("resume_failed", why + "; starting the run afresh", task.id, worker);
                post("note   " + task_label(task) + " (" + task.id + "): could not resume (" + why +
                     "); starting afresh");
                continue;
            }
            failure = why;
        }
        if (result && result->value("status", "") == "failed")
            failure = "run failed: " + result->value("stop_reason", std::string("(no reason given)"));
        if (!failure.empty()) return record_failure(db, worker, task, task_dir, failure);

        // The analysis of a large run (coarse graining its snapshots, hashing its files) can take
        // minutes: it runs beside the heartbeat, or the task would look dead meanwhile.
        auto analysis = std::async(std::launch::async, [&] {
            return analyse_finished_run(task, options_.campaign_dir, *result);
        });
        // A stop request waits for it: the run is finished, only its record is missing.
        const Wait analysed = wait_heartbeating(
            db, task, worker,
            [&] { return analysis.wait_for(std::chrono::seconds(0)) == std::future_status::ready; },
            std::nullopt, /*stoppable=*/false);
        analysis.wait();  // cannot be cancelled; it only reads
        if (analysed == Wait::lost) return Ending::lost;
        return record_analysis(db, worker, task, task_dir, analysis);
    }

    // A finished run's analysis, recorded: its results and the state done in one transaction,
    // or a failed attempt if the analysis threw. A finished run never resumes: its checkpoints go.
    Ending record_analysis(db::CampaignDb& db, const std::string& worker, const db::Task& task,
                           const fs::path& task_dir, std::future<db::TaskOutput>& analysis) {
        db::TaskOutput output;
        try {
            output = analysis.get();
        } catch (const std::exception& e) {
            return record_failure(db, worker, task, task_dir, std::string("analysis failed: ") + e.what());
        }
        if (!db.complete(task.id, worker, output)) {
            post("lost   " + task_label(task) + " (" + task.id + "): requeued by another runner; result dropped");
            return Ending::lost;
        }
        std::error_code ignored;
        fs::remove_all(layout::run_dir(task_dir) / "checkpoints", ignored);
        post(describe_result(task, output));
        return Ending::done;
    }

    Ending record_failure(db::CampaignDb& db, const std::string& worker, const db::Task& task,
                          const fs::path& task_dir, const std::string& reason) {
        archive_run(task_dir, "failed");
        const auto state = db.fail(task.id, worker, reason);
        if (!state) return Ending::lost;
        post(std::string(*state == db::TaskState::failed ? "FAILED " : "failed ") + task_label(task) + " (" +
             task.id + "), attempt " + std::to_string(task.attempts) + " of " + std::to_string(task.max_attempts) +
             (*state == db::TaskState::failed ? ", giving up" : ", will retry") + ": " + reason);
        return Ending::failed;
    }

    // ---- Display ----------------------------------------------------------------------------

    std::string slot_line(int index, const Slot& slot, const db::Task& task) const {
        std::ostringstream s;
        s << "  w" << index;
        if (slot.device >= 0) s << " gpu" << slot.device;
        s << "  " << (task.kind == db::TaskKind::fill ? "fill      " : "discharge ") << task_label(task);
        const fs::path run = layout::run_dir(layout::task_dir(options_.campaign_dir, task.id));
        if (slot.tasks.size() > 1 && fs::exists(run / "result.json")) return s.str() + "  finished (batch goes on)";
        const auto p = read_json_file(run / "progress.json");
        const double running_for = std::chrono::duration<double>(SteadyClock::now() - slot.since).count();
        if (!p) {
            s << "  starting (" << format_duration(running_for) << ")";
            return s.str();
        }
        char text[160];
        std::snprintf(text, sizeof text, "  t %.2f/%.3g s", p->value("simulated_time", 0.0), p->value("max_time", 0.0));
        s << text;
        if (task.kind == db::TaskKind::discharge) {
            std::snprintf(text, sizeof text, "  out %lld  Q %.1f g/s", static_cast<long long>(p->value("exits", 0LL)),
                          1e3 * p->value("flow_rate_kg_s", 0.0));
            s << text;
        }
        s << "  ETA " << format_duration(p->value("eta_seconds", -1.0));
        return s.str();
    }

    std::vector<std::string> board(const db::StateCounts& c) {
        std::vector<std::string> lines;
        const double elapsed = std::chrono::duration<double>(SteadyClock::now() - started_).count();
        std::ostringstream bar;
        bar << progress_bar(c.done, c.total()) << " " << c.done << "/" << c.total() << " done, " << c.running
            << " running, " << c.pending << " pending, " << c.failed << " failed   " << format_duration(elapsed);
        lines.push_back(bar.str());
        std::lock_guard lock(mutex_);
        for (std::size_t k = 0; k < slots_.size(); ++k)
            if (slots_[k].busy)
                for (const db::Task& t : slots_[k].tasks) lines.push_back(slot_line(static_cast<int>(k), slots_[k], t));
        return lines;
    }

    void supervise(db::CampaignDb& db) {
        started_ = SteadyClock::now();
        auto last_recovery = SteadyClock::now();
        auto last_board = SteadyClock::now() - std::chrono::hours(1);
        int drawn = 0;  // lines of the live board on screen
        const int width = terminal_width();
        for (;;) {
            std::deque<std::string> messages;
            bool finished = false;
            {
                std::unique_lock lock(mutex_);
                wake_.wait_for(lock, std::chrono::seconds(1),
                               [&] { return !messages_.empty() || active_workers_ == 0; });
                messages.swap(messages_);
                finished = active_workers_ == 0;
            }
            const auto now = SteadyClock::now();
            if (!finished && options_.wall_budget.count() > 0 && now - started_ >= options_.wall_budget && !g_stop) {
                // The same path as SIGTERM: children checkpoint at the end of their chunk.
                g_budget_spent.store(true);
                g_stop.store(true);
                messages.push_back("note   the wall budget of " + format_duration(static_cast<double>(options_.wall_budget.count())) +
                                   " is spent: checkpointing the running tasks");
            }
            if (!finished && now - last_recovery > kRecoveryInterval) {
                last_recovery = now;
                if (const auto n = recover(db); n > 0)
                    messages.push_back("requeued " + std::to_string(n) + " tasks of workers that are gone");
            }
            if (quiet_) {
                if (finished) break;
                continue;
            }
            db::StateCounts counts;
            try {
                counts = db.counts_by_state();
            } catch (const std::exception&) {
                continue;  // busy: next time
            }
            if (live_) {
                if (drawn > 0) display_ << "\x1b[" << drawn << "F\x1b[J";  // back to the board's top, clear
                for (const auto& m : messages) display_ << m << "\n";
                drawn = 0;
                if (!finished) {
                    for (std::string line : board(counts)) {
                        if (static_cast<int>(line.size()) >= width) line.resize(static_cast<std::size_t>(width - 1));
                        display_ << line << "\n";
                        ++drawn;
                    }
                }
            } else {
                for (const auto& m : messages) display_ << m << "\n";
                if (!finished && now - last_board >= std::chrono::duration<double>(options_.lines_interval_s)) {
                    last_board = now;
                    for (const auto& line : board(counts)) display_ << line << "\n";
                }
            }
            display_.flush();
            if (finished) break;
        }
    }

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

}  // namespace

void request_runner_stop() { g_stop.store(true); }

std::chrono::seconds parse_duration(const std::string& text) {
    const auto bad = [&text] {
        return std::invalid_argument("--for " + text.substr(0, 40) +
                                     ": not a duration (a number of seconds, or parts such as 90s, 9m, 2h, 1h30m, 1d)");
    };
    static constexpr long long kMax = 366LL * 86400;  // a year: no run asks for more
    if (text.empty() || text.size() > 32) throw bad();
    long long total = 0;
    std::size_t pos = 0;
    while (pos < text.size()) {
        std::size_t digits = pos;
        while (digits < text.size() && std::isdigit(static_cast<unsigned char>(text[digits]))) ++digits;
        if (digits == pos || digits - pos > 9) throw bad();
        const long long value = std::stoll(text.substr(pos, digits - pos));
        long long unit = 1;
        if (digits < text.size()) {
            switch (text[digits]) {
                case 's': unit = 1; break;
                case 'm': unit = 60; break;
                case 'h': unit = 3600; break;
                case 'd': unit = 86400; break;
                default: throw bad();
            }
            ++digits;
        } else if (pos != 0) {
            throw bad();  // "1h30": a unit is missing
        }
        total += value * unit;
        if (total > kMax) throw std::invalid_argument("--for " + text + ": at most 366 days");
        pos = digits;
    }
    if (total <= 0) throw std::invalid_argument("--for " + text + ": must be longer than 0 s");
    return std::chrono::seconds(total);
}

RunnerReport run_campaign(const RunnerOptions& options, std::ostream& display) {
    if (!fs::exists(layout::database(options.campaign_dir)))
        throw std::runtime_error("no campaign in '" + options.campaign_dir.string() +
                                 "' (no campaign.db): run `silo campaign init CONFIG.json --dir " +
                                 options.campaign_dir.string() + "` first");
    if (options.workers < 1) throw std::invalid_argument("--workers must be at least 1");
    if (options.stale_after <= 2 * options.heartbeat_interval)
        throw std::invalid_argument("the stale limit must be well above the heartbeat interval");
    g_stop.store(false);
    g_budget_spent.store(false);
    Runner runner(options, display);
    return runner.run();
}

}  // namespace silo::campaign
