// One live status line on stderr (rewritten in place on a terminal, appended otherwise).
#pragma once

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <string>

#include "campaign/format.hpp"
#include "engine/run/run_driver.hpp"

namespace silo::cli {

using campaign::format_duration;  // one format of durations for every display

class ProgressLine {
public:
    ProgressLine(std::string name, bool enabled)
        : name_(std::move(name)), enabled_(enabled), tty_(isatty(2)) {}

    void update(const Progress& progress) {
        if (!enabled_) return;
        const auto now = std::chrono::steady_clock::now();
        if (printed_ && now - last_ < std::chrono::seconds(tty_ ? 1 : 10)) return;
        last_ = now;
        printed_ = true;
        std::fprintf(stderr, "%s%s  t %.3f/%.3g s  out %lld  left %lld  Q %.2f g/s  KE %.2e J  wall %s  ETA %s%s",
                     tty_ ? "\r" : "", name_.c_str(), progress.simulated_time, progress.max_time,
                     static_cast<long long>(progress.exits), static_cast<long long>(progress.remaining),
                     1e3 * progress.flow_rate_kg_s, progress.kinetic_energy,
                     format_duration(progress.wall_seconds).c_str(), format_duration(progress.eta_seconds).c_str(),
                     tty_ ? "   " : "\n");
        std::fflush(stderr);
    }

    void done() {
        if (enabled_ && printed_ && tty_) std::fprintf(stderr, "\n");
    }

private:
    std::string name_;
    bool enabled_, tty_;
    bool printed_ = false;
    std::chrono::steady_clock::time_point last_{};
};

}  // namespace silo::cli
