// Checks on a whole, short rotating discharge (rods L/d = 3.3 through a 4 cm orifice of an 8 cm
// silo, bottom at 1 Hz): two backends give the same bits, and a run halted and resumed from its
// checkpoints gives the bits of an uninterrupted one. Both drive the real run driver or the
// Backend interface; nothing here steps particles itself.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "engine/core/backend.hpp"
#include "engine/core/config.hpp"
#include "validation/check_row.hpp"

namespace silo::validation {

struct ShortDischarge {
    RunConfig config;  // the discharge (its initial_state: the pre-settled pile in work_dir)
    SimState start;    // its first state: orifice open, bottom rotating
};

// The fill gas of `count` rods dropped (with e_n = 0.3, to come nearly to rest quickly) for
// `settle_seconds` on one CPU thread (always the CPU, so that every backend starts from the same
// bits), written to work_dir/pile.ckpt, and a discharge from it lasting `seconds`: contacts of
// every kind (pairs, side wall, rotating bottom, rim), exits at once.
ShortDischarge make_short_discharge(const std::string& work_dir, int count = 150,
                                    double settle_seconds = 0.45, double seconds = 0.05);

// A deliberate fault in a state (tests: prove that a comparison can fail).
using StateTamper = std::function<void(SimState&)>;

// Advances `start` on both backends in `chunks` chunks of `steps` and compares the states after
// each chunk bit for bit (the particle fields; with `lists`, the neighbour lists too: the same
// backend kind only). `tamper_b` alters b's start.
Rows backends_agree(const std::string& label, Backend& a, Backend& b, const SimState& start,
                    int chunks, std::int64_t steps, bool lists, const StateTamper& tamper_b = {});

using BackendFactory = std::function<std::unique_ptr<Backend>()>;

// The discharge uninterrupted, and the same halted after `halt` steps (checkpoints every
// `every` steps), resumed and halted again, the newest checkpoint deleted (as if killed after
// writing more of run.h5 than the checkpoint covers), resumed to its end: final states, exit
// logs, time series and snapshots must be the same bits. Run directories go to work_dir.
// `tamper_checkpoint` alters the checkpoint the last session resumes from.
Rows resume_equals_uninterrupted(const BackendFactory& make_backend, const RunConfig& config,
                                 const std::string& work_dir, std::int64_t halt, std::int64_t every,
                                 const StateTamper& tamper_checkpoint = {});

}  // namespace silo::validation
