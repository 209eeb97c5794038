// What the database records for a finished run: read from its run directory (result.json,
// run.h5) and measured (flow rate over the stationary window, orifice averages and the a_eff
// profile), plus the run's files as artifacts. Reads only: a run can be analysed again and
// gives the same numbers (after a runner died between the end of a run and its record).
#pragma once

#include <filesystem>

#include <nlohmann/json.hpp>

#include "analysis/flow_rate.hpp"
#include "db/campaign_db.hpp"
#include "engine/io/run_file.hpp"

namespace silo::campaign {

// The flow-rate analysis's input for a finished discharge: the exits of its run.h5, where and how
// it ended (result.json) and its starting mass (the task's particle count).
analysis::DischargeLog discharge_log(const db::Task& task, const RunFileReader& reader,
                                     const nlohmann::json& result_json);

// Throws std::runtime_error when the run's files are missing or unreadable.
db::TaskOutput analyse_finished_run(const db::Task& task, const std::filesystem::path& campaign_dir,
                                    const nlohmann::json& result_json);

}  // namespace silo::campaign
