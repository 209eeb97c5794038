// How much memory a run will need, estimated before anything is allocated, and how much the
// machine has: a run that cannot fit is refused with both numbers instead of being killed by
// the OOM killer after it has exhausted the machine (and ignored SIGTERM meanwhile).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "engine/core/config.hpp"

namespace silo {

// Host bytes of a batch of runs at its peak (state, neighbour lists with their histories,
// contact results, output buffers), from the particle counts. Measured, with a margin:
// docs/security.md says how.
std::uint64_t estimate_run_bytes(const std::vector<RunConfig>& runs);

// MemAvailable of /proc/meminfo (what can be allocated without swapping), nullopt if unknown.
std::optional<std::uint64_t> available_memory_bytes();

// "1.2 GiB", "350 MiB".
std::string format_bytes(std::uint64_t bytes);

}  // namespace silo
