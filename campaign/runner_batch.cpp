// Batches: compatible pending tasks claimed together and advanced by one
// `silo simulate --batch` child; each member recorded as soon as it finishes, and, while the
// batch has fewer than --batch-size runs going, a compatible pending task claimed and asked to
// join it (campaign/batch_joins.hpp), so that the device stays full.
#include <sys/wait.h>

#include <deque>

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
    std::optional<std::future<db::TaskOutput>> analysis;
};

}  // namespace

std::vector<db::Task> Runner::claim_batch_mates(db::CampaignDb& db, const std::string& worker, const db::Task& first) {
    std::vector<db::Task> batch = {first};
    if (options_.batch_size <= 1) return batch;
    const json signature = batch_signature(first);
    while (static_cast<int>(batch.size()) < options_.batch_size && !g_stop && take_claim()) {
        std::optional<db::Task> mate;
        try {
            // Runs at different steps of their own share a batch (each keeps its own step).
            mate = db.claim_next(worker, first.kind, [&](const db::Task& t) { return batch_signature(t) == signature; });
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
    // A task whose id is not a name (an altered database) fails alone, with the words a single
    // run's would: its batch mates run. True when it was such a task.
    auto failed_as_unsafe = [&](const db::Task& t) {
        try {
            layout::checked_task_id(t.id);
            return false;
        } catch (const layout::UnsafeTaskId& e) {
            const std::string reason = std::string("runner error: ") + e.what();
            try {
                db.fail(t.id, worker, reason);
            } catch (const std::exception&) {
            }
            count_ending(Ending::failed);
            post("failed " + task_label(t) + " (" + printable(t.id, 80) + "): " + reason);
            return true;
        }
    };
    std::vector<db::Task> sound;
    for (const db::Task& t : tasks)
        if (!failed_as_unsafe(t)) sound.push_back(t);
    if (sound.empty()) return Ending::failed;
    // Each member's directory lock, held by this worker and the child (fds 3, 4, ...; a run
    // that joins later by this worker alone). A member whose directory is busy waits for
    // another batch.
    std::deque<Member> members;
    for (const db::Task& t : sound) {
        const fs::path task_dir = layout::task_dir(options_.campaign_dir, t.id);
        fs::create_directories(task_dir);
        if (auto lock = RunLock::try_acquire(layout::task_lock(task_dir))) {
            members.emplace_back();
            members.back().task = t;
            members.back().task_dir = task_dir;
            members.back().lock.emplace(std::move(*lock));
        } else {
            requeue_task(db, t.id, worker, "its run directory was locked by another process; it waits");
        }
    }
    if (members.empty()) return Ending::lost;
    std::vector<db::Task> first_members;
    for (const Member& m : members) first_members.push_back(m.task);
    const fs::path batch_file = write_batch_file(options_.campaign_dir, first_members);
    const std::string name = batch_file.stem().string();
    const fs::path batch_log = fs::path(batch_file).replace_extension(".log");
    const fs::path joins = batch_joins::join_dir(batch_file);
    fs::remove_all(joins);  // what an earlier batch of this name left
    fs::create_directories(joins);
    std::vector<std::string> args = {"simulate", "--batch", fs::absolute(batch_file).string()};
    const bool refill = options_.batch_size > 1 && options_.refill_batches;
    if (refill) {
        args.push_back("--join-dir");
        args.push_back(fs::absolute(joins).string());
        args.push_back("--batch-size");
        args.push_back(std::to_string(options_.batch_size));
    }
    append_common_args(args, index);
    std::string command = options_.simulate_executable;
    for (const auto& a : args) command += " " + a;
    for (const Member& m : members)
        append_line(layout::task_log(m.task_dir), "== " + utc_now() + " attempt " + std::to_string(m.task.attempts) +
                                                      " by " + worker + ", in a batch of " +
                                                      std::to_string(members.size()) + " (output in batches/" + name +
                                                      ".log): " + command);
    append_line(batch_log, "== " + utc_now() + " by " + worker + ": " + command);
    std::vector<int> fds;
    for (const Member& m : members) fds.push_back(m.lock->fd());
    ChildProcess child = ChildProcess::spawn(
        {options_.simulate_executable, args, layout::tasks_root(options_.campaign_dir), batch_log, fds});
    for (const Member& m : members) m.lock->note_holder(child.pid());
    const int device = device_of(index);
    auto log_started = [&](const Member& m, const std::string& how) {
        try {
            db.log_event("started",
                         "pid " + std::to_string(child.pid()) + ", backend " + child_backend() +
                             (device >= 0 ? ", device " + std::to_string(device) : std::string()) + ", " + how +
                             (resume_step(m.task.id) > 0 ? ", resuming" : ""),
                         m.task.id, worker);
        } catch (const db::SqliteError&) {
        }
    };
    for (const Member& m : members) log_started(m, "batch of " + std::to_string(members.size()));

    // The display's list of this worker's tasks: the batch's members now.
    auto show_members = [&] {
        std::vector<db::Task> now;
        for (const Member& m : members)
            if (m.phase != Member::Phase::recorded) now.push_back(m.task);
        std::lock_guard lock(mutex_);
        slots_[static_cast<std::size_t>(index)].tasks = now;
    };

    // Members: running -> analysing (its result.json appeared) -> recorded; a joining one
    // becomes running when the child says it joined.
    bool any_failed = false, any_done = false;
    auto record = [&](Member& m) {
        m.phase = Member::Phase::recorded;
        const Ending e = record_analysis(db, worker, m.task, m.task_dir, *m.analysis);
        count_ending(e);
        any_done = any_done || e == Ending::done;
        any_failed = any_failed || e == Ending::failed;
        m.lock.reset();
    };
    auto fail_member = [&](Member& m, const std::string& reason) {
        m.phase = Member::Phase::recorded;
        record_failure(db, worker, m.task, m.task_dir, reason);
        count_ending(Ending::failed);
        any_failed = true;
        m.lock.reset();
    };
    // Starts the analysis of members whose result.json appeared; records those analysed; takes
    // the child's answers to join requests.
    auto harvest = [&] {
        bool changed = false;
        for (Member& m : members) {
            if (m.phase == Member::Phase::joining) {
                const auto answer = batch_joins::read_answer(joins, m.request);
                if (!answer) continue;
                batch_joins::remove_request(joins, m.request);
                changed = true;
                if (!answer->joined) {
                    if (fs::exists(layout::run_dir(m.task_dir) / "result.json")) {
                        // Finished meanwhile by someone else: analysed by the next claim, never set aside.
                        m.phase = Member::Phase::recorded;
                        requeue_task(db, m.task.id, worker, "its run had finished; it is analysed next");
                        m.lock.reset();
                        continue;
                    }
                    fail_member(m, "could not join batch " + name + ": " + answer->reason);
                    continue;
                }
                m.phase = Member::Phase::running;
                append_line(layout::task_log(m.task_dir), "== " + utc_now() + " attempt " + std::to_string(m.task.attempts) +
                                                              " by " + worker + ", joined the running batch " + name +
                                                              " (output in batches/" + name + ".log)");
                log_started(m, "joined batch " + name);
            }
            if (m.phase != Member::Phase::running) continue;
            if (!m.analysis) {
                const auto result = read_json_file(layout::run_dir(m.task_dir) / "result.json");
                if (!result) continue;
                if (result->value("status", "") == "failed") {
                    fail_member(m, "run failed: " + result->value("stop_reason", std::string("(no reason given)")));
                    changed = true;
                    continue;
                }
                m.analysis = std::async(std::launch::async, [this, t = m.task, r = *result] {
                    return analyse_finished_run(t, options_.campaign_dir, r);
                });
            }
            if (m.analysis->wait_for(std::chrono::seconds(0)) == std::future_status::ready) {
                record(m);
                changed = true;
            }
        }
        if (changed) show_members();
    };
    // Keeps a few requests waiting (batch_joins::waiting_requests): the child takes one in
    // wherever a place is free (a member has finished, or the batch started with fewer than
    // --batch-size) at the end of a chunk of steps.
    const json signature = batch_signature(members.front().task);
    const db::TaskKind kind = members.front().task.kind;
    int next_request = 0;
    auto next_join_try = SteadyClock::now();
    auto offer_a_place = [&] {
        if (!refill || g_stop || SteadyClock::now() < next_join_try) return;
        int waiting = 0;
        for (const Member& m : members) waiting += m.phase == Member::Phase::joining;
        if (waiting >= batch_joins::waiting_requests(options_.batch_size) || !take_claim()) return;
        std::optional<db::Task> task;
        try {
            // Not a finished run waiting to be analysed (a runner stopped before it recorded
            // it): that is the next claim's, never a batch's to run again.
            task = db.claim_next(worker, kind, [&](const db::Task& t) {
                return !layout::task_id_problem(t.id) && batch_signature(t) == signature && resume_step(t.id) >= 0;
            });
        } catch (const db::SqliteError&) {
        }
        if (!task) {
            claims_left_.fetch_add(1);
            next_join_try = SteadyClock::now() + kJoinRetry;
            return;
        }
        if (failed_as_unsafe(*task)) return;
        Member m;
        m.task = *task;
        m.task_dir = layout::task_dir(options_.campaign_dir, task->id);
        fs::create_directories(m.task_dir);
        auto lock = RunLock::try_acquire(layout::task_lock(m.task_dir));
        if (!lock) {
            requeue_task(db, task->id, worker, "its run directory was locked by another process; it waits");
            return;
        }
        m.lock.emplace(std::move(*lock));
        m.lock->note_holder(child.pid());
        m.phase = Member::Phase::joining;
        m.request = next_request++;
        write_json_atomically(layout::task_config(m.task_dir), simulate_config_of(m.task));
        batch_joins::write_request(joins, m.request,
                                   {{"config", "../tasks/" + layout::config_from_tasks_root(m.task.id)},
                                    {"out", "../tasks/" + layout::run_dir_from_tasks_root(m.task.id)}});
        members.push_back(std::move(m));
        show_members();
    };
    auto unrecorded = [&] {
        std::vector<Member*> out;
        for (Member& m : members)
            if (m.phase != Member::Phase::recorded) out.push_back(&m);
        return out;
    };

    auto next_beat = SteadyClock::now() + options_.heartbeat_interval;
    std::optional<int> status;
    bool lost = false;
    for (;;) {
        status = child.poll();
        harvest();
        if (status) break;
        if (g_stop) {
            // The child checkpoints on SIGTERM at the end of its current chunk; the worker gives
            // its tasks back (joining ones too) when it stops.
            child.terminate(kStopGraceMs);
            harvest();
            for (Member* m : unrecorded())
                if (m->analysis) record(*m);
            return Ending::stopped;
        }
        offer_a_place();
        if (SteadyClock::now() >= next_beat) {
            for (Member* m : unrecorded())
                if (!beat(db, m->task.id, worker)) lost = true;
            next_beat = SteadyClock::now() + options_.heartbeat_interval;
        }
        if (lost) {
            // Another runner took a member over (this worker looked dead): stop the batch,
            // give the others back; all of them resume from their checkpoints.
            child.terminate(kStopGraceMs);
            for (Member* m : unrecorded())
                requeue_task(db, m->task.id, worker, "its batch was stopped (a member was taken over)");
            post("lost   batch " + name + ": a member was requeued by another runner; the batch was stopped");
            return Ending::lost;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    // The child has gone: a request it never answered was not taken up (a run that had started
    // to join resumes from its checkpoint, if any, in another batch).
    for (Member* m : unrecorded()) {
        if (m->phase != Member::Phase::joining) continue;
        batch_joins::remove_request(joins, m->request);
        m->phase = Member::Phase::recorded;
        requeue_task(db, m->task.id, worker, "its batch ended before it could join");
        m->lock.reset();
    }
    show_members();
    // Wait for the last analyses, heartbeating (they can take minutes).
    for (;;) {
        harvest();
        bool pending = false;
        for (const Member& m : members) pending = pending || (m.analysis && m.phase != Member::Phase::recorded);
        if (!pending) break;
        if (SteadyClock::now() >= next_beat) {
            for (Member* m : unrecorded()) beat(db, m->task.id, worker);
            next_beat = SteadyClock::now() + options_.heartbeat_interval;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    // Members without a result.json.
    std::vector<db::Task> unfinished;
    for (Member* m : unrecorded()) unfinished.push_back(m->task);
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
    for (Member& m : members) m.lock.reset();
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
