// Where one run's chunks of steps end, counted in the run's own steps: at every multiple of its
// sample, snapshot and precision-check intervals, and at its max_time. A run of a batch does its
// per-chunk work (a time-series row, exits, checks, stop conditions) only at its own ends, and a
// batch advances to the nearest end of any of its runs; so a run at another step than its batch
// mates (one that joined a running batch, or was paused elsewhere) records at the same steps as
// it would alone. How many steps a backend advances at once never changes a result.
#pragma once

#include <algorithm>
#include <cstdint>

namespace silo {

struct RunChunkEnds {
    std::int64_t sample = 1;     // steps between samples (at least 1)
    std::int64_t snapshot = 0;   // steps between snapshots (0: none)
    std::int64_t precision = 0;  // steps between precision checks (0: none)
    std::int64_t last = 0;       // max_time in steps: the run ends there at the latest

    // The first end after own step s.
    std::int64_t next_after(std::int64_t s) const {
        std::int64_t end = next_multiple(s, sample);
        if (snapshot > 0) end = std::min(end, next_multiple(s, snapshot));
        if (precision > 0) end = std::min(end, next_multiple(s, precision));
        if (s < last) end = std::min(end, last);
        return end;
    }

    // Whether own step s is an end.
    bool at(std::int64_t s) const {
        return s % sample == 0 || (snapshot > 0 && s % snapshot == 0) || (precision > 0 && s % precision == 0) ||
               s >= last;
    }

private:
    static std::int64_t next_multiple(std::int64_t s, std::int64_t every) {
        // Own steps are never negative (a run counts from its start).
        return (s / every + 1) * every;
    }
};

}  // namespace silo
