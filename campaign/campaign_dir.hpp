// `silo campaign init`, `status` and `retry`: creating or updating a campaign directory from a
// campaign file, and reporting on it.
#pragma once

#include <filesystem>
#include <iosfwd>
#include <string>

namespace silo::campaign {

struct InitReport {
    std::string name;
    int fills = 0, discharges = 0;  // in the file
    int added = 0;                  // new in the database
    int already_done = 0;           // of the file's tasks
    int not_in_file = 0;            // tasks in the database that the file no longer makes
    int pruned = 0;                 // of those, never started and removed (init with prune)
    bool created = false;           // the directory is new
};

// Validates the whole file first (CampaignError: nothing is created or changed), then creates
// the directory and database if needed and adds the tasks that are new. Re-running it after
// adding values to the matrix adds only the new tasks; finished ones are kept.
// With `prune`, the tasks of the database that the file no longer makes and that never started
// are removed (a finished, running or failed task is always kept).
InitReport init_campaign(const std::filesystem::path& campaign_file, const std::filesystem::path& dir,
                         bool prune = false);

// Counts by kind and state, the running tasks (worker, heartbeat, progress) and the failed
// ones with their reasons. Throws std::runtime_error if `dir` holds no campaign.
void print_status(const std::filesystem::path& dir, std::ostream& out);

// Failed tasks back to pending with their attempts reset. Returns how many.
int retry_failed_tasks(const std::filesystem::path& dir);

// Moves a task's run directory aside (PREFIX-1, PREFIX-2, ...), so that the next attempt starts
// afresh and the old one can still be looked at. Nothing to do without a run directory.
void archive_run(const std::filesystem::path& task_dir, const std::string& prefix);

// Throws std::runtime_error naming the directory and the way out if it holds no campaign.db.
void require_campaign_dir(const std::filesystem::path& dir);

// Throws std::runtime_error naming `path` (a campaign's database, opened read-only because it
// cannot be written, or the directory a new one would go in) and what `command` would write
// there, before a command that writes starts: SQLite's own "attempt to write a readonly
// database" names neither the file nor the way out. `read_only`: whether it cannot be written;
// for a database the message says which commands still read it.
void require_writable(bool read_only, const std::filesystem::path& path, const std::string& command,
                      const std::string& what_it_writes);

}  // namespace silo::campaign
