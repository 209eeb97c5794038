// Batches: compatible pending tasks claimed together and advanced by one
// `silo simulate --batch` child; each member recorded as soon as it finishes, and, while the
// batch has fewer than --batch-size runs going, a compatible pending task claimed and asked to
// join it (campaign/batch_joins.hpp), so that the device stays full.
#include <sys/wait.h>

#include <deque>
#include <map>

#include "campaign/batch_joins.hpp"
#include "campaign/batching.hpp"
#include "campaign/campaign_file.hpp"
#include "campaign/child_process.hpp"
#include "campaign/format.hpp"
#include "campaign/layout.hpp"
#include "campaign/recovery.hpp"
#include "campaign/run_analysis.hpp"
#include "campaign/runner_internal.hpp"
#include "engine/io/json_file.hpp"

namespace silo::campaign::runner_internal {
using nlohmann::json;

namespace {

// How often a batch with a free place looks for a task to take in, when the last look found none.
constexpr auto kJoinRetry = std::chrono::seconds(2);

// One task of a batch: in it from the start or asked to join (joining until the child answers).
struct Member {
    enum class Phase { joining, running, recorded };
    db::Task task;
    fs::path task_dir;
    std::optional<RunLock> lock;
    Phase phase = Phase::running;
    int request = -1;  // its join request's number (-1: in the batch file)
    SteadyClock::time_point asked{};  // when it was asked to join
    std::optional<std::future<db::TaskOutput>> analysis;
};

}  // namespace

// One batch of one worker, from its members' locks to their records: Runner::run_batch's steps.
// Members: running -> analysing (its result.json appeared) -> recorded; a joining one becomes
// running when the child says it joined.
class BatchRun {
public:
    BatchRun(Runner& runner, db::CampaignDb& db, const std::string& worker, int index)
        : r_(runner), db_(db), worker_(worker), index_(index) {}

    // A task whose id is not a name (an altered database) fails alone, with the words a single
    // run's would: its batch mates run. True when it was such a task.
    bool failed_as_unsafe(const db::Task& t);
    // Each member's directory lock, held by this worker and the child (fds 3, 4, ...; a run
    // that joins later by this worker alone). A member whose directory is busy waits for
    // another batch. False when none could be locked.
    bool lock_members(const std::vector<db::Task>& tasks);
    // The batch file, the join directory and the child, and each member's start in its log.
    void start();
    // Follows the child until it exits, recording members as they finish and offering places;
    // an ending when the runner stopped or a member was taken over.
    std::optional<Ending> follow();
    // After the child exited: requests it never answered given back, the last analyses recorded.
    void wind_down();
    // What the batch ended as; members it did not finish run one by one.
    Ending conclude();

private:
    void log_started(const Member& m, const std::string& how);
    // The display's list of this worker's tasks: the batch's members now.
    void show_members();
    void record(Member& m);
    void fail_member(Member& m, const std::string& reason);
    // Starts the analysis of members whose result.json appeared; records those analysed; takes
    // the child's answers to join requests.
    void harvest();
    // Member m's answer to its join request, if the child has given it; true when it had.
    bool take_answer(Member& m);
    // Member m's result once it appeared and was analysed; true when m changed.
    bool take_result(Member& m);
    // Keeps a few requests waiting (batch_joins::waiting_requests): the child takes one in
    // wherever a place is free (a member has finished, or the batch started with fewer than
    // --batch-size) at the end of a chunk of steps.
    void offer_a_place();
    void ask_to_join(const db::Task& task);
    std::vector<Member*> unrecorded();
    // Heartbeats every unrecorded member when due; false when one was taken away.
    bool beat_when_due();

