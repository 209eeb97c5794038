// JSON written by people (run configs, campaign files, batch lists): parsed strictly, so that a
// mistake is an error naming where it is instead of something silently taken for something else.
//   - nothing may follow the value (nlohmann's stream reader stops after it and ignores the rest);
//   - a key may appear only once in an object (otherwise the last one would silently win);
//   - objects and arrays nest at most kMaxJsonDepth deep (a file of 200k '[' must not exhaust the
//     stack of whatever walks the tree later: copy, dump, destruction);
//   - a number too large for a double is an error, and so is a nonzero one too small for it
//     (1e-400 would read as 0); messages quote long number text shortened.
#pragma once

#include <cstddef>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace silo {

inline constexpr std::size_t kMaxJsonDepth = 64;
// Larger files are not configs: refuse them before reading them into memory.
inline constexpr std::size_t kMaxJsonFileBytes = 64u << 20;

// The message names the place ("'time.dt' = 1e-400: ..." or "line 3, column 5: ...") without
// a prefix; callers add which file it was.
class JsonInputError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

nlohmann::json parse_json_strictly(std::string_view text);

// Reads and parses `path`; JsonInputError for a file that cannot be read as well.
nlohmann::json read_json_strictly(const std::filesystem::path& path);

// Long number text cut for messages: "1000000000000...000 (301 digits)".
std::string shortened_number(std::string_view text);

}  // namespace silo
