#include "campaign/integrity.hpp"

#include <ostream>
#include <stdexcept>

#include "campaign/layout.hpp"
#include "db/sha256.hpp"
#include "engine/core/names.hpp"

namespace silo::campaign {
namespace fs = std::filesystem;

namespace {

std::string join_lines(const std::vector<std::string>& lines, std::size_t shown) {
    std::string text;
    for (std::size_t k = 0; k < lines.size() && k < shown; ++k) text += "\n  " + printable(lines[k], 300);
    if (lines.size() > shown) text += "\n  (and " + std::to_string(lines.size() - shown) + " more)";
    return text;
}

}  // namespace

void require_sound_database(const fs::path& database) {
    db::check_database_file(database);
    std::vector<std::string> problems;
    try {
        db::CampaignDb db = db::CampaignDb::open(database);
        problems = db.integrity_problems(/*thorough=*/false, 5);
    } catch (const db::SqliteError& e) {
        problems.push_back(e.sqlite_message());
    }
    if (!problems.empty())
        throw std::runtime_error("the campaign database '" + database.string() +
                                 "' is damaged (SQLite's quick_check: " + printable(problems[0], 200) +
                                 "); nothing was read from it or written to it: restore it from a backup");
}

ArtifactCheck check_artifacts(const fs::path& campaign_dir, db::CampaignDb& db, std::uint64_t max_hash_bytes) {
    ArtifactCheck check;
    db::Statement q = db.connection().prepare("SELECT path, size_bytes, sha256 FROM artifacts ORDER BY task_id, path");
    while (q.step()) {
        const std::string path = q.get<std::string>(0);
        const auto size = static_cast<std::uint64_t>(q.get<int64_t>(1));
        const std::string sha = q.get<std::string>(2);
        ++check.checked;
        const fs::path file = campaign_dir / path;
        std::error_code ec;
        const auto now = fs::file_size(file, ec);
        if (ec) {
            check.absent.push_back(path + ": " + ec.message());
            continue;
        }
        if (now != size) {
            check.changed.push_back(path + ": " + std::to_string(now) + " bytes, " + std::to_string(size) +
                                    " when it was recorded");
            continue;
        }
        if (max_hash_bytes != 0 && size > max_hash_bytes) continue;
        ++check.hashed;
        if (db::sha256_file_hex(file) != sha)
            check.changed.push_back(path + ": its SHA-256 differs from the one recorded (the file was changed)");
    }
    return check;
}

void check_campaign(const fs::path& dir, std::ostream& out) {
    const fs::path database = layout::database(dir);
    db::check_database_file(database);
    db::CampaignDb db = db::CampaignDb::open(database);
    const std::vector<std::string> problems = db.integrity_problems(/*thorough=*/true, 20);
    if (!problems.empty())
        throw std::runtime_error("the campaign database '" + database.string() +
                                 "' is damaged (SQLite's integrity_check):" + join_lines(problems, 20));
    out << "database: ok (integrity_check, foreign_key_check)\n";
    ArtifactCheck artifacts = check_artifacts(dir, db);
    for (const std::string& a : artifacts.absent) artifacts.changed.push_back(a + " (missing)");
    if (!artifacts.changed.empty())
        throw std::runtime_error(std::to_string(artifacts.changed.size()) + " of " + std::to_string(artifacts.checked) +
                                 " artifacts changed after they were recorded:" + join_lines(artifacts.changed, 20));
    out << "artifacts: " << artifacts.checked << " ok (size and SHA-256 as recorded)\n";
}

}  // namespace silo::campaign
