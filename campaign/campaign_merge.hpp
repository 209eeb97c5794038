// `silo campaign unpack FILE --into DIR`: a pack of the same campaign, made where it ran on (an
// allocation, a cluster), brought back into the directory it came from. The way out is a
// state-only pack (`pack --state-only`: what continuing needs), the way back a pack of the
// continued campaign; the outputs of the tasks finished there join the ones already here.
// docs/campaign.md, "Moving a campaign".
//
// Nothing finished is lost or overwritten: the merge refuses (std::invalid_argument, nothing
// written) unless the pack is of this campaign (same name and creation time), names only task
// ids that are names (campaign/layout.hpp: they become paths here), holds every task
// this directory knows with each finished one finished there too with the same result, and
// differs from this directory's files only in those of unfinished tasks and of batches. Then it
// writes the pack's files (each through a temporary file renamed over the old one), copies the
// pack's database into this one (SQLite's backup, one transaction), and removes what the tasks
// finished there left here of their runs in progress (checkpoints and the partial run file).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace silo::campaign {

struct MergeSummary {
    int files_written = 0;               // new or changed files
    int files_unchanged = 0;             // in the pack and already here, byte for byte
    int tasks_finished = 0;              // done in the pack, not done here before
    std::vector<std::string> kept_here;  // files of the user's (outside tasks/, batches/) that differ: left as here
};

MergeSummary merge_campaign_pack(const std::filesystem::path& file, const std::filesystem::path& dir,
                                 std::uintmax_t max_bytes = 0);

}  // namespace silo::campaign
