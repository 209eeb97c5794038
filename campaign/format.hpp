// Small text helpers shared by the runner's progress display, `campaign status` and the logs of
// the runner and the Slurm worker.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "db/campaign_db.hpp"

namespace silo::campaign {

// "45s", "12m", "3.5h", "2.1d"; "?" for a negative, NaN or infinite duration (unknown).
inline std::string format_duration(double seconds) {
    if (!(seconds >= 0) || !std::isfinite(seconds)) return "?";
    char text[32];
    if (seconds < 120) std::snprintf(text, sizeof text, "%.0fs", seconds);
    else if (seconds < 7200) std::snprintf(text, sizeof text, "%.0fm", seconds / 60);
    else if (seconds < 172800) std::snprintf(text, sizeof text, "%.1fh", seconds / 3600);
    else std::snprintf(text, sizeof text, "%.1fd", seconds / 86400);
    return text;
}

// Now, as the database writes times (ISO 8601, UTC): for log lines beside its events.
inline std::string utc_now() { return db::to_iso8601(db::Clock::now()); }

// One line appended to a task's or a batch's log (simulate.log, batches/<name>.log).
inline void append_line(const std::filesystem::path& path, const std::string& line) {
    std::ofstream out(path, std::ios::app);
    out << line << "\n";
}

// "[#######.............]"
inline std::string progress_bar(long long done, long long total, int width = 30) {
    const long long filled = total > 0 ? std::clamp(width * done / total, 0LL, static_cast<long long>(width)) : 0;
    std::string bar(static_cast<std::size_t>(width) + 2, '.');
    bar.front() = '[';
    bar.back() = ']';
    for (long long k = 0; k < filled; ++k) bar[static_cast<std::size_t>(k) + 1] = '#';
    return bar;
}

// The task's label from its parameters ("rod3.3/D54/f0.32/s1"), or its id.
inline std::string task_label(const db::Task& task) {
    if (task.params.contains("label") && task.params["label"].is_string())
        return task.params["label"].get<std::string>();
    return task.id;
}

}  // namespace silo::campaign
