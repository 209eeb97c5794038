// `silo selftest`: every check of validation/ on one backend, grouped, as one table. The gtest
// suite runs the same check functions with the same arguments (the angle lists, step counts and
// discharge sizes live in the check headers and here), so the command checks what CI checks.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "validation/check_row.hpp"

namespace silo::validation {

struct SelftestOptions {
    std::string backend = "cpu";  // cpu | cuda
    int device = 0;               // CUDA device index
    std::string work_dir;         // for the discharge runs (a fresh, empty directory)
};

struct SelftestGroup {
    std::string name;
    Rows rows;
    double seconds = 0.0;  // wall time of the group
};

// The sizes of the short discharge checks.
struct DischargePlan {
    int count = 150;               // rods
    double settle_seconds = 0.45;  // dropped before the orifice opens
    double seconds = 0.05;         // of discharge (dt 1e-5 s: 5000 steps)
    int chunks = 5;                // backend comparison: compared after each chunk of
    std::int64_t chunk_steps = 1000;
    // One against two threads: fewer chunks, since two threads on a loaded machine (ctest -j)
    // wait for each other at every step.
    int thread_chunks = 3;
    std::int64_t halt = 1500;      // resume: halted twice after this many steps,
    std::int64_t every = 500;      // checkpointing every this many
};

// Throws std::runtime_error when the backend cannot be made (no CUDA device: the reason).
// `on_group` is called as each group finishes (progress).
std::vector<SelftestGroup> run_selftest(const SelftestOptions& options,
                                        const std::function<void(const SelftestGroup&)>& on_group = {});

}  // namespace silo::validation
