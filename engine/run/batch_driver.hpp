// The time loop behind run_protocol and run_batch (run_driver.hpp): one or more runs advanced
// together on one backend, each with its own directory, outputs, stop rules and checkpoints.
// Its parts by role, each in its own source:
//   run_driver.cpp      the loop: advance to the nearest chunk end, record, end, rebatch, halt
//   batch_members.cpp   runs entering and leaving the batch state (start, join, rebatch)
//   run_records.cpp     what a chunk end records: time series, exits, snapshots, in-run analysis
//   run_stop_rules.cpp  when a run ends and how far it has come (progress.json, ETA)
//   run_persistence.cpp loading or creating a run, its checkpoints, its final state and result
// Internal to engine/run.
#pragma once

#include <chrono>
#include <cmath>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <future>
#include <optional>
#include <string>
#include <vector>

#include "analysis/in_run_analysis.hpp"
#include "engine/core/backend.hpp"
#include "engine/core/config.hpp"
#include "engine/io/checkpoint.hpp"
#include "engine/io/run_file.hpp"
#include "engine/run/precision_stop.hpp"
#include "engine/run/run_chunk_ends.hpp"
#include "engine/run/run_driver.hpp"

namespace silo::run_driver_internal {

// One run of a batch: its config, directory, run file and progress.
struct RunSlot {
    RunConfig cfg;
    RunParams params;  // derived once from cfg (mass, radius, contact constants)
    std::filesystem::path dir;
    std::string config_text;
    std::optional<RunFileWriter> file;
    DriverProgress progress;
    Diagnostics last;
    bool done = false;
    RunSummary summary;
    int first = 0, count = 0;         // its particles in the batch state
    int batch_run = -1;               // its run in the uploaded state (-1: not in it)
    std::int64_t offset = 0;          // the batch's step at the run's own step 0
    RunChunkEnds ends;                // where its chunks end, in its own steps
    std::int64_t last_end = 0;        // its own step at its last chunk end (or its start)
    std::int64_t session_start = 0;   // its own step when this process took it up
    double wall_start = 0.0;          // this process's wall seconds when it took it up
    std::int64_t analysis_steps = 0;  // steps between in-run analysis instants (0: none)
    std::optional<analysis::InRunAnalysis> analysis;
    ParticleAttributes particle{};  // of its state (what run.h5 records)
    std::chrono::steady_clock::time_point last_progress_write{};
    PrecisionEstimate precision;  // the last check of discharge.precision (none yet: not measured)
};

// A run that ends at this chunk end: its slot, status and stop reason.
struct RunEnding {
    std::size_t slot;
    std::string status;
    std::string reason;
};

class Driver {
public:
    Driver(const std::vector<RunConfig>& configs, const std::vector<std::string>& dirs, Backend& b,
           const RunOptions& o);

    std::vector<RunSummary> run();

private:
    // ---- The loop (run_driver.cpp) ------------------------------------------------------------

    // Advances the batch to the nearest chunk end of any of its runs; the runs whose own chunk
    // ends there (the others are between two of theirs).
    std::vector<std::size_t> advance_to_next_end();
    // The chunk end's records of the runs `at_end`: samples, new exits, precision checks.
    void record_chunk_end(const std::vector<std::size_t>& at_end);
    // Their snapshots and in-run analysis instants that fall here.
    void write_due_outputs(const std::vector<std::size_t>& at_end);
    // Those of them that fail or meet a stop rule here, after reporting each one's progress.
    std::vector<RunEnding> endings_at(const std::vector<std::size_t>& at_end);
    // Writes out the ending runs and takes in offered ones; true when the batch changed.
    bool change_members(const std::vector<RunEnding>& ending, bool stop_asked);
    // The periodic checkpoint, or the last one of a halt; true when the runs halt here.
    bool checkpoint_or_halt(bool stop_asked);

    bool any_live() const;
    static bool in_batch(const RunSlot& r) { return !r.done && r.batch_run >= 0; }
    std::int64_t own_step(const RunSlot& r) const { return current_step_ - r.offset; }
    std::int64_t max_steps(const RunSlot& r) const { return std::llround(r.cfg.time.max_time / dt_); }
    double elapsed() const;
    // The run's wall seconds so far, over all the processes that advanced it.
    double wall_of(const RunSlot& r, double session_wall) const {
        return r.progress.wall_seconds + session_wall - r.wall_start;
    }

