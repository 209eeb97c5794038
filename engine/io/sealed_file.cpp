#include "engine/io/sealed_file.hpp"

#include <fcntl.h>
#include <unistd.h>
#include <zstd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>

namespace silo {
namespace {

constexpr int kZstdLevel = 19;                          // a 10k-particle state compresses in well under a second
constexpr unsigned long long kMaxPayload = 1ULL << 36;  // 64 GiB: a corrupt size is refused, not allocated
// A state's doubles compress a few times at most (zeros of a resting packing more): a frame that
// declares more than this many times its compressed size is not a file this code wrote.
constexpr unsigned long long kMaxCompressionRatio = 1000;
constexpr std::size_t kHead = sizeof(SealedKind::magic) + sizeof(std::uint32_t);

std::string named(const SealedKind& kind, const std::string& path) {
    return std::string(kind.noun) + " '" + path + "'";
}

void write_all_synced(const std::string& path, const std::vector<char>& bytes, const SealedKind& kind) {
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd < 0) throw std::runtime_error("cannot write " + named(kind, path) + ": " + std::strerror(errno));
    std::size_t done = 0;
    while (done < bytes.size()) {
        const ssize_t w = ::write(fd, bytes.data() + done, bytes.size() - done);
        if (w < 0) {
            const std::string why = std::strerror(errno);
            ::close(fd);
            throw std::runtime_error("cannot write " + named(kind, path) + ": " + why);
        }
        done += static_cast<std::size_t>(w);
    }
    if (::fsync(fd) != 0 || ::close(fd) != 0)
        throw std::runtime_error("cannot sync " + named(kind, path) + ": " + std::strerror(errno));
}

std::vector<char> compressed(const std::vector<char>& payload, const SealedKind& kind, const std::string& path) {
    std::vector<char> out(ZSTD_compressBound(payload.size()));
    ZSTD_CCtx* cctx = ZSTD_createCCtx();
    ZSTD_CCtx_setParameter(cctx, ZSTD_c_compressionLevel, kZstdLevel);
    const std::size_t packed = ZSTD_compress2(cctx, out.data(), out.size(), payload.data(), payload.size());
    ZSTD_freeCCtx(cctx);
    if (ZSTD_isError(packed))
        throw std::runtime_error("cannot compress " + named(kind, path) + ": " + ZSTD_getErrorName(packed));
    out.resize(packed);
    return out;
}

std::vector<char> decompressed(const char* frame, std::size_t size, const SealedKind& kind, const std::string& path) {
    const unsigned long long raw = ZSTD_getFrameContentSize(frame, size);
    if (raw == ZSTD_CONTENTSIZE_ERROR || raw == ZSTD_CONTENTSIZE_UNKNOWN || raw > kMaxPayload ||
        raw > kMaxCompressionRatio * size + (1ULL << 20))
        throw std::runtime_error(named(kind, path) + " is corrupt (bad compressed frame)");
    std::vector<char> payload(raw);
    const std::size_t got = ZSTD_decompress(payload.data(), payload.size(), frame, size);
    if (ZSTD_isError(got) || got != raw)
        throw std::runtime_error(named(kind, path) + " is corrupt (cannot decompress)");
    return payload;
}

}  // namespace

std::uint64_t fnv1a(const char* data, std::size_t n) {
    std::uint64_t h = 1469598103934665603ULL;
    for (std::size_t i = 0; i < n; ++i) {
        h ^= static_cast<unsigned char>(data[i]);
        h *= 1099511628211ULL;
    }
    return h;
}

void write_sealed_file(const std::string& path, const SealedKind& kind, std::uint32_t version,
                       const std::vector<char>& payload) {
    std::vector<char> file(kind.magic, kind.magic + sizeof(kind.magic));
    file.insert(file.end(), reinterpret_cast<const char*>(&version),
                reinterpret_cast<const char*>(&version) + sizeof(version));
    if (version >= kind.first_compressed) {
        const std::vector<char> frame = compressed(payload, kind, path);
        file.insert(file.end(), frame.begin(), frame.end());
    } else {
        file.insert(file.end(), payload.begin(), payload.end());
    }
    const std::uint64_t sum = fnv1a(file.data(), file.size());
    file.insert(file.end(), reinterpret_cast<const char*>(&sum), reinterpret_cast<const char*>(&sum) + sizeof(sum));
    const std::string tmp = path + ".tmp";
    write_all_synced(tmp, file, kind);
    std::filesystem::rename(tmp, path);
    // Make the rename itself durable.
    const std::string dir = std::filesystem::path(path).parent_path().string();
    const int dfd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY);
    if (dfd >= 0) {
        ::fsync(dfd);
        ::close(dfd);
    }
}

SealedFile read_sealed_file(const std::string& path, const SealedKind& kind) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw std::runtime_error("cannot open " + named(kind, path));
    const std::vector<char> buf((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (buf.size() < kHead + sizeof(std::uint64_t) || std::memcmp(buf.data(), kind.magic, sizeof(kind.magic)) != 0)
        throw std::runtime_error("'" + path + "' is not a silo " + kind.noun);
    SealedFile f;
    std::memcpy(&f.version, buf.data() + sizeof(kind.magic), sizeof(f.version));
    if (f.version < kind.oldest || f.version > kind.newest)
        throw std::runtime_error(named(kind, path) + " has version " + std::to_string(f.version) +
                                 ", this silo reads versions " + std::to_string(kind.oldest) + " to " +
                                 std::to_string(kind.newest));
    const std::size_t body = buf.size() - sizeof(std::uint64_t);
    std::uint64_t stored = 0;
    std::memcpy(&stored, buf.data() + body, sizeof(stored));
    if (stored != fnv1a(buf.data(), body))
        throw std::runtime_error(named(kind, path) + " is corrupt (checksum mismatch)");
    if (f.version >= kind.first_compressed)
        f.payload = decompressed(buf.data() + kHead, body - kHead, kind, path);
    else
        f.payload.assign(buf.begin() + kHead, buf.begin() + body);
    return f;
}

}  // namespace silo
