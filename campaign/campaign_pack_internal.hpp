// What `campaign unpack --dir` and `campaign unpack --into` share: the staging directory beside
// the target and the safe, size-capped extraction of an archive into it (campaign_pack.cpp).
#pragma once

#include <cstdint>
#include <filesystem>

namespace silo::campaign::pack_internal {

// "new/", "new/." and "./new" are one directory: absolute, normal, its last part a name (empty
// only for the root).
std::filesystem::path directory_path(const std::filesystem::path& given);

// A staging directory of this unpack's own beside `dir` (created exclusively under a fresh name).
std::filesystem::path make_staging_dir(const std::filesystem::path& dir);

// The archive's plain files and folders into `staging`, refusing hostile entries and more than
// `max_bytes` unpacked (0: kUnpackRatio times the archive's size, at least kUnpackFloorBytes).
// Returns the number of files.
int extract_pack(const std::filesystem::path& file, const std::filesystem::path& staging, std::uintmax_t max_bytes);

}  // namespace silo::campaign::pack_internal
