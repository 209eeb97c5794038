// Where a campaign keeps its files. One directory holds everything (docs/campaign.md):
//   DIR/campaign.db            the database (tasks, states, results, events)
//   DIR/campaign.json          the campaign file as given to the last `init`
//   DIR/tasks/<id>/task.json   the run config handed to `silo simulate`
//   DIR/tasks/<id>/simulate.log  stdout and stderr of every attempt, appended
//   DIR/tasks/<id>/lock        held (flock) by the running `silo simulate`
//   DIR/tasks/<id>/run/        the run directory (engine/run/run_driver.hpp)
//   DIR/tasks/<id>/failed-N/   the run directory of failed attempt N, kept for inspection
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>

#include "engine/core/names.hpp"

namespace silo::campaign {

namespace layout {

inline constexpr const char* kRunDirName = "run";

inline std::filesystem::path database(const std::filesystem::path& dir) { return dir / "campaign.db"; }
inline std::filesystem::path campaign_copy(const std::filesystem::path& dir) { return dir / "campaign.json"; }

// A task id read back from the database (or a manifest, a pack) is input like any other: it
// becomes a path only if it is a name (engine/core/names.hpp), so that an id such as "../../X"
// can never make a command write outside the campaign (docs/security.md).
struct UnsafeTaskId : std::runtime_error {
    using std::runtime_error::runtime_error;
};
inline std::optional<std::string> task_id_problem(const std::string& id) {
    return name_problem(id, NameRule::component);
}
inline const std::string& checked_task_id(const std::string& id) {
    if (auto why = task_id_problem(id))
        throw UnsafeTaskId("task id '" + printable(id, 80) + "' is not a task id (" + *why +
                           "): refused as a path (silo never writes such an id: the file was altered)");
    return id;
}

// Relative to the campaign directory: what the database stores as a task's run_dir.
inline std::string task_dir_relative(const std::string& id) { return "tasks/" + checked_task_id(id); }
inline std::filesystem::path task_dir(const std::filesystem::path& dir, const std::string& id) {
    return dir / task_dir_relative(id);
}
inline std::filesystem::path task_config(const std::filesystem::path& task_dir) { return task_dir / "task.json"; }
inline std::filesystem::path task_log(const std::filesystem::path& task_dir) { return task_dir / "simulate.log"; }
inline std::filesystem::path task_lock(const std::filesystem::path& task_dir) { return task_dir / "lock"; }
inline std::filesystem::path run_dir(const std::filesystem::path& task_dir) { return task_dir / "run"; }

// `silo simulate` children run in DIR/tasks, given "<id>/task.json --out <id>/run" (one run) or a
// batch of such pairs: the same task resolves its paths to the same text alone, in any batch, on
// Slurm or locally, so its checkpoints resume anywhere.
inline std::filesystem::path tasks_root(const std::filesystem::path& dir) { return dir / "tasks"; }
inline std::string config_from_tasks_root(const std::string& id) { return checked_task_id(id) + "/task.json"; }
inline std::string run_dir_from_tasks_root(const std::string& id) { return checked_task_id(id) + "/" + kRunDirName; }

// A batch of runs in one `silo simulate` process: DIR/batches/<name>.json (its --batch file, paths
// relative to DIR/tasks) and <name>.log (the process's output).
inline std::filesystem::path batches(const std::filesystem::path& dir) { return dir / "batches"; }

// A discharge starts from its fill's final state. The path is relative to the discharge's task
// directory (where its task.json is), so a campaign directory can be moved, even mid-run:
// the engine refuses to resume a checkpoint whose config differs, absolute paths included.
inline std::string fill_state_from_task_dir(const std::string& fill_id) {
    return "../" + checked_task_id(fill_id) + "/run/final_state.ckpt";
}

}  // namespace layout

}  // namespace silo::campaign
