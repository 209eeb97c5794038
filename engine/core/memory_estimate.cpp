#include "engine/core/memory_estimate.hpp"

#include <cstdio>
#include <fstream>
#include <sstream>

namespace silo {
namespace {

// Peak resident bytes per particle and per run. Measured: a rod gas of 5000 and 40000 particles
// (`silo simulate`, 1500 steps, snapshots every 500) peaked at 57 and 274 MiB, 6.3 KiB per
// particle; a packing holds more neighbours per particle than a gas (the lists double their
// slots when full), so twice that is allowed for.
constexpr std::uint64_t kBytesPerParticle = 12 << 10;
constexpr std::uint64_t kBytesPerRun = 64ull << 20;  // the process, HDF5 and OpenMP buffers

}  // namespace

std::uint64_t estimate_run_bytes(const std::vector<RunConfig>& runs) {
    std::uint64_t bytes = 0;
    for (const RunConfig& config : runs)
        bytes += kBytesPerRun + kBytesPerParticle * static_cast<std::uint64_t>(config.particles.count);
    return bytes;
}

std::optional<std::uint64_t> available_memory_bytes() {
    std::ifstream in("/proc/meminfo");
    std::string line;
    while (std::getline(in, line)) {
        if (line.rfind("MemAvailable:", 0) != 0) continue;
        std::istringstream fields(line.substr(13));
        std::uint64_t kib = 0;
        if (fields >> kib) return kib * 1024;
    }
    return std::nullopt;
}

std::string format_bytes(std::uint64_t bytes) {
    const char* units[] = {"B", "KiB", "MiB", "GiB", "TiB", "PiB"};
    double value = static_cast<double>(bytes);
    int unit = 0;
    while (value >= 1024 && unit < 5) {
        value /= 1024;
        ++unit;
    }
    char text[32];
    std::snprintf(text, sizeof text, unit == 0 ? "%.0f %s" : "%.1f %s", value, units[unit]);
    return text;
}

}  // namespace silo