    // ---- Members of the batch (batch_members.cpp) ---------------------------------------------

    RunSlot make_slot(const RunConfig& cfg, const std::string& dir) const;
    // Loads (resume) or creates each run; builds the batch state and uploads it.
    void prepare();
    void make_ready(RunSlot& r, SimState& st, double session_wall);
    void rebatch(const SimState& whole, std::vector<JoinOffer> offers);
    // The offered run set up and appended to slots_, its start state to states; why it cannot
    // join (empty: it joined), and then nothing changed.
    std::string take_in(const JoinOffer& offer, std::vector<SimState>& states, std::vector<std::size_t>& members);
    void install(std::vector<SimState> states, const std::vector<std::size_t>& members);
    // Run r's exit steps (its own steps; -1: still inside), from the batch's.
    std::vector<std::int64_t> own_exit_steps(const RunSlot& r, const std::vector<std::int64_t>& batch_exit_step) const;
    // Run r of the state on the backend as a single run at its own step.
    static SimState single_state(const SimState& whole, const RunSlot& r);

    // ---- Records of a chunk end (run_records.cpp) ---------------------------------------------

    void append_sample(RunSlot& r);
    void check_precision(RunSlot& r, const std::vector<std::int64_t>& own_exit);
    void log_new_exits(RunSlot& r, const std::vector<std::int64_t>& own_exit, const std::vector<Vec3>& vel);
    Snapshot particles_of(const RunSlot& r, const SimState& s, std::int64_t step, std::vector<int>& local) const;
    bool analysis_due_at(const RunSlot& r, std::int64_t own) const {
        return !r.done && r.analysis && own % r.analysis_steps == 0;
    }
    bool analysis_due_now(const RunSlot& r) const { return analysis_due_at(r, own_step(r)); }
    void analyse(const std::vector<std::size_t>& due);
    void add_analysis_jobs(const std::vector<RunSlot*>& runs, const SimState& s,
                           const std::vector<std::int64_t>& exit_step, const std::vector<Vec3>& exit_velocity);
    // Rethrows what the analysis thread threw.
    void wait_for_analysis();
    void write_snapshots(const std::vector<std::size_t>& due);
    void write_snapshot(RunSlot& r, const SimState& s, const std::vector<ContactRecord>& contacts, std::int64_t step);

    // ---- Stop rules and progress (run_stop_rules.cpp) -----------------------------------------

    double settle_threshold(const RunSlot& r) const;
    static double energy_per_particle(const Diagnostics& d);
    // Why run r ends at this chunk end: a failure (empty: none).
    static std::string failure_of(const RunSlot& r);
    // What ends it here by its stop rules (empty: it goes on).
    std::string stop_condition(const RunSlot& r) const;
    static std::string status_of(const std::string& stop);
    Progress progress_of(RunSlot& r, int index, double session_wall);
    // Wall seconds to run r's own stop, from its pace so far (-1: unknown).
    double eta_of(const RunSlot& r, const Progress& p) const;

    // ---- Loading, checkpoints, the end of a run (run_persistence.cpp) -------------------------

    // False when the run is already finished (resume of a batch skips it).
    bool load_or_create(RunSlot& r, SimState& st, bool resume);
    void resume_from(RunSlot& r, SimState& st, const std::filesystem::path& ckpt);
    void create_run(RunSlot& r, SimState& st);
    void checkpoint(double session_wall);
    void finish(RunSlot& r, const SimState& whole, const std::string& status, const std::string& reason,
                double session_wall);
    // The runs still going on, when a halt interrupts them.
    void mark_interrupted(bool stop_asked);

    Backend& backend_;
    const RunOptions& opt_;
    // A deque: a run that joins never moves the others (an analysis being run on a host thread
    // holds on to its run's).
    std::deque<RunSlot> slots_;
    TimeConfig time_;  // what every run of the batch shares
    std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
    std::chrono::steady_clock::time_point last_checkpoint_ = t0_;
    std::int64_t steps_this_session_ = 0;
    double dt_ = 1e-6;
    double checkpoint_wall_interval_ = 600.0;
    std::int64_t current_step_ = 0;
    std::int64_t sample_steps_ = 1, snapshot_steps_ = 0;
    std::future<void> pending_analysis_;  // the instant being analysed beside the stepping
};

}  // namespace silo::run_driver_internal
