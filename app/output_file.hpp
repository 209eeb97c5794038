// Outputs named on the command line (docs/security.md, "Files and directories"): a command never
// replaces a file or directory it did not create unless --force is given, and never writes onto
// one of its own inputs, --force or not.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace silo::cli {

// What is wrong with writing the file `out` (given as `option`), or "" when it may be written:
// a directory, or an existing file without `force`, or one of `inputs` (the same file, however
// named) is refused.
inline std::string output_file_problem(const std::string& option, const std::filesystem::path& out, bool force,
                                       const std::vector<std::filesystem::path>& inputs) {
    namespace fs = std::filesystem;
    std::error_code ec;
    const fs::file_status st = fs::status(out, ec);
    if (!fs::exists(st)) return "";
    if (fs::is_directory(st)) return option + " '" + out.string() + "' is a directory";
    for (const fs::path& input : inputs)
        if (fs::equivalent(out, input, ec))
            return option + " '" + out.string() + "' is the input '" + input.string() +
                   "' of this command: choose another file";
    if (!force) return option + " '" + out.string() + "' exists: pass --force to replace it";
    return "";
}

}  // namespace silo::cli
