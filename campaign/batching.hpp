// Which tasks can share one batched `silo simulate --batch` process (engine/run/run_driver.hpp,
// run_batch), and the batch file that runs them. Used by the local runner's workers and by the
// Slurm worker of a batched array element alike.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "db/campaign_db.hpp"

namespace silo::campaign {

// The run settings every member of a batch must share: time step, sampling and snapshot
// intervals, protocol (fill or discharge). Equal signatures: the tasks may share a batch, also
// one that is running (a task joins it when a member has finished). Fills and discharges do not
// mix: it would be exact too, but a discharge waits for its fill, so a batch of fills would only
// take in discharges once they are nearly all done, and a fill's batch is short.
nlohmann::json batch_signature(const db::Task& task);

// Where a task's run would continue from: the step of its newest checkpoint (0: from the
// start), or -1 when it has finished (result.json) and only needs analysing. The runs of one
// batch may continue from different steps: each keeps its own (engine/core/batch.hpp).
std::int64_t resume_step(const std::filesystem::path& campaign_dir, const std::string& id);

// Writes each member's task.json and DIR/batches/<first id>-x<N>.json listing them (paths
// relative to the batch file, which `silo simulate --batch` resolves against the working
// directory DIR/tasks: the same text as a single run's). Returns the batch file's path.
std::filesystem::path write_batch_file(const std::filesystem::path& campaign_dir, const std::vector<db::Task>& members);

}  // namespace silo::campaign
