// SHA-256 (FIPS 180-4), for the checksums of a campaign's artifacts: a finished run's files can
// be verified later against what the database recorded. Small and dependency-free; speed is
// that of a plain implementation (a few hundred MB/s), enough for checkpoints and logs.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace silo::db {

class Sha256 {
public:
    using Digest = std::array<uint8_t, 32>;

    Sha256();
    void update(const void* data, size_t size);
    void update(std::string_view data) { update(data.data(), data.size()); }
    Digest finish();  // the object must not be updated afterwards

    static std::string to_hex(const Digest& digest);

private:
    void compress(const uint8_t* block);

    std::array<uint32_t, 8> state_;
    std::array<uint8_t, 64> buffer_{};
    size_t buffered_ = 0;
    uint64_t total_bytes_ = 0;
};

std::string sha256_hex(std::string_view data);
// Streams the file; throws std::runtime_error if it cannot be read.
std::string sha256_file_hex(const std::filesystem::path& path);

}  // namespace silo::db
