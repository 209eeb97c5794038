// SHA-256 for the checksums of a campaign's artifacts (a finished run's files can be verified
// later against what the database recorded) and for task ids: OpenSSL's libcrypto (EVP), the
// maintained implementation already in the dependency tree through HDF5 and curl.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>

typedef struct evp_md_ctx_st EVP_MD_CTX;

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
    struct Free {
        void operator()(EVP_MD_CTX* c) const;
    };
    std::unique_ptr<EVP_MD_CTX, Free> ctx_;
};

std::string sha256_hex(std::string_view data);
// Streams the file; throws std::runtime_error if it cannot be read.
std::string sha256_file_hex(const std::filesystem::path& path);

}  // namespace silo::db
