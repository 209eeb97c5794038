#include "db/campaign_db.hpp"

#include <sqlite3.h>

#include <algorithm>
#include <charconv>
#include <cstring>
#include <fstream>
#include <ostream>
#include <stdexcept>
#include <utility>

#include "db/schema.hpp"
#include "db/sha256.hpp"

namespace silo::db {

namespace fs = std::filesystem;
using nlohmann::json;

// ---- Names of kinds and states ----------------------------------------------------------------

std::string_view to_string(TaskKind kind) {
    return kind == TaskKind::fill ? "fill" : "discharge";
}

std::string_view to_string(TaskState state) {
    switch (state) {
        case TaskState::pending: return "pending";
        case TaskState::running: return "running";
        case TaskState::done: return "done";
        case TaskState::failed: return "failed";
    }
    return "?";
}

TaskKind task_kind_from_string(std::string_view text) {
    if (text == "fill") return TaskKind::fill;
    if (text == "discharge") return TaskKind::discharge;
    throw std::invalid_argument("unknown task kind '" + std::string(text) + "'");
}

TaskState task_state_from_string(std::string_view text) {
    for (TaskState state :
         {TaskState::pending, TaskState::running, TaskState::done, TaskState::failed})
        if (text == to_string(state)) return state;
    throw std::invalid_argument("unknown task state '" + std::string(text) + "'");
}

ExportFormat export_format_from_string(std::string_view text) {
    if (text == "csv") return ExportFormat::csv;
    if (text == "json") return ExportFormat::json;
    throw std::invalid_argument("unknown export format '" + std::string(text) +
                                "' (expected csv or json)");
}

// ---- Reading rows -----------------------------------------------------------------------------

namespace {

// Column lists shared by every query that reads a task or a result, so the readers below and
// the SELECTs cannot drift apart. Constant text only: values are always bound.
constexpr std::string_view kTaskColumns =
    "t.id, t.kind, t.params, t.shape, t.aspect_ratio, t.orifice_mm, t.rotation_hz, t.seed, "
    "t.depends_on, t.max_attempts, t.run_dir, t.state, t.attempts, t.created_at, t.started_at, "
    "t.finished_at, t.heartbeat_at, t.worker, t.error";
constexpr int kTaskColumnCount = 19;

constexpr std::string_view kResultColumns =
    "r.q_kg_s, r.q_err_kg_s, r.q_particles_s, r.window_begin, r.window_end, r.excluded_time, "
    "r.clog_count, r.flowing_fraction, r.exits, r.classification, r.wall_time_s, "
    "r.particle_steps_per_s, r.json";

std::optional<TimePoint> optional_time(const Statement& row, int column) {
    const auto text = row.get<std::optional<std::string>>(column);
    return text ? std::optional<TimePoint>(from_iso8601(*text)) : std::nullopt;
}

Task read_task(const Statement& row) {
    Task task;
    task.id = row.get<std::string>(0);
    task.kind = task_kind_from_string(row.get<std::string>(1));
    task.params = json::parse(row.get<std::string>(2));
    task.point.shape = row.get<std::string>(3);
    task.point.aspect_ratio = row.get<double>(4);
    task.point.orifice_mm = row.get<std::optional<double>>(5).value_or(0.0);
    task.point.rotation_hz = row.get<std::optional<double>>(6).value_or(0.0);
    task.point.seed = row.get<int64_t>(7);
    task.depends_on = row.get<std::optional<std::string>>(8);
    task.max_attempts = row.get<int>(9);
    task.run_dir = row.get<std::optional<std::string>>(10);
    task.state = task_state_from_string(row.get<std::string>(11));
    task.attempts = row.get<int>(12);
    task.created_at = from_iso8601(row.get<std::string>(13));
    task.started_at = optional_time(row, 14);
    task.finished_at = optional_time(row, 15);
    task.heartbeat_at = optional_time(row, 16);
    task.worker = row.get<std::optional<std::string>>(17);
    task.error = row.get<std::optional<std::string>>(18);
    return task;
}

ResultRecord read_result(const Statement& row, int first) {
    ResultRecord r;
    r.q_kg_s = row.get<std::optional<double>>(first + 0);
    r.q_err_kg_s = row.get<std::optional<double>>(first + 1);
    r.q_particles_s = row.get<std::optional<double>>(first + 2);
    r.window_begin = row.get<std::optional<double>>(first + 3);
    r.window_end = row.get<std::optional<double>>(first + 4);
    r.excluded_time = row.get<std::optional<double>>(first + 5);
    r.clog_count = row.get<std::optional<int64_t>>(first + 6);
    r.flowing_fraction = row.get<std::optional<double>>(first + 7);
    r.exits = row.get<std::optional<int64_t>>(first + 8);
    r.classification = row.get<std::optional<std::string>>(first + 9);
    r.wall_time_s = row.get<std::optional<double>>(first + 10);
    r.particle_steps_per_s = row.get<std::optional<double>>(first + 11);
    r.json = json::parse(row.get<std::string>(first + 12));
    return r;
}

std::string select_tasks(std::string_view where) {
    return "SELECT " + std::string(kTaskColumns) + " FROM tasks AS t " + std::string(where);
}

// Who holds a task now, read inside the caller's write transaction.
struct Holder {
    bool exists = false;
    std::string state;
    std::optional<std::string> worker;
    int attempts = 0;
    int max_attempts = 0;
};

Holder holder_of(Connection& connection, const std::string& task_id) {
    Statement query = connection.prepare(
        "SELECT state, worker, attempts, max_attempts FROM tasks WHERE id = ?1");
    query.bind_all(task_id);
    Holder holder;
    if (!query.step()) return holder;
    holder.exists = true;
    holder.state = query.get<std::string>(0);
    holder.worker = query.get<std::optional<std::string>>(1);
    holder.attempts = query.get<int>(2);
    holder.max_attempts = query.get<int>(3);
    return holder;
}

bool is_held_by(const Holder& holder, const std::string& worker) {
    return holder.exists && holder.state == "running" && holder.worker == worker;
}

std::string describe_holder(const std::string& task_id, const Holder& holder) {
    if (!holder.exists) return "no task " + task_id;
    return "task " + task_id + " is " + holder.state +
           (holder.worker ? " (worker " + *holder.worker + ")" : std::string());
}

}  // namespace

// ---- Opening ----------------------------------------------------------------------------------

CampaignDb::CampaignDb(fs::path path, Connection connection, CampaignDbOptions options)
    : path_(std::move(path)), connection_(std::move(connection)), options_(std::move(options)) {}

CampaignDb CampaignDb::open(const fs::path& path, CampaignDbOptions options) {
    Connection connection = Connection::open(path, options.connection);
    apply_migrations(connection);
    return CampaignDb(path, std::move(connection), std::move(options));
}

std::string CampaignDb::now_text() const { return to_iso8601(options_.clock()); }

void CampaignDb::set_fault_hook(std::function<void(std::string_view)> hook) {
    std::lock_guard lock(*mutex_);
    fault_hook_ = std::move(hook);
}

void CampaignDb::before_commit(std::string_view operation) {
    if (fault_hook_) fault_hook_(operation);
}

void CampaignDb::insert_event(std::string_view kind, std::string_view message,
                              const std::optional<std::string>& task_id,
                              const std::optional<std::string>& worker) {
    connection_
        .prepare("INSERT INTO events (at, task_id, worker, kind, message) "
                 "VALUES (?1, ?2, ?3, ?4, ?5)")
        .bind_all(now_text(), task_id, worker, kind, message)
        .run();
}

// ---- Campaign ---------------------------------------------------------------------------------

void CampaignDb::set_campaign(const CampaignInfo& info) {
    std::lock_guard lock(*mutex_);
    Transaction transaction(connection_);
    const std::string now = now_text();
    connection_
        .prepare(
            "INSERT INTO campaign (id, name, config, code_version, host, created_at, updated_at) "
            "VALUES (1, ?1, ?2, ?3, ?4, ?5, ?5) "
            "ON CONFLICT (id) DO UPDATE SET name = excluded.name, config = excluded.config, "
            "code_version = excluded.code_version, host = excluded.host, "
            "updated_at = excluded.updated_at")
        .bind_all(info.name, info.config.dump(), info.code_version, info.host, now)
        .run();
    insert_event("campaign_set", info.name + " (code " + info.code_version + ", host " +
                                     info.host + ")",
                 std::nullopt, std::nullopt);
    before_commit("set_campaign");
    transaction.commit();
}

std::optional<CampaignInfo> CampaignDb::campaign() {
    std::lock_guard lock(*mutex_);
    Statement query = connection_.prepare(
        "SELECT name, config, code_version, host, created_at, updated_at FROM campaign");
    if (!query.step()) return std::nullopt;
    CampaignInfo info;
    info.name = query.get<std::string>(0);
    info.config = json::parse(query.get<std::string>(1));
    info.code_version = query.get<std::string>(2);
    info.host = query.get<std::string>(3);
    info.created_at = from_iso8601(query.get<std::string>(4));
    info.updated_at = from_iso8601(query.get<std::string>(5));
    return info;
}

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

std::optional<Task> CampaignDb::claim_next(const std::string& worker,
                                           std::optional<TaskKind> kind,
                                           const std::function<bool(const Task&)>& accept) {
    std::lock_guard lock(*mutex_);
    // IMMEDIATE: the SELECT and the UPDATE below see and change the same state, with no other
    // writer in between; that is what makes a claim exclusive across processes.
    Transaction transaction(connection_);
    std::optional<std::string> kind_text;
    if (kind) kind_text = std::string(to_string(*kind));
    Statement pick = connection_.prepare(
        "SELECT t.id FROM tasks AS t "
        "WHERE t.state = 'pending' AND (?1 IS NULL OR t.kind = ?1) "
        "  AND (t.depends_on IS NULL OR EXISTS ("
        "       SELECT 1 FROM tasks AS d WHERE d.id = t.depends_on AND d.state = 'done')) "
        "ORDER BY t.kind = 'fill' DESC, t.created_at, t.rowid "
        "LIMIT ?2");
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
    const Holder holder = holder_of(connection_, task_id);
    if (!is_held_by(holder, worker)) {
        // Typically a worker that was presumed dead and requeued: its results are dropped, the
        // task runs again elsewhere. Keep a trace of it.
        insert_event("complete_refused", describe_holder(task_id, holder),
                     holder.exists ? std::optional(task_id) : std::nullopt, worker);
        transaction.commit();
        return false;
    }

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
    before_commit("complete");
    transaction.commit();
    return true;
}

std::optional<TaskState> CampaignDb::fail(const std::string& task_id, const std::string& worker,
                                          const std::string& reason) {
    std::lock_guard lock(*mutex_);
    Transaction transaction(connection_);
    const Holder holder = holder_of(connection_, task_id);
    if (!is_held_by(holder, worker)) return std::nullopt;

    const TaskState next =
        holder.attempts < holder.max_attempts ? TaskState::pending : TaskState::failed;
    connection_
        .prepare("UPDATE tasks SET state = ?1, error = ?2, finished_at = ?3 WHERE id = ?4")
        .bind_all(to_string(next), reason, now_text(), task_id)
        .run();
    const std::string attempts =
        " (attempt " + std::to_string(holder.attempts) + " of " +
        std::to_string(holder.max_attempts) + ")";
    insert_event(next == TaskState::pending ? "failed_will_retry" : "failed", reason + attempts,
                 task_id, worker);
    before_commit("fail");
    transaction.commit();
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

// ---- Queries ----------------------------------------------------------------------------------

StateCounts CampaignDb::counts_by_state() {
    std::lock_guard lock(*mutex_);
    Statement query = connection_.prepare("SELECT state, COUNT(*) FROM tasks GROUP BY state");
    StateCounts counts;
    while (query.step()) {
        const int64_t n = query.get<int64_t>(1);
        switch (task_state_from_string(query.get<std::string>(0))) {
            case TaskState::pending: counts.pending = n; break;
            case TaskState::running: counts.running = n; break;
            case TaskState::done: counts.done = n; break;
            case TaskState::failed: counts.failed = n; break;
        }
    }
    return counts;
}

std::vector<Task> CampaignDb::tasks(std::optional<TaskState> state) {
    std::lock_guard lock(*mutex_);
    std::optional<std::string> state_text;
    if (state) state_text = std::string(to_string(*state));
    Statement query = connection_.prepare(
        select_tasks("WHERE (?1 IS NULL OR t.state = ?1) ORDER BY t.created_at, t.rowid"));
    query.bind_all(state_text);
    std::vector<Task> found;
    while (query.step()) found.push_back(read_task(query));
    return found;
}

std::optional<Task> CampaignDb::task(const std::string& id) {
    std::lock_guard lock(*mutex_);
    Statement query = connection_.prepare(select_tasks("WHERE t.id = ?1"));
    query.bind_all(id);
    if (!query.step()) return std::nullopt;
    return read_task(query);
}

std::vector<ResultRow> CampaignDb::results() {
    std::lock_guard lock(*mutex_);
    Statement query = connection_.prepare(
        "SELECT " + std::string(kTaskColumns) + ", " + std::string(kResultColumns) +
        " FROM results AS r JOIN tasks AS t ON t.id = r.task_id "
        "ORDER BY t.kind, t.shape, t.aspect_ratio, t.orifice_mm, t.rotation_hz, t.seed");
    std::vector<ResultRow> rows;
    while (query.step()) rows.push_back({read_task(query), read_result(query, kTaskColumnCount)});
    return rows;
}

std::vector<OrificeAverage> CampaignDb::orifice_averages(const std::string& task_id) {
    std::lock_guard lock(*mutex_);
    Statement query = connection_.prepare(
        "SELECT quantity, value, error FROM orifice_averages WHERE task_id = ?1 ORDER BY quantity");
    query.bind_all(task_id);
    std::vector<OrificeAverage> found;
    while (query.step())
        found.push_back({query.get<std::string>(0), query.get<double>(1),
                         query.get<std::optional<double>>(2)});
    return found;
}

std::vector<AeffPoint> CampaignDb::aeff_profile(const std::string& task_id) {
    std::lock_guard lock(*mutex_);
    Statement query = connection_.prepare(
        "SELECT z_over_d, a_eff_over_g, count FROM aeff_profiles WHERE task_id = ?1 "
        "ORDER BY z_over_d");
    query.bind_all(task_id);
    std::vector<AeffPoint> found;
    while (query.step())
        found.push_back({query.get<double>(0), query.get<double>(1), query.get<int64_t>(2)});
    return found;
}

std::vector<Artifact> CampaignDb::artifacts(const std::string& task_id) {
    std::lock_guard lock(*mutex_);
    Statement query = connection_.prepare(
        "SELECT kind, path, size_bytes, sha256 FROM artifacts WHERE task_id = ?1 ORDER BY path");
    query.bind_all(task_id);
    std::vector<Artifact> found;
    while (query.step())
        found.push_back({query.get<std::string>(0), query.get<std::string>(1),
                         query.get<int64_t>(2), query.get<std::string>(3)});
    return found;
}

// ---- Events -----------------------------------------------------------------------------------

void CampaignDb::log_event(std::string_view kind, std::string_view message,
                           const std::optional<std::string>& task_id,
                           const std::optional<std::string>& worker) {
    std::lock_guard lock(*mutex_);
    Transaction transaction(connection_);
    insert_event(kind, message, task_id, worker);
    before_commit("log_event");
    transaction.commit();
}

std::vector<Event> CampaignDb::events(const std::optional<std::string>& task_id) {
    std::lock_guard lock(*mutex_);
    Statement query = connection_.prepare(
        "SELECT id, at, task_id, worker, kind, message FROM events "
        "WHERE (?1 IS NULL OR task_id = ?1) ORDER BY id");
    query.bind_all(task_id);
    std::vector<Event> found;
    while (query.step())
        found.push_back({query.get<int64_t>(0), from_iso8601(query.get<std::string>(1)),
                         query.get<std::optional<std::string>>(2),
                         query.get<std::optional<std::string>>(3), query.get<std::string>(4),
                         query.get<std::string>(5)});
    return found;
}

// ---- Checks and export ------------------------------------------------------------------------

bool CampaignDb::integrity_ok() {
    std::lock_guard lock(*mutex_);
    Statement integrity = connection_.prepare("PRAGMA integrity_check");
    // A healthy file answers one row, "ok"; a damaged one lists its problems instead.
    if (!integrity.step() || integrity.get<std::string>(0) != "ok" || integrity.step())
        return false;
    Statement foreign_keys = connection_.prepare("PRAGMA foreign_key_check");
    return !foreign_keys.step();  // any row is a dangling reference
}

std::vector<std::string> CampaignDb::integrity_problems(bool thorough, int limit) {
    std::lock_guard lock(*mutex_);
    std::vector<std::string> problems;
    // The limit is a constant of the call, never outside text.
    Statement check = connection_.prepare(std::string(thorough ? "PRAGMA integrity_check(" : "PRAGMA quick_check(") +
                                          std::to_string(std::max(1, limit)) + ")");
    while (check.step()) {
        std::string line = check.get<std::string>(0);
        if (line != "ok") problems.push_back(std::move(line));
    }
    if (thorough) {
        Statement foreign_keys = connection_.prepare("PRAGMA foreign_key_check");
        while (foreign_keys.step() && static_cast<int>(problems.size()) < limit)
            problems.push_back("dangling reference in table " + foreign_keys.get<std::string>(0) + " (row " +
                               std::to_string(foreign_keys.get<int64_t>(1)) + ") to " +
                               foreign_keys.get<std::string>(2));
    }
    return problems;
}

void check_database_file(const fs::path& path) {
    std::error_code ec;
    if (!fs::exists(path, ec)) throw std::runtime_error("'" + path.string() + "' does not exist");
    if (!fs::is_regular_file(path, ec))
        throw std::runtime_error("'" + path.string() + "' is not a regular file, so not a campaign database");
    const auto size = fs::file_size(path, ec);
    if (ec) throw std::runtime_error("'" + path.string() + "': " + ec.message());
    if (size == 0)
        throw std::runtime_error("'" + path.string() +
                                 "' is empty (0 bytes), not a campaign database; it is not re-created: restore it "
                                 "from a backup, or move it away and run `silo campaign init` again");
    std::ifstream in(path, std::ios::binary);
    char header[16] = {};
    in.read(header, sizeof header);
    static constexpr char kMagic[16] = {'S', 'Q', 'L', 'i', 't', 'e', ' ', 'f', 'o', 'r', 'm', 'a', 't', ' ', '3', '\0'};
    if (!in || std::memcmp(header, kMagic, sizeof kMagic) != 0)
        throw std::runtime_error("'" + path.string() + "' is not an SQLite database (" + std::to_string(size) +
                                 " bytes of something else), so not a campaign database; it is left as it is");
}

std::vector<std::string> CampaignDb::exportable_tables() {
    std::lock_guard lock(*mutex_);
    Statement query = connection_.prepare(
        "SELECT name FROM sqlite_master WHERE type IN ('table', 'view') "
        "AND name NOT LIKE 'sqlite\\_%' ESCAPE '\\' ORDER BY type, name");
    std::vector<std::string> names;
    while (query.step()) names.push_back(query.get<std::string>(0));
    return names;
}

std::string csv_field(std::string_view text) {
    if (text.find_first_of(",\"\r\n") == std::string_view::npos) return std::string(text);
    std::string quoted = "\"";
    for (char c : text) {
        if (c == '"') quoted += '"';
        quoted += c;
    }
    quoted += '"';
    return quoted;
}

namespace {

// Shortest text that reads back as the same double.
std::string format_real(double value) {
    char text[32];
    const auto [end, ec] = std::to_chars(text, text + sizeof text, value);
    return ec == std::errc() ? std::string(text, end) : std::string("nan");
}

bool is_json_column(std::string_view name) {
    return name == "config" || name == "params" || name == "json";
}

// ordered_json keeps the columns in table order in the exported objects.
nlohmann::ordered_json cell_as_json(const Statement& row, int column) {
    switch (row.column_type(column)) {
        case SQLITE_NULL: return nullptr;
        case SQLITE_INTEGER: return row.get<int64_t>(column);
        case SQLITE_FLOAT: return row.get<double>(column);
        default: {
            const std::string text = row.get<std::string>(column);
            if (is_json_column(row.column_name(column))) {
                auto parsed = nlohmann::ordered_json::parse(text, nullptr, /*throw=*/false);
                if (!parsed.is_discarded()) return parsed;
            }
            return text;
        }
    }
}

std::string cell_as_csv(const Statement& row, int column) {
    switch (row.column_type(column)) {
        case SQLITE_NULL: return "";
        case SQLITE_INTEGER: return std::to_string(row.get<int64_t>(column));
        case SQLITE_FLOAT: return format_real(row.get<double>(column));
        default: return csv_field(row.get<std::string>(column));
    }
}

}  // namespace

void CampaignDb::export_table(std::string_view table, ExportFormat format, std::ostream& out) {
    std::lock_guard lock(*mutex_);
    // A table name cannot be a bound parameter, so it is checked against the schema first and
    // then quoted as an identifier.
    Statement lookup = connection_.prepare(
        "SELECT type FROM sqlite_master WHERE name = ?1 AND type IN ('table', 'view') "
        "AND name NOT LIKE 'sqlite\\_%' ESCAPE '\\'");
    lookup.bind_all(table);
    if (!lookup.step())
        throw std::invalid_argument("no table or view named '" + std::string(table) + "'");
    const bool is_view = lookup.get<std::string>(0) == "view";

    std::string identifier = "\"";
    for (char c : table) identifier += c == '"' ? std::string("\"\"") : std::string(1, c);
    identifier += '"';
    // Tables in insertion order; views carry their own ORDER BY.
    Statement rows = connection_.prepare("SELECT * FROM " + identifier +
                                         (is_view ? "" : " ORDER BY rowid"));
    const int columns = rows.column_count();

    if (format == ExportFormat::csv) {
        for (int c = 0; c < columns; ++c) out << (c ? "," : "") << csv_field(rows.column_name(c));
        out << '\n';
        while (rows.step()) {
            for (int c = 0; c < columns; ++c) out << (c ? "," : "") << cell_as_csv(rows, c);
            out << '\n';
        }
    } else {
        out << '[';
        bool first = true;
        while (rows.step()) {
            auto object = nlohmann::ordered_json::object();
            for (int c = 0; c < columns; ++c) object[rows.column_name(c)] = cell_as_json(rows, c);
            out << (first ? "\n" : ",\n") << object.dump();
            first = false;
        }
        out << (first ? "]\n" : "\n]\n");
    }
}

// ---- Artifacts --------------------------------------------------------------------------------

Artifact describe_artifact(std::string kind, const fs::path& campaign_dir,
                           const fs::path& relative_path) {
    const fs::path file = campaign_dir / relative_path;
    Artifact artifact;
    artifact.kind = std::move(kind);
    artifact.path = relative_path.generic_string();
    artifact.size_bytes = static_cast<int64_t>(fs::file_size(file));
    artifact.sha256 = sha256_file_hex(file);
    return artifact;
}

}  // namespace silo::db
