// `silo campaign pack` / `unpack`: a campaign's live state in one .tar.zst (libarchive, zstd), to
// stop on one machine and continue on another (a workstation, a cluster, the next time-limited
// GPU allocation). docs/campaign.md, "Moving a campaign".
//
// The pack holds what a continuation needs and what the report is made from: a consistent copy
// of the database, the campaign file, every task's config, log, result and analysis outputs,
// the final states of the fills (pending discharges start from them), and for every task not yet
// done its newest checkpoint and the copy of its run file taken with it (a resumed run starts from
// that copy and appends to it). Run files, snapshots and final states of finished discharges,
// older checkpoints and the run directories of failed attempts come only with `with_outputs`.
// A state-only pack holds just what continuing needs: it leaves out the finished tasks' results
// and analysis outputs too (the database holds their results; the outputs stay where they are),
// to carry a campaign to an allocation and back with `unpack --into` (campaign_merge.hpp).
// Paths inside the campaign are relative, so the unpacked directory works wherever it lies.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>

namespace silo::campaign {

struct PackSummary {
    // Bytes before compression by what they are (database, configs and logs, checkpoints, ...).
    std::map<std::string, std::uintmax_t> bytes_by_role;
    std::map<std::string, int> files_by_role;
    std::uintmax_t packed_bytes = 0;  // the archive's size
};

enum class PackScope { standard, with_outputs, state_only };

// Refuses (std::invalid_argument) while tasks are running, and when `out` exists: nothing is
// overwritten. Writes out through a temporary file renamed at the end.
PackSummary pack_campaign(const std::filesystem::path& dir, const std::filesystem::path& out,
                          PackScope scope = PackScope::standard);

// Unpacks into `dir`, which must not exist or be empty. Only plain files and folders with
// relative paths inside `dir` are accepted (no "..", no absolute paths, no links or devices):
// anything else refuses the whole archive, and nothing is left behind. Returns the file count.
// The unpacked bytes are capped (an archive of zeros packs 1 GB into 40 kB): at `max_bytes`, or
// by default kUnpackRatio times the archive's size, at least kUnpackFloorBytes. The staging
// directory beside `dir` is created exclusively and removed on every failure.
inline constexpr std::uintmax_t kUnpackRatio = 100;
inline constexpr std::uintmax_t kUnpackFloorBytes = 256ull << 20;
int unpack_campaign(const std::filesystem::path& file, const std::filesystem::path& dir, std::uintmax_t max_bytes = 0);

// "12.3 MB" for a summary line.
std::string format_size(std::uintmax_t bytes);

}  // namespace silo::campaign
