// The Slurm worker's notes for a task's history: what it did with the task's run directory before
// its child started (a run without a readable checkpoint archived as unresumable-K, a damaged
// newest checkpoint set aside; resume_state.hpp). The local runner writes these as events of the
// database; a compute node never opens it (docs/slurm.md), so the worker writes them into the
// task directory (slurm_notes.json) and `campaign sync` moves them into the events. Read back
// there as input (docs/security.md, "What comes back from disk"): a plain file (no link, no
// FIFO) of at most kMaxNotesFileBytes, strict JSON of the worker's shape, at most kMaxNotes
// notes of known kinds, the text with its control characters (ESC of ANSI sequences included)
// removed and cut to kMaxNoteLength. Internal to campaign/.
#pragma once

#include <cstddef>
#include <filesystem>
#include <iosfwd>
#include <string>
#include <vector>

#include "db/campaign_db.hpp"

namespace silo::campaign::slurm {

inline constexpr std::size_t kMaxNotesFileBytes = 64u << 10;
inline constexpr std::size_t kMaxNotes = 100;
inline constexpr std::size_t kMaxNoteLength = 1000;

struct WorkerNote {
    std::string kind;  // the event's kind: resume_failed, resume_fallback
    std::string message;
};

// Adds a note of `worker` to the task directory's notes, written atomically (sync reads either the
// old file or the new one). A notes file that cannot be read is replaced.
void add_worker_note(const std::filesystem::path& task_dir, const std::string& worker, const WorkerNote& note);

// The task's notes as events, or std::invalid_argument saying what is wrong with the file.
std::vector<db::Event> read_worker_notes(const std::filesystem::path& file, const std::string& task_id);

// Moves the task's notes into the database's events, each once (CampaignDb::import_events), and
// removes the file; a file that is refused is removed too, with a line on `out` and an event
// saying why. The file is first renamed to a name of sync's own, so that a worker that writes
// notes meanwhile loses none (its file is read at the next sync).
void import_worker_notes(db::CampaignDb& db, const std::filesystem::path& task_dir, const std::string& task_id,
                         std::ostream& out);

}  // namespace silo::campaign::slurm