    Runner& r_;
    db::CampaignDb& db_;
    const std::string& worker_;
    const int index_;
    // Before the child: the child is killed and reaped before the locks it shares close.
    std::deque<Member> members_;
    std::optional<ChildProcess> child_;
    std::string name_;
    fs::path batch_log_, joins_;
    bool refill_ = false;
    json signature_;
    db::TaskKind kind_{};
    int next_request_ = 0;
    SteadyClock::time_point next_join_try_ = SteadyClock::now();
    SteadyClock::time_point next_beat_{};
    std::optional<int> status_;
    bool any_failed_ = false, any_done_ = false;
};

std::vector<db::Task> Runner::claim_batch_mates(db::CampaignDb& db, const std::string& worker, const db::Task& first) {
    std::vector<db::Task> batch = {first};
    if (options_.batch_size <= 1) return batch;
    const json signature = batch_signature(first);
    while (static_cast<int>(batch.size()) < options_.batch_size && !g_stop && take_claim()) {
        std::optional<db::Task> mate;
        try {
            // Runs at different steps of their own share a batch (each keeps its own step).
            mate = db.claim_next(
                worker, first.kind, [&](const db::Task& t) { return batch_signature(t) == signature; },
                options_.claim_order);
        } catch (const db::SqliteError& e) {
            claims_left_.fetch_add(1);
            if (is_disk_full(e)) stop_for_full_disk(e.what());  // the batch then stops at once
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
    BatchRun batch(*this, db, worker, index);
    std::vector<db::Task> sound;
    for (const db::Task& t : tasks)
        if (!batch.failed_as_unsafe(t)) sound.push_back(t);
    if (sound.empty()) return Ending::failed;
    if (!batch.lock_members(sound)) return Ending::lost;
    batch.start();
    if (const std::optional<Ending> early = batch.follow()) return *early;
    batch.wind_down();
    return batch.conclude();
}

bool BatchRun::failed_as_unsafe(const db::Task& t) {
    try {
        layout::checked_task_id(t.id);
        return false;
    } catch (const layout::UnsafeTaskId& e) {
        const std::string reason = std::string("runner error: ") + e.what();
        try {
            db_.fail(t.id, worker_, reason);
        } catch (const std::exception&) {
        }
        r_.count_ending(Ending::failed);
        r_.post("failed " + task_label(t) + " (" + printable(t.id, 80) + "): " + reason);
        return true;
    }
}

bool BatchRun::lock_members(const std::vector<db::Task>& tasks) {
    for (const db::Task& t : tasks) {
        const fs::path task_dir = layout::task_dir(r_.options_.campaign_dir, t.id);
        fs::create_directories(task_dir);
        if (auto lock = RunLock::try_acquire(layout::task_lock(task_dir))) {
            members_.emplace_back();
            members_.back().task = t;
            members_.back().task_dir = task_dir;
            members_.back().lock.emplace(std::move(*lock));
        } else {
            requeue_task(db_, t.id, worker_, "its run directory was locked by another process; it waits");
        }
    }
    return !members_.empty();
}

void BatchRun::start() {
    const RunnerOptions& options = r_.options_;
    std::vector<db::Task> first_members;
    for (const Member& m : members_) first_members.push_back(m.task);
    const fs::path batch_file = write_batch_file(options.campaign_dir, first_members);
    name_ = batch_file.stem().string();
    batch_log_ = fs::path(batch_file).replace_extension(".log");
    joins_ = batch_joins::join_dir(batch_file);
    fs::remove_all(joins_);  // what an earlier batch of this name left
    fs::create_directories(joins_);
    std::vector<std::string> args = {"simulate", "--batch", fs::absolute(batch_file).string()};
    refill_ = options.batch_size > 1 && options.refill_batches;
    if (refill_) {
        args.push_back("--join-dir");
        args.push_back(fs::absolute(joins_).string());
        args.push_back("--batch-size");
        args.push_back(std::to_string(options.batch_size));
    }
    r_.append_common_args(args, index_);
    std::string command = options.simulate_executable;
    for (const auto& a : args) command += " " + a;
    for (const Member& m : members_)
        append_line(layout::task_log(m.task_dir), "== " + utc_now() + " attempt " + std::to_string(m.task.attempts) +
                                                      " by " + worker_ + ", in a batch of " +
                                                      std::to_string(members_.size()) + " (output in batches/" + name_ +
                                                      ".log): " + command);
    append_line(batch_log_, "== " + utc_now() + " by " + worker_ + ": " + command);
    std::vector<int> fds;
    for (const Member& m : members_) fds.push_back(m.lock->fd());
    child_.emplace(ChildProcess::spawn(
        {options.simulate_executable, args, layout::tasks_root(options.campaign_dir), batch_log_, fds}));
    for (const Member& m : members_) m.lock->note_holder(child_->pid());
    for (const Member& m : members_) log_started(m, "batch of " + std::to_string(members_.size()));
    signature_ = batch_signature(members_.front().task);
    kind_ = members_.front().task.kind;
    show_members();
}

void BatchRun::log_started(const Member& m, const std::string& how) {
    const int device = r_.device_of(index_);
    r_.note_event(db_, "started",
                  "pid " + std::to_string(child_->pid()) + ", backend " + r_.child_backend() +
                      (device >= 0 ? ", device " + std::to_string(device) : std::string()) + ", " + how +
                      (r_.resume_step(m.task.id) > 0 ? ", resuming" : ""),
                  m.task, worker_);
}

void BatchRun::show_members() {
    std::vector<db::Task> now;
    std::map<std::string, SteadyClock::time_point> joining;
    for (const Member& m : members_) {
        if (m.phase == Member::Phase::recorded) continue;
        now.push_back(m.task);
        if (m.phase == Member::Phase::joining) joining[m.task.id] = m.asked;
    }
    std::lock_guard lock(r_.mutex_);
    Slot& slot = r_.slots_[static_cast<std::size_t>(index_)];
    slot.tasks = now;
    slot.batch = name_;
    slot.joining = joining;
}

void BatchRun::record(Member& m) {
    m.phase = Member::Phase::recorded;
    const Ending e = r_.record_analysis(db_, worker_, m.task, m.task_dir, *m.analysis);
    r_.count_ending(e);
    any_done_ = any_done_ || e == Ending::done;
    any_failed_ = any_failed_ || e == Ending::failed;
    m.lock.reset();
}

void BatchRun::fail_member(Member& m, const std::string& reason) {
    m.phase = Member::Phase::recorded;
    const Ending e = r_.record_failure(db_, worker_, m.task, m.task_dir, reason);
    r_.count_ending(e);
    any_failed_ = any_failed_ || e == Ending::failed;
    m.lock.reset();
}

void BatchRun::harvest() {
    bool changed = false;
    for (Member& m : members_) {
        if (m.phase == Member::Phase::joining) {
            if (!take_answer(m)) continue;
            changed = true;
        }
        if (m.phase == Member::Phase::running && take_result(m)) changed = true;
    }
    if (changed) show_members();
}

bool BatchRun::take_answer(Member& m) {
    const auto answer = batch_joins::read_answer(joins_, m.request);
    if (!answer) return false;
    batch_joins::remove_request(joins_, m.request);
    if (!answer->joined) {
        if (fs::exists(layout::run_dir(m.task_dir) / "result.json")) {
            // Finished meanwhile by someone else: analysed by the next claim, never set aside.
            m.phase = Member::Phase::recorded;
            requeue_task(db_, m.task.id, worker_, "its run had finished; it is analysed next");
            m.lock.reset();
            return true;
        }
        fail_member(m, "could not join batch " + name_ + ": " + answer->reason);
        return true;
    }
    m.phase = Member::Phase::running;
    append_line(layout::task_log(m.task_dir), "== " + utc_now() + " attempt " + std::to_string(m.task.attempts) +
                                                  " by " + worker_ + ", joined the running batch " + name_ +
                                                  " (output in batches/" + name_ + ".log)");
    log_started(m, "joined batch " + name_);
    return true;
}

bool BatchRun::take_result(Member& m) {
    if (!m.analysis) {
        const auto result = read_json_file(layout::run_dir(m.task_dir) / "result.json");
        if (!result) return false;
        if (result->value("status", "") == "failed") {
            fail_member(m, "run failed: " + result->value("stop_reason", std::string("(no reason given)")));
            return true;
        }
        m.analysis = std::async(std::launch::async, [&runner = r_, t = m.task, r = *result] {
            return analyse_finished_run(t, runner.options_.campaign_dir, r);
        });
    }
    if (m.analysis->wait_for(std::chrono::seconds(0)) != std::future_status::ready) return false;
    record(m);
    return true;
}

void BatchRun::offer_a_place() {
    if (!refill_ || g_stop || SteadyClock::now() < next_join_try_) return;
    int waiting = 0;
    for (const Member& m : members_) waiting += m.phase == Member::Phase::joining;
    if (waiting >= batch_joins::waiting_requests(r_.options_.batch_size) || !r_.take_claim()) return;
    std::optional<db::Task> task;
    try {
        // Not a finished run waiting to be analysed (a runner stopped before it recorded
        // it): that is the next claim's, never a batch's to run again.
        task = db_.claim_next(
            worker_, kind_,
            [&](const db::Task& t) {
                return !layout::task_id_problem(t.id) && batch_signature(t) == signature_ && r_.resume_step(t.id) >= 0;
            },
            r_.options_.claim_order);
    } catch (const db::SqliteError& e) {
        if (is_disk_full(e)) r_.stop_for_full_disk(e.what());
    }
    if (!task) {
        r_.claims_left_.fetch_add(1);
        next_join_try_ = SteadyClock::now() + kJoinRetry;
        return;
    }
    if (failed_as_unsafe(*task)) return;
    ask_to_join(*task);
}

void BatchRun::ask_to_join(const db::Task& task) {
    Member m;
    m.task = task;
    m.task_dir = layout::task_dir(r_.options_.campaign_dir, task.id);
    fs::create_directories(m.task_dir);
    auto lock = RunLock::try_acquire(layout::task_lock(m.task_dir));
    if (!lock) {
        requeue_task(db_, task.id, worker_, "its run directory was locked by another process; it waits");
        return;
    }
    m.lock.emplace(std::move(*lock));
    m.lock->note_holder(child_->pid());
    m.phase = Member::Phase::joining;
    m.request = next_request_++;
    m.asked = SteadyClock::now();
    write_json_atomically(layout::task_config(m.task_dir), simulate_config_of(m.task));
    batch_joins::write_request(joins_, m.request,
                               {{"config", "../tasks/" + layout::config_from_tasks_root(m.task.id)},
                                {"out", "../tasks/" + layout::run_dir_from_tasks_root(m.task.id)}});
    members_.push_back(std::move(m));
    show_members();
}

std::vector<Member*> BatchRun::unrecorded() {
    std::vector<Member*> out;
    for (Member& m : members_)
        if (m.phase != Member::Phase::recorded) out.push_back(&m);
    return out;
}

bool BatchRun::beat_when_due() {
    if (SteadyClock::now() < next_beat_) return true;
    bool kept = true;
    for (Member* m : unrecorded())
        if (!r_.beat(db_, m->task.id, worker_)) kept = false;
    next_beat_ = SteadyClock::now() + r_.options_.heartbeat_interval;
    return kept;
}

std::optional<Ending> BatchRun::follow() {
    next_beat_ = SteadyClock::now() + r_.options_.heartbeat_interval;
    bool lost = false;
    for (;;) {
        status_ = child_->poll();
        harvest();
        if (status_) return std::nullopt;
        if (g_stop) {
            // The child checkpoints on SIGTERM at the end of its current chunk; the worker gives
            // its tasks back (joining ones too) when it stops.
            child_->terminate(kStopGraceMs);
            harvest();
            for (Member* m : unrecorded())
                if (m->analysis) record(*m);
            return Ending::stopped;
        }
        offer_a_place();
        if (!beat_when_due()) lost = true;
        if (lost) {
            // Another runner took a member over (this worker looked dead): stop the batch,
            // give the others back; all of them resume from their checkpoints.
            child_->terminate(kStopGraceMs);
            for (Member* m : unrecorded())
                requeue_task(db_, m->task.id, worker_, "its batch was stopped (a member was taken over)");
            r_.post("lost   batch " + name_ + ": a member was requeued by another runner; the batch was stopped");
            return Ending::lost;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
}

void BatchRun::wind_down() {
    // The child has gone: a request it never answered was not taken up (a run that had started
    // to join resumes from its checkpoint, if any, in another batch).
    for (Member* m : unrecorded()) {
        if (m->phase != Member::Phase::joining) continue;
        batch_joins::remove_request(joins_, m->request);
        m->phase = Member::Phase::recorded;
        requeue_task(db_, m->task.id, worker_, "its batch ended before it could join");
        m->lock.reset();
    }
    show_members();
    // Wait for the last analyses, heartbeating (they can take minutes).
    for (;;) {
        harvest();
        bool pending = false;
        for (const Member& m : members_) pending = pending || (m.analysis && m.phase != Member::Phase::recorded);
        if (!pending) break;
        beat_when_due();
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
}

Ending BatchRun::conclude() {
    // Members without a result.json.
    std::vector<db::Task> unfinished;
    for (Member* m : unrecorded()) unfinished.push_back(m->task);
    if (unfinished.empty()) return any_failed_ && !any_done_ ? Ending::failed : Ending::done;
    const std::string why = describe_wait_status(*status_) + ": " + last_error_line(batch_log_);
    if (WIFEXITED(*status_) && WEXITSTATUS(*status_) == kSimulateInterrupted) {
        std::this_thread::sleep_for(std::chrono::milliseconds(300));
        if (g_stop) return Ending::stopped;
        for (const db::Task& t : unfinished) requeue_task(db_, t.id, worker_, stop_note());
        r_.post("note   batch " + name_ + ": interrupted by a signal; its runs were requeued");
        return Ending::lost;
    }
    if (WIFSIGNALED(*status_)) {
        std::this_thread::sleep_for(std::chrono::milliseconds(300));
        if (g_stop) return Ending::stopped;
    }
    // The batch could not run (a member's checkpoint unreadable, a config refused, a crash):
    // its unfinished members run one by one, each with the single-run recovery rules.
    r_.post("note   batch " + name_ + " ended without finishing " + std::to_string(unfinished.size()) + " run(s) (" +
            why + "); running them one by one");
    for (Member& m : members_) m.lock.reset();
    Ending last = Ending::done;
    for (const db::Task& t : unfinished) {
        if (g_stop) return Ending::stopped;
        last = r_.run_task(db_, worker_, index_, t);
        r_.count_ending(last);
        if (last == Ending::stopped) return last;
    }
    return last;
}

}  // namespace silo::campaign::runner_internal
