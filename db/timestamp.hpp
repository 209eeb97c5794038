// Timestamps as stored in the database: ISO-8601 UTC text with milliseconds,
// "2024-05-01T12:34:56.789Z". Fixed width, so comparing the strings compares the times.
#pragma once

#include <chrono>
#include <string>
#include <string_view>

namespace silo::db {

using Clock = std::chrono::system_clock;
using TimePoint = Clock::time_point;

std::string to_iso8601(TimePoint time);  // truncated to milliseconds
// Accepts the format above, with or without the fraction; throws std::invalid_argument.
TimePoint from_iso8601(std::string_view text);

}  // namespace silo::db
