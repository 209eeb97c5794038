// silo's own binary files (checkpoints, the closed field sums of an in-run analysis): 8 magic
// bytes naming the kind, a format version, the payload (one zstd frame from version
// `first_compressed` on, raw before it) and an FNV-1a checksum of every byte before it. Written
// under a temporary name, synced, renamed and the rename synced, so that a reader, or a run
// resumed after a crash, meets either the old file or the whole new one.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace silo {

struct SealedKind {
    char magic[8];
    const char* noun;                // in messages: "checkpoint 'PATH' is corrupt (...)"
    std::uint32_t oldest, newest;    // the versions this code reads
    std::uint32_t first_compressed;  // the payload of this version and later ones is a zstd frame
};

std::uint64_t fnv1a(const char* data, std::size_t n);

// Throws std::runtime_error naming the file when it cannot be compressed, written or synced.
void write_sealed_file(const std::string& path, const SealedKind& kind, std::uint32_t version,
                       const std::vector<char>& payload);

// A file read back and checked (magic, version, checksum; a compressed payload's frame and its
// declared size, decompressed): its version and payload. Throws std::runtime_error naming the
// file and what is wrong with it.
struct SealedFile {
    std::uint32_t version = 0;
    std::vector<char> payload;
};
SealedFile read_sealed_file(const std::string& path, const SealedKind& kind);

}  // namespace silo
