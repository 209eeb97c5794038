// Checkpoints: the complete state of a run (particles, neighbour lists with every tangential
// history, wall histories, counters) plus the driver's own progress, in one binary file written
// atomically (temporary file, fsync, rename). Resuming from one continues bit for bit.
#pragma once

#include <cstdint>
#include <string>

#include "engine/core/sim_state.hpp"
#include "engine/io/run_file.hpp"

namespace silo {

// What the run driver must remember besides the physical state.
struct DriverProgress {
    std::int64_t exits_logged = 0;       // exits already appended to run.h5
    std::int64_t next_snapshot = 0;      // index of the next snapshot to write
    std::int64_t last_exit_step = -1;    // step of the most recent exit (clog detection)
    bool fill_energy_risen = false;      // the settling gas has started moving
    double wall_seconds = 0.0;           // wall time spent before this checkpoint
    RunFileExtent file_extent;           // what run.h5 held at this checkpoint
};

// analysis_state: the in-run analyses' state (analysis/in_run_analysis.hpp), opaque here; empty
// when the run has none, and then the file is of the version that knew no such state.
void write_checkpoint(const std::string& path, const SimState& s, const DriverProgress& d,
                      const std::string& config_json, const std::string& analysis_state = {});
// Throws std::runtime_error naming the file if it is truncated, corrupt or of another version.
void read_checkpoint(const std::string& path, SimState& s, DriverProgress& d,
                     std::string& config_json);
// The same with the in-run analyses' state (empty when the checkpoint holds none).
void read_checkpoint(const std::string& path, SimState& s, DriverProgress& d,
                     std::string& config_json, std::string& analysis_state);
// The state alone (tools and tests that need neither the driver's progress nor the config).
SimState read_checkpoint_state(const std::string& path);

}  // namespace silo
