// JSON files that readers may look at any time (result.json, progress.json, task configs):
// written to a temporary file and renamed, so a reader sees the old file or the whole new one.
#pragma once

#include <filesystem>
#include <fstream>
#include <optional>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace silo {

inline void write_json_atomically(const std::filesystem::path& path, const nlohmann::json& j) {
    const std::filesystem::path tmp = path.string() + ".tmp";
    {
        std::ofstream out(tmp);
        out << j.dump(2) << "\n";
        if (!out) throw std::runtime_error("cannot write '" + tmp.string() + "'");
    }
    std::filesystem::rename(tmp, path);
}

// nullopt if the file is missing or not valid JSON.
inline std::optional<nlohmann::json> read_json_file(const std::filesystem::path& path) {
    std::ifstream in(path);
    if (!in) return std::nullopt;
    try {
        nlohmann::json j;
        in >> j;
        return j;
    } catch (const std::exception&) {
        return std::nullopt;
    }
}

}  // namespace silo
