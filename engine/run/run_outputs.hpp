// What the run driver (batch_driver.hpp) writes into a run directory besides the time loop's
// own records: the run file's columns, the checkpoints with their copies of run.h5, the in-run
// analyses' files, and the in-run analysis options a config asks for. Internal to engine/run.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "analysis/in_run_analysis.hpp"
#include "engine/core/config.hpp"
#include "engine/core/sim_state.hpp"
#include "engine/io/checkpoint.hpp"
#include "engine/io/run_file.hpp"

namespace silo {

// The time series' columns of run.h5.
const std::vector<std::string>& time_series_columns();

// A run's checkpoints/ directory: its checkpoints, their copies of run.h5, and the in-run
// analysis's closed field sums (analysis/closed_field_sums.hpp).
inline std::filesystem::path checkpoint_dir(const std::filesystem::path& run_dir) { return run_dir / "checkpoints"; }

// The newest checkpoint in a run's checkpoints/ directory, if any.
std::optional<std::filesystem::path> newest_checkpoint(const std::filesystem::path& dir);

// checkpoints/ckpt_<step>.ckpt of a single run at its own step, with a copy of its (flushed)
// run.h5; the two newest are kept.
void write_run_checkpoint(const std::filesystem::path& run_dir, const SimState& state, const DriverProgress& progress,
                          const std::string& config_text, const std::string& analysis_state);

// analysis.h5, and the field maps (cg_fields.h5 + .xdmf, where the reports look) if any.
void write_analysis_outputs(const std::filesystem::path& run_dir, const analysis::InRunAnalysis& analysis);

ParticleAttributes attributes_of(const ShapeProperties& sp);

analysis::InRunOptions in_run_options(const RunConfig& c, const ShapeProperties& sp);

}  // namespace silo
