// What the Slurm files share (slurm_submit.cpp, slurm_worker.cpp, slurm_sync.cpp): running the
// Slurm commands, the JSON records of tasks and their results that the worker hands to sync
// through the task directories, and jobs.json, the campaign's list of submitted arrays.
// Internal to campaign/: other modules use campaign/slurm.hpp.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "db/campaign_db.hpp"
#include "process/child_process.hpp"

namespace silo::campaign::slurm {

// Results of the elements, and the files submit and sync keep, are written durably.
void write_atomically(const std::filesystem::path& path, const std::string& text);

// ---- Running programs (argv arrays, no shell) -------------------------------------------------

// A Slurm command's output; `err` says why where it did not start.
struct Captured : ChildOutputText {
    bool started = false;
    bool ok() const;
};

Captured run_program(const std::vector<std::string>& argv);

std::string trim(std::string s);

// ---- Tasks and their results as JSON (manifests, slurm_result.json) ---------------------------

nlohmann::json task_to_json(const db::Task& t);
db::Task task_from_json(const nlohmann::json& j);
nlohmann::json output_to_json(const db::TaskOutput& o);
db::TaskOutput output_from_json(const nlohmann::json& j);

// ---- jobs.json --------------------------------------------------------------------------------
// {"submissions": [{"array": N, "job_id": "123", "kind": "fill", "script": ..., "manifest": ...,
//   "dependency": "afterany:122" | null, "submitted_at": ...,
//   "elements": {"0": {"task": id, "state": "submitted" | "done" | "failed" | "lost"}, ...}}]}

nlohmann::json load_jobs(const std::filesystem::path& dir);
void save_jobs(const std::filesystem::path& dir, const nlohmann::json& jobs);

// Tasks of elements not yet resolved by a sync: they may still run.
std::map<std::string, std::string> tasks_in_flight(const nlohmann::json& jobs);

// jobs.json keys a task of an element "INDEX", or "INDEX/K" in a batched element: Slurm's index.
std::string array_index_of(const std::string& key);

// The number of the next array's script and manifest (the first one not on disk).
int next_array_number(const std::filesystem::path& dir);

}  // namespace silo::campaign::slurm
