// Is a campaign directory's data what was recorded? The database file must be an SQLite
// database that passes its own checks, and every artifact (a run's files, recorded with size
// and SHA-256 when the task finished) must still be the file that was recorded: results and
// reports are computed from them, so a changed file must not go unnoticed (docs/security.md).
#pragma once

#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <string>
#include <vector>

#include "db/campaign_db.hpp"

namespace silo::campaign {

// The database file is an SQLite file and PRAGMA quick_check finds nothing; throws
// std::runtime_error naming the file and the first problems otherwise. Run whenever a campaign
// is opened (require_campaign_dir): a damaged file must not be read as data nor written to.
void require_sound_database(const std::filesystem::path& database);

// Paths the database holds (task ids, which become tasks/<id>/; tasks.run_dir; artifact paths)
// are input: each is refused unless it is what silo writes, a relative path that stays inside the
// campaign directory (symbolic links followed). One line per refusal ("task id '../../x': ...").
std::vector<std::string> refused_database_paths(const std::filesystem::path& campaign_dir, db::CampaignDb& db);

// What is wrong with `path`, read from the database as relative to the campaign directory, or
// an empty string: absolute, a "." or ".." part, or resolving (links followed) outside.
std::string artifact_path_problem(const std::filesystem::path& campaign_dir, const std::string& path);

// The first text value of the database that is not valid UTF-8 ("tasks.params of row 3"), or
// "": readers that write JSON (the report) refuse such a database instead of stopping half-way.
std::string first_text_not_utf8(db::CampaignDb& db);

struct ArtifactCheck {
    int checked = 0;
    int hashed = 0;                    // of those, compared by SHA-256 (the others by size)
    std::vector<std::string> changed;  // "tasks/<id>/run/cg_fields.h5: ... since it was recorded"
    std::vector<std::string> absent;   // recorded, not in this directory (a pack without outputs)
    std::vector<std::string> refused;  // paths that are not the campaign's (never opened)
};

// Compares every recorded artifact with its file: missing, another size, or (for files up to
// `max_hash_bytes`; 0: all) another SHA-256. A path that artifact_path_problem refuses is not
// opened: it is listed in `refused`.
ArtifactCheck check_artifacts(const std::filesystem::path& campaign_dir, db::CampaignDb& db,
                              std::uint64_t max_hash_bytes = 0);

// `silo campaign status DIR --check`: PRAGMA integrity_check and foreign_key_check, the paths
// of refused_database_paths, and every artifact by SHA-256. Prints what was checked; throws
// std::runtime_error listing the problems (what was refused first).
void check_campaign(const std::filesystem::path& campaign_dir, std::ostream& out);

}  // namespace silo::campaign
