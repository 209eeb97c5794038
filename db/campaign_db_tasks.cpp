// CampaignDb's task queue: tasks in, claims, heartbeats, completion with results, failures,
// requeues.
#include <stdexcept>
#include <utility>

#include "db/campaign_db.hpp"
#include "db/campaign_db_rows.hpp"

namespace silo::db {

using nlohmann::json;
using namespace rows;

namespace {

// Who holds a task now, read inside the caller's write transaction.
struct TaskHolder {
    bool exists = false;
    std::string state;
    std::optional<std::string> worker;
    int attempts = 0;
    int max_attempts = 0;
};

TaskHolder holder_of(Connection& connection, const std::string& task_id) {
    Statement query = connection.prepare(
        "SELECT state, worker, attempts, max_attempts FROM tasks WHERE id = ?1");
    query.bind_all(task_id);
    TaskHolder holder;
    if (!query.step()) return holder;
    holder.exists = true;
    holder.state = query.get<std::string>(0);
    holder.worker = query.get<std::optional<std::string>>(1);
    holder.attempts = query.get<int>(2);
    holder.max_attempts = query.get<int>(3);
    return holder;
}

bool is_held_by(const TaskHolder& holder, const std::string& worker) {
    return holder.exists && holder.state == "running" && holder.worker == worker;
}

std::string describe_holder(const std::string& task_id, const TaskHolder& holder) {
    if (!holder.exists) return "no task " + task_id;
    return "task " + task_id + " is " + holder.state +
           (holder.worker ? " (worker " + *holder.worker + ")" : std::string());
}

}  // namespace

// ---- Tasks ------------------------------------------------------------------------------------

int CampaignDb::upsert_tasks(const std::vector<TaskSpec>& specs) {
    std::lock_guard lock(*mutex_);
    Transaction transaction(connection_);
    const std::string now = now_text();
    // ON CONFLICT (id) DO NOTHING rather than INSERT OR IGNORE: only an existing id is skipped;
    // a NOT NULL or CHECK violation still fails loudly.
    Statement insert = connection_.prepare(
        "INSERT INTO tasks (id, kind, params, shape, aspect_ratio, orifice_mm, rotation_hz, seed, "
        "depends_on, max_attempts, run_dir, created_at) "
        "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12) "
        "ON CONFLICT (id) DO NOTHING");
    Statement existing = connection_.prepare("SELECT kind, params FROM tasks WHERE id = ?1");
    int added = 0;
    for (const TaskSpec& spec : specs) {
        if (spec.id.empty()) throw std::invalid_argument("a task needs an id");
        // A fill has no orifice and no rotation of its own: NULL, as the schema says.
        const bool discharge = spec.kind == TaskKind::discharge;
        const std::optional<double> orifice_mm = discharge ? std::optional(spec.point.orifice_mm) : std::nullopt;
        const std::optional<double> rotation_hz = discharge ? std::optional(spec.point.rotation_hz) : std::nullopt;
        insert.reset();
        insert
            .bind_all(spec.id, to_string(spec.kind), spec.params.dump(), spec.point.shape,
                      spec.point.aspect_ratio, orifice_mm, rotation_hz, spec.point.seed,
                      spec.depends_on, spec.max_attempts, spec.run_dir, now)
            .run();
        if (connection_.changes() == 1) {
            ++added;
            continue;
        }
        existing.reset();
        existing.bind_all(spec.id);
        existing.step();
        if (existing.get<std::string>(0) != to_string(spec.kind) ||
            json::parse(existing.get<std::string>(1)) != spec.params)
            throw std::invalid_argument("task id " + spec.id +
                                        " already exists with different kind or parameters");
    }
    if (added > 0)
        insert_event("tasks_added", std::to_string(added) + " new of " +
                                        std::to_string(specs.size()),
                     std::nullopt, std::nullopt);
    before_commit("upsert_tasks");
    transaction.commit();  // the deferred depends_on foreign keys are checked here
    return added;
}

std::optional<Task> CampaignDb::claim_next(const std::string& worker, std::optional<TaskKind> kind,
                                           const std::function<bool(const Task&)>& accept, ClaimOrder order) {
    std::lock_guard lock(*mutex_);
    // IMMEDIATE: the SELECT and the UPDATE below see and change the same state, with no other
    // writer in between; that is what makes a claim exclusive across processes.
    Transaction transaction(connection_);
    std::optional<std::string> kind_text;
    if (kind) kind_text = std::string(to_string(*kind));
    // A task whose parameters name no particle count sorts before those that do (SQL's NULL).
    const char* size_first =
        order == ClaimOrder::fewest_particles ? "json_extract(t.params, '$.run.particles.count'), " : "";
    Statement pick = connection_.prepare(
        std::string("SELECT t.id FROM tasks AS t "
                    "WHERE t.state = 'pending' AND (?1 IS NULL OR t.kind = ?1) "
                    "  AND (t.depends_on IS NULL OR EXISTS ("
                    "       SELECT 1 FROM tasks AS d WHERE d.id = t.depends_on AND d.state = 'done')) "
                    "ORDER BY t.kind = 'fill' DESC, ") +
        size_first + "t.created_at, t.rowid LIMIT ?2");
    pick.bind_all(kind_text, accept ? -1 : 1);
    std::vector<std::string> candidates;
    while (pick.step()) candidates.push_back(pick.get<std::string>(0));
    pick.reset();  // done reading before the same table is written
    std::optional<std::string> id;
    for (const std::string& c : candidates) {
        if (!accept) {
            id = c;
            break;
        }
        Statement read = connection_.prepare(select_tasks("WHERE t.id = ?1"));
        read.bind_all(c);
        read.step();
        if (accept(read_task(read))) {
            id = c;
            break;
        }
    }
    if (!id) return std::nullopt;  // the transaction rolls back: nothing was written

    const std::string now = now_text();
    connection_
        .prepare("UPDATE tasks SET state = 'running', attempts = attempts + 1, worker = ?1, "
                 "started_at = ?2, heartbeat_at = ?2, finished_at = NULL "
                 "WHERE id = ?3 AND state = 'pending'")
        .bind_all(worker, now, *id)
        .run();
    insert_event("claimed", "", *id, worker);

    Statement read = connection_.prepare(select_tasks("WHERE t.id = ?1"));
    read.bind_all(*id);
    read.step();
    Task task = read_task(read);
    before_commit("claim_next");
    transaction.commit();
    return task;
}

bool CampaignDb::heartbeat(const std::string& task_id, const std::string& worker) {
    std::lock_guard lock(*mutex_);
    Transaction transaction(connection_);
    connection_
        .prepare("UPDATE tasks SET heartbeat_at = ?1 "
                 "WHERE id = ?2 AND state = 'running' AND worker = ?3")
        .bind_all(now_text(), task_id, worker)
        .run();
    const bool held = connection_.changes() == 1;
    before_commit("heartbeat");
    transaction.commit();
    return held;
}

bool CampaignDb::complete(const std::string& task_id, const std::string& worker,
                          const TaskOutput& output) {
    std::lock_guard lock(*mutex_);
    Transaction transaction(connection_);
    const TaskHolder holder = holder_of(connection_, task_id);
    if (!is_held_by(holder, worker)) {
        // Typically a worker that was presumed dead and requeued: its results are dropped, the
        // task runs again elsewhere. Keep a trace of it.
        insert_event("complete_refused", describe_holder(task_id, holder),
                     holder.exists ? std::optional(task_id) : std::nullopt, worker);
        transaction.commit();
        return false;
    }

    write_output(task_id, worker, output);
    before_commit("complete");
    transaction.commit();
    return true;
}

std::optional<TaskState> CampaignDb::fail(const std::string& task_id, const std::string& worker,
                                          const std::string& reason) {
    std::lock_guard lock(*mutex_);
    Transaction transaction(connection_);
    const TaskHolder holder = holder_of(connection_, task_id);
    if (!is_held_by(holder, worker)) return std::nullopt;
    const TaskState next = write_failure(task_id, worker, holder.attempts, holder.max_attempts, reason);
    before_commit("fail");
    transaction.commit();
    return next;
}

std::optional<TaskState> CampaignDb::record_external(const std::string& task_id, const ExternalResult& result) {
    std::lock_guard lock(*mutex_);
    Transaction transaction(connection_);
    const std::string now = now_text();
    connection_
        .prepare(
            "UPDATE tasks SET state = 'running', attempts = attempts + 1, worker = ?1, "
            "started_at = ?2, heartbeat_at = ?2, finished_at = NULL WHERE id = ?3 AND state = 'pending'")
        .bind_all(result.worker, now, task_id)
        .run();
    if (connection_.changes() != 1) return std::nullopt;  // taken meanwhile (a local runner): left alone
    insert_event(result.claim_kind, result.claim_message, task_id, result.worker);
    std::optional<TaskState> state = TaskState::done;
    if (result.output) {
        write_output(task_id, result.worker, *result.output);
    } else {
        const TaskHolder holder = holder_of(connection_, task_id);
        state = write_failure(task_id, result.worker, holder.attempts, holder.max_attempts, result.reason);
    }
    before_commit("record_external");
    transaction.commit();
    return state;
}

void CampaignDb::write_output(const std::string& task_id, const std::string& worker, const TaskOutput& output) {
    const ResultRecord& r = output.result;
    connection_
        .prepare("INSERT INTO results (task_id, q_kg_s, q_err_kg_s, q_particles_s, window_begin, "
                 "window_end, excluded_time, clog_count, flowing_fraction, exits, classification, "
                 "wall_time_s, particle_steps_per_s, json) "
                 "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14)")
        .bind_all(task_id, r.q_kg_s, r.q_err_kg_s, r.q_particles_s, r.window_begin, r.window_end,
                  r.excluded_time, r.clog_count, r.flowing_fraction, r.exits, r.classification,
                  r.wall_time_s, r.particle_steps_per_s, r.json.dump())
        .run();

    Statement average = connection_.prepare(
        "INSERT INTO orifice_averages (task_id, quantity, value, error) VALUES (?1, ?2, ?3, ?4)");
    for (const OrificeAverage& a : output.orifice_averages) {
        average.reset();
        average.bind_all(task_id, a.quantity, a.value, a.error).run();
    }
    Statement point = connection_.prepare(
        "INSERT INTO aeff_profiles (task_id, z_over_d, a_eff_over_g, count) "
        "VALUES (?1, ?2, ?3, ?4)");
    for (const AeffPoint& p : output.aeff_profile) {
        point.reset();
        point.bind_all(task_id, p.z_over_d, p.a_eff_over_g, p.count).run();
    }
    Statement artifact = connection_.prepare(
        "INSERT INTO artifacts (task_id, kind, path, size_bytes, sha256) "
        "VALUES (?1, ?2, ?3, ?4, ?5)");
    for (const Artifact& a : output.artifacts) {
        artifact.reset();
        artifact.bind_all(task_id, a.kind, a.path, a.size_bytes, a.sha256).run();
    }

    const std::string now = now_text();
    connection_
        .prepare("UPDATE tasks SET state = 'done', finished_at = ?1, heartbeat_at = ?1, "
                 "error = NULL WHERE id = ?2")
        .bind_all(now, task_id)
        .run();
    insert_event("done", "", task_id, worker);
}

TaskState CampaignDb::write_failure(const std::string& task_id, const std::string& worker, int attempts,
                                    int max_attempts, const std::string& reason) {
    const TaskState next = attempts < max_attempts ? TaskState::pending : TaskState::failed;
    connection_
        .prepare("UPDATE tasks SET state = ?1, error = ?2, finished_at = ?3 WHERE id = ?4")
        .bind_all(to_string(next), reason, now_text(), task_id)
        .run();
    const std::string of = " (attempt " + std::to_string(attempts) + " of " + std::to_string(max_attempts) + ")";
    insert_event(next == TaskState::pending ? "failed_will_retry" : "failed", reason + of, task_id, worker);
    return next;
}

std::vector<std::string> CampaignDb::requeue_stale(Clock::duration older_than) {
    std::lock_guard lock(*mutex_);
    Transaction transaction(connection_);
    // The timestamps are fixed-width ISO-8601, so the text comparison is a time comparison.
    const std::string cutoff = to_iso8601(options_.clock() - older_than);
    // Read all stale tasks first: updating rows while a SELECT still walks them (through the
    // state index) is not guaranteed to visit each row once.
    struct Stale {
        std::string id, worker, heartbeat_at;
    };
    std::vector<Stale> stale;
    Statement find = connection_.prepare(
        "SELECT id, worker, heartbeat_at FROM tasks "
        "WHERE state = 'running' AND heartbeat_at < ?1 ORDER BY heartbeat_at, rowid");
    find.bind_all(cutoff);
    while (find.step())
        stale.push_back({find.get<std::string>(0), find.get<std::string>(1),
                         find.get<std::string>(2)});

    std::vector<std::string> requeued;
    Statement requeue = connection_.prepare(
        "UPDATE tasks SET state = 'pending', attempts = MAX(attempts - 1, 0), error = ?1 "
        "WHERE id = ?2");
    for (const Stale& task : stale) {
        const std::string reason =
            "worker " + task.worker + " stopped heartbeating (last " + task.heartbeat_at + ")";
        requeue.reset();
        requeue.bind_all(reason, task.id).run();
        insert_event("requeued_stale", reason, task.id, task.worker);
        requeued.push_back(task.id);
    }
    before_commit("requeue_stale");
    transaction.commit();
    return requeued;
}

int CampaignDb::retry_failed() {
    std::lock_guard lock(*mutex_);
    Transaction transaction(connection_);
    connection_.exec("UPDATE tasks SET state = 'pending', attempts = 0 WHERE state = 'failed'");
    const int count = connection_.changes();
    if (count > 0)
        insert_event("retry_failed", std::to_string(count) + " failed tasks requeued",
                     std::nullopt, std::nullopt);
    before_commit("retry_failed");
    transaction.commit();
    return count;
}

std::vector<std::string> CampaignDb::drop_unstarted(const std::set<std::string>& keep) {
    std::lock_guard lock(*mutex_);
    Transaction transaction(connection_);
    std::vector<std::string> candidates;
    {
        Statement q = connection_.prepare(
            "SELECT id FROM tasks WHERE state = 'pending' AND attempts = 0 AND started_at IS NULL "
            "ORDER BY kind = 'fill', rowid");  // discharges first: they free their fills
        while (q.step())
            if (!keep.count(q.get<std::string>(0))) candidates.push_back(q.get<std::string>(0));
    }
    std::vector<std::string> dropped;
    for (const std::string& id : candidates) {
        Statement dependents = connection_.prepare("SELECT COUNT(*) FROM tasks WHERE depends_on = ?1");
        dependents.bind(1, id);
        if (dependents.step() && dependents.get<int64_t>(0) > 0) continue;
        Statement del = connection_.prepare("DELETE FROM tasks WHERE id = ?1");
        del.bind(1, id);
        del.step();
        dropped.push_back(id);
    }
    if (!dropped.empty())
        insert_event("drop_unstarted", std::to_string(dropped.size()) + " never-started tasks not in the campaign file removed",
                     std::nullopt, std::nullopt);
    before_commit("drop_unstarted");
    transaction.commit();
    return dropped;
}

}  // namespace silo::db
