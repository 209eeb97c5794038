// Reading a campaign back: counts, tasks, results and what belongs to them; the row readers of
// campaign_db_rows.hpp; describing an artifact file.
#include <utility>

#include "db/campaign_db.hpp"
#include "db/campaign_db_rows.hpp"
#include "db/sha256.hpp"

namespace silo::db {

namespace fs = std::filesystem;
using nlohmann::json;

namespace rows {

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

}  // namespace rows

using namespace rows;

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
