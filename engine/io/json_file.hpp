// JSON files that readers may look at any time (result.json, progress.json, task configs):
// written to a temporary file and renamed, so a reader sees the old file or the whole new one.
#pragma once

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

namespace silo {

// to_disk: fsync before the rename, for files that record finished work (on NFS too, where
// rename is atomic on the server).
enum class Durability { cached, to_disk };

// A temporary file of this process in the same directory, then renamed over the target.
inline void write_text_atomically(const std::filesystem::path& path, const std::string& text,
                                  Durability durability = Durability::cached) {
    const std::filesystem::path tmp = path.string() + ".tmp." + std::to_string(getpid());
    {
        std::ofstream out(tmp, std::ios::trunc);
        out << text;
        out.close();
        if (!out) {
            // Disk full, quota, a read-only directory: say which file and why, and leave no
            // half-written temporary behind.
            const std::string why = std::strerror(errno);
            std::error_code ignored;
            std::filesystem::remove(tmp, ignored);
            throw std::runtime_error("cannot write '" + path.string() + "': " + why);
        }
    }
    if (durability == Durability::to_disk) {
        if (const int fd = open(tmp.c_str(), O_RDONLY); fd >= 0) {
            (void)fsync(fd);
            close(fd);
        }
    }
    std::filesystem::rename(tmp, path);
}

inline void write_json_atomically(const std::filesystem::path& path, const nlohmann::json& j,
                                  Durability durability = Durability::cached) {
    write_text_atomically(path, j.dump(2) + "\n", durability);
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
