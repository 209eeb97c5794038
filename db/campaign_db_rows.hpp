// How the CampaignDb sources (campaign_db.cpp, campaign_db_tasks.cpp, campaign_db_queries.cpp)
// read a task or a result row. Internal to db/: other modules use db/campaign_db.hpp.
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include "db/campaign_db.hpp"
#include "db/sqlite.hpp"

namespace silo::db::rows {

// Column lists shared by every query that reads a task or a result, so the readers below and
// the SELECTs cannot drift apart. Constant text only: values are always bound.
inline constexpr std::string_view kTaskColumns =
    "t.id, t.kind, t.params, t.shape, t.aspect_ratio, t.orifice_mm, t.rotation_hz, t.seed, "
    "t.depends_on, t.max_attempts, t.run_dir, t.state, t.attempts, t.created_at, t.started_at, "
    "t.finished_at, t.heartbeat_at, t.worker, t.error";
inline constexpr int kTaskColumnCount = 19;

inline constexpr std::string_view kResultColumns =
    "r.q_kg_s, r.q_err_kg_s, r.q_particles_s, r.window_begin, r.window_end, r.excluded_time, "
    "r.clog_count, r.flowing_fraction, r.exits, r.classification, r.wall_time_s, "
    "r.particle_steps_per_s, r.json";


std::optional<TimePoint> optional_time(const Statement& row, int column);
Task read_task(const Statement& row);
ResultRecord read_result(const Statement& row, int first);
std::string select_tasks(std::string_view where);

}  // namespace silo::db::rows
