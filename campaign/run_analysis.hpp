// What the database records for a finished run: read from its run directory (result.json,
// run.h5) and measured (flow rate over the stationary window, orifice averages and the a_eff
// profile), plus the run's files as artifacts. Reads only: a run can be analysed again and
// gives the same numbers (after a runner died between the end of a run and its record).
#pragma once

#include <filesystem>

#include <nlohmann/json.hpp>

#include "db/campaign_db.hpp"

namespace silo::campaign {

// Throws std::runtime_error when the run's files are missing or unreadable.
db::TaskOutput analyse_finished_run(const db::Task& task, const std::filesystem::path& campaign_dir,
                                    const nlohmann::json& result_json);

}  // namespace silo::campaign
