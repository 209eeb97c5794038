// CampaignDb: opening (with the migrations of schema.cpp), the campaign row, events; the names
// of kinds and states. Tasks and claims: campaign_db_tasks.cpp; reading results:
// campaign_db_queries.cpp; checks and export: campaign_db_export.cpp.
#include "db/campaign_db.hpp"

#include <sqlite3.h>
#include <unistd.h>

#include <stdexcept>
#include <utility>

#include "db/schema.hpp"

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

// ---- Opening ----------------------------------------------------------------------------------

CampaignDb::CampaignDb(fs::path path, Connection connection, CampaignDbOptions options)
    : path_(std::move(path)), connection_(std::move(connection)), options_(std::move(options)) {}

CampaignDb CampaignDb::open(const fs::path& path, CampaignDbOptions options) {
    // A campaign that this user cannot write (a read-only mount, another user's) is still
    // readable: status, export and report only read. Writers then fail naming the read-only file.
    const fs::path parent = path.parent_path().empty() ? fs::path(".") : path.parent_path();
    if (fs::exists(path) && (::access(path.c_str(), W_OK) != 0 || ::access(parent.c_str(), W_OK) != 0))
        options.connection.read_only = true;
    Connection connection = Connection::open(path, options.connection);
    if (options.connection.read_only) {
        if (schema_version(connection) != latest_schema_version())
            throw SqliteError(SQLITE_READONLY,
                              "the database is read-only and at schema version " +
                                  std::to_string(schema_version(connection)) + ", not " +
                                  std::to_string(latest_schema_version()) +
                                  " as this build needs: open it once where it can be written",
                              "PRAGMA user_version");
        return CampaignDb(path, std::move(connection), std::move(options));
    }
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

int CampaignDb::import_events(const std::vector<Event>& events) {
    std::lock_guard lock(*mutex_);
    Transaction transaction(connection_);
    Statement known = connection_.prepare(
        "SELECT 1 FROM events WHERE at = ?1 AND task_id IS ?2 AND worker IS ?3 AND kind = ?4 AND message = ?5");
    Statement insert =
        connection_.prepare("INSERT INTO events (at, task_id, worker, kind, message) VALUES (?1, ?2, ?3, ?4, ?5)");
    int added = 0;
    for (const Event& e : events) {
        const std::string at = to_iso8601(e.at);
        known.reset();
        known.bind_all(at, e.task_id, e.worker, e.kind, e.message);
        if (known.step()) continue;
        insert.reset();
        insert.bind_all(at, e.task_id, e.worker, e.kind, e.message).run();
        ++added;
    }
    before_commit("import_events");
    transaction.commit();
    return added;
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

}  // namespace silo::db
