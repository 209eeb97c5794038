// Names that come from input files (run names, campaign names, shape labels) become directory
// names, Slurm job names, lines of sbatch scripts, HTML and terminal text. One rule for all of
// them, checked where they enter (docs/security.md): a safe character set, no path separators
// (or, for labels, only '/' between safe parts), no "." or ".." parts, a length limit.
// Text that is printed anyway (error messages quoting bad input, reasons read back from files)
// goes through printable(), so that control characters and ANSI escapes never reach a terminal.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

namespace silo {

enum class NameRule {
    component,  // one path component: a run directory under --out, a campaign or Slurm job name
    label,      // components joined by '/' ("rods-3.3/D60/f0/s1"); never a path by itself
};

inline constexpr std::size_t kMaxNameLength = 64;    // of a component
inline constexpr std::size_t kMaxLabelLength = 160;  // of a whole label

// What is wrong with `name` under `rule` ("must be 1 to 64 letters, ..."), or nullopt if fine.
std::optional<std::string> name_problem(std::string_view name, NameRule rule);

// What the rule allows, in words, for messages.
std::string name_rule_text(NameRule rule);

// `text` with every control character (C0, DEL, C1, and so ESC of ANSI sequences) written as
// \xNN, invalid UTF-8 bytes likewise, and cut to `max_length` bytes with "..." appended.
std::string printable(std::string_view text, std::size_t max_length = 4096);

}  // namespace silo
