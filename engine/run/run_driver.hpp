// Runs one protocol (fill or discharge) to its end on a backend: the time loop in chunks,
// outputs (run.h5, run.xdmf, progress.json, result.json), checkpoints, stop conditions and
// failure detection. The run directory:
//   config.json        the resolved config (every default written out)
//   run.h5 / run.xdmf  exits, time series, snapshots
//   checkpoints/       the two newest checkpoints
//   final_state.ckpt   the state at the end (a fill's is the start of its discharges)
//   progress.json      live progress, rewritten every few seconds
//   result.json        written last: status, exits, wall time, speed
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "engine/core/backend.hpp"
#include "engine/core/config.hpp"

namespace silo {

struct Progress {
    int run_index;  // position in the batch (0 for a single run)
    double simulated_time;
    double max_time;
    std::int64_t exits;
    std::int64_t remaining;
    double flow_rate_kg_s;  // exits so far over elapsed time
    double kinetic_energy;
    double wall_seconds;
    double eta_seconds;  // wall seconds to the end, -1 if unknown
};

// A run offered to a running batch (run_batch): it joins at the end of the current chunk of steps
// if it can (its time settings are the batch's, its start state loads), or is refused with the
// reason. `answer` is called once either way, after the run was set up or refused.
struct JoinOffer {
    RunConfig config;
    std::string out_dir;
    std::function<void(bool joined, const std::string& why_not)> answer;
};

struct RunOptions {
    std::string out_dir;
    bool resume = false;
    std::function<void(const Progress&)> on_progress;  // called every sample chunk
    // For tests of resume: checkpoint every so many steps, and stop (as if killed) after so
    // many steps, leaving no result.json. 0 = off.
    std::int64_t checkpoint_every_steps = 0;
    std::int64_t halt_after_steps = 0;
    // Set (by a SIGTERM / SIGINT handler, say) to stop cleanly: the runs are checkpointed at the
    // end of the current chunk and end "interrupted", to be resumed later (Slurm's time limit,
    // the campaign runner stopping, a device session ending).
    const std::atomic<bool>* stop_request = nullptr;
    std::string backend_label = "cpu";
    int threads = 0;
    // The in-run analysis of an instant on a host thread of its own while the next chunk of steps
    // runs, instead of before it. Unset: on unless the backend is the CPU's (whose threads are all
    // stepping; a GPU's host thread only waits). The outputs are the same either way.
    std::optional<bool> overlap_analysis;
    // Asked at each end of a chunk of steps of a batch, with the number of runs going on (those
    // that ended at this end have left), for runs to join it (none: an empty list). A joining
    // run starts or resumes (from its checkpoint) at its own step while the others go on; it
    // gives the same bits as alone. Asked also when the last run has ended: the batch ends only
    // if none comes.
    std::function<std::vector<JoinOffer>(int running)> join_offers;
};

struct RunSummary {
    std::string status;       // completed | clogged | failed | interrupted
    std::string stop_reason;  // what ended it
    std::int64_t exits = 0;
    std::int64_t remaining = 0;
    double simulated_time = 0.0;
    std::int64_t steps = 0;
    double wall_seconds = 0.0;
    double particle_steps_per_second = 0.0;
    double column_height = 0.0;     // fill
    double packing_fraction = 0.0;  // fill
    nlohmann::json to_json() const;
};

// Throws std::runtime_error for problems with the run directory (exists, unfinished without
// --resume); physics failures end as status "failed" with the reason.
RunSummary run_protocol(const RunConfig& config, Backend& backend, const RunOptions& options);

// A batched ensemble: several independent runs advanced together on one backend (one GPU), each
// with its own directory, outputs, stop conditions and checkpoints. The runs must share dt,
// sample_interval and snapshot_interval; they may be at different steps of their own (paused
// runs resumed together). A run that stops is written out and its particles are dropped from the
// batch while the others go on; runs offered by options.join_offers join it. options.out_dir is
// ignored: out_dirs[k] is run k's directory. With resume, runs already finished are skipped
// (their summary is read). The summaries: one per run, those of the runs that joined last.
std::vector<RunSummary> run_batch(const std::vector<RunConfig>& configs,
                                  const std::vector<std::string>& out_dirs, Backend& backend,
                                  const RunOptions& options);

}  // namespace silo
