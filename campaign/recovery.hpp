// Recovery of tasks whose worker is gone, beyond CampaignDb::requeue_stale (which goes by the
// age of the heartbeat only): on this host a dead worker is known at once from its pid, so a
// runner restarted after kill -9 resumes its tasks immediately instead of waiting out the
// stale limit.
//
// These use the raw connection of the CampaignDb given: give them one that no other thread
// uses. They follow requeue_stale's rules: the task goes back to pending, the lost attempt is
// not counted, the reason is kept in `error` and in the event log.
#pragma once

#include <string>
#include <vector>

#include "db/campaign_db.hpp"

namespace silo::campaign {

// Running tasks whose worker was a process of this host that no longer exists. Returns their ids.
std::vector<std::string> requeue_dead_workers(db::CampaignDb& db);

// Running tasks held by `worker` (a runner stopping cleanly gives its tasks back).
std::vector<std::string> requeue_tasks_of_worker(db::CampaignDb& db, const std::string& worker,
                                                 const std::string& reason);

// One running task held by `worker` (a batch member that must wait for another batch).
bool requeue_task(db::CampaignDb& db, const std::string& task_id, const std::string& worker,
                  const std::string& reason);

// Pending tasks that can still run: not waiting for a fill that failed. Zero means a runner
// that cannot claim anything has nothing left to wait for.
int pending_tasks_that_can_run(db::CampaignDb& db);

}  // namespace silo::campaign
