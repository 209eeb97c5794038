// What an unfinished task's run directory can continue from, told before a child is started
// and by `campaign status`. `silo simulate --resume` starts afresh whenever it finds no
// checkpoint state (checkpoints/ckpt_*.ckpt) and refuses a damaged one; the campaign layer
// looks first, so that neither happens silently: a run whose state is gone is archived and
// started afresh with an event saying why, and a damaged newest checkpoint is moved aside so
// that the run continues from the older one kept beside it.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace silo::campaign {

struct ResumeState {
    enum class Kind {
        fresh,        // nothing there yet: the run starts at t = 0 as planned
        finished,     // result.json: nothing to resume
        resumable,    // a checkpoint that reads: the run continues from `step`
        missing,      // run files (run.h5, ckpt_*.h5 copies, progress.json) but no checkpoint state
        unreadable,   // checkpoints, none of which reads
    };
    Kind kind = Kind::fresh;
    std::int64_t step = 0;  // resumable: the step of the newest checkpoint that reads
    // Checkpoints newer than the one it resumes from (or all of them, unreadable) that do not
    // read, newest first, each with the reader's reason.
    struct Damaged {
        std::filesystem::path file;
        std::string reason;
    };
    std::vector<Damaged> damaged;

    // For people: "" when it resumes or starts as planned, else what will happen and why
    // ("checkpoint missing: starts afresh").
    std::string note() const;
};

// Reads every checkpoint it needs to (newest first, until one reads). Never throws for what it
// finds in the directory.
ResumeState resume_state(const std::filesystem::path& run_dir);

// Moves the damaged checkpoints of a resumable state (and their run-file copies) out of
// `run_dir` into `task_dir`/damaged-checkpoints-K; returns that directory.
std::filesystem::path set_damaged_checkpoints_aside(const std::filesystem::path& task_dir,
                                                    const ResumeState& state);

// What a runner does with a task's run directory before its child starts, the local runner
// (Runner::prepare_resumes) and the Slurm worker alike: a run whose checkpoint state is gone or
// unreadable is archived as `task_dir`/unresumable-K (it then starts afresh), a damaged newest
// checkpoint is set aside (the run continues from the older one). The caller holds the task's
// lock. `event` ("resume_failed", "resume_fallback") and `note` (for people) say what was done;
// both are empty when the run resumes or starts as planned.
struct ResumePreparation {
    std::string event, note;
};
ResumePreparation prepare_resume(const std::filesystem::path& task_dir);

}  // namespace silo::campaign
