#include "campaign/recovery.hpp"

#include <functional>

#include "campaign/child_process.hpp"
#include "db/sqlite.hpp"
#include "db/timestamp.hpp"

namespace silo::campaign {
namespace {

// A running task: its id and the worker that holds it.
struct RunningTask {
    std::string id, worker;
};

// One IMMEDIATE transaction: the tasks are read and requeued with no other writer in between,
// so a task claimed by a live worker meanwhile is never touched.
std::vector<std::string> requeue_where(db::CampaignDb& db, const std::function<bool(const RunningTask&)>& select,
                                       const std::function<std::string(const RunningTask&)>& reason,
                                       const std::string& event_kind) {
    db::Connection& c = db.connection();
    db::Transaction transaction(c);
    std::vector<RunningTask> running;
    {
        db::Statement find = c.prepare(
            "SELECT id, worker FROM tasks WHERE state = 'running' ORDER BY rowid");
        while (find.step()) running.push_back({find.get<std::string>(0), find.get<std::string>(1)});
    }
    const std::string now = db::to_iso8601(db::Clock::now());
    std::vector<std::string> requeued;
    db::Statement update = c.prepare(
        "UPDATE tasks SET state = 'pending', attempts = MAX(attempts - 1, 0), error = ?1 "
        "WHERE id = ?2 AND state = 'running' AND worker = ?3");
    db::Statement event = c.prepare(
        "INSERT INTO events (at, task_id, worker, kind, message) VALUES (?1, ?2, ?3, ?4, ?5)");
    for (const RunningTask& task : running) {
        if (!select(task)) continue;
        const std::string why = reason(task);
        update.reset();
        update.bind_all(why, task.id, task.worker).run();
        if (c.changes() != 1) continue;
        event.reset();
        event.bind_all(now, task.id, task.worker, event_kind, why).run();
        requeued.push_back(task.id);
    }
    transaction.commit();
    return requeued;
}

}  // namespace

std::vector<std::string> requeue_dead_workers(db::CampaignDb& db) {
    return requeue_where(
        db, [](const RunningTask& t) { return worker_is_dead_on_this_host(t.worker); },
        [](const RunningTask& t) { return "worker " + t.worker + " is gone (its process no longer exists)"; },
        "requeued_dead_worker");
}

std::vector<std::string> requeue_tasks_of_worker(db::CampaignDb& db, const std::string& worker,
                                                 const std::string& reason) {
    return requeue_where(
        db, [&](const RunningTask& t) { return t.worker == worker; }, [&](const RunningTask&) { return reason; },
        "requeued_by_runner");
}

bool requeue_task(db::CampaignDb& db, const std::string& task_id, const std::string& worker,
                  const std::string& reason) {
    return !requeue_where(
                db, [&](const RunningTask& t) { return t.id == task_id && t.worker == worker; },
                [&](const RunningTask&) { return reason; }, "requeued_by_runner")
                .empty();
}

int pending_tasks_that_can_run(db::CampaignDb& db) {
    db::Statement count = db.connection().prepare(
        "SELECT COUNT(*) FROM tasks AS t WHERE t.state = 'pending' AND NOT EXISTS ("
        "  SELECT 1 FROM tasks AS d WHERE d.id = t.depends_on AND d.state = 'failed')");
    count.step();
    return count.get<int>(0);
}

}  // namespace silo::campaign
