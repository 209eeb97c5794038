#include "campaign/integrity.hpp"

#include <sqlite3.h>

#include <algorithm>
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

bool valid_utf8(const std::string& text) {
    std::size_t k = 0;
    while (k < text.size()) {
        const auto c = static_cast<unsigned char>(text[k]);
        const std::size_t length = c < 0x80                ? 1
                                   : c >= 0xc2 && c < 0xe0 ? 2
                                   : c >= 0xe0 && c < 0xf0 ? 3
                                   : c >= 0xf0 && c < 0xf5 ? 4
                                                           : 0;
        if (length == 0 || k + length > text.size()) return false;
        for (std::size_t m = 1; m < length; ++m)
            if ((static_cast<unsigned char>(text[k + m]) & 0xc0) != 0x80) return false;
        if (length == 3) {
            const auto d = static_cast<unsigned char>(text[k + 1]);
            if ((c == 0xe0 && d < 0xa0) || (c == 0xed && d >= 0xa0)) return false;  // overlong, surrogate
        }
        if (length == 4) {
            const auto d = static_cast<unsigned char>(text[k + 1]);
            if ((c == 0xf0 && d < 0x90) || (c == 0xf4 && d >= 0x90)) return false;  // overlong, past U+10FFFF
        }
        k += length;
    }
    return true;
}

}  // namespace

std::string first_text_not_utf8(db::CampaignDb& db) {
    std::vector<std::string> tables;
    {
        db::Statement q = db.connection().prepare(
            "SELECT name FROM sqlite_master WHERE type = 'table' AND name NOT LIKE 'sqlite\\_%' ESCAPE '\\' "
            "ORDER BY name");
        while (q.step()) tables.push_back(q.get<std::string>(0));
    }
    for (const std::string& table : tables) {
        // Names from sqlite_master, quoted as identifiers; the columns from the table itself.
        std::string identifier = "\"";
        for (char c : table) identifier += c == '"' ? std::string("\"\"") : std::string(1, c);
        identifier += '"';
        db::Statement rows = db.connection().prepare("SELECT * FROM " + identifier);
        long long row = 0;
        while (rows.step()) {
            ++row;
            for (int c = 0; c < rows.column_count(); ++c)
                if (rows.column_type(c) == SQLITE_TEXT && !valid_utf8(rows.get<std::string>(c)))
                    return table + "." + rows.column_name(c) + " of row " + std::to_string(row);
        }
    }
    return "";
}

void require_sound_database(const fs::path& database) {
    db::check_database_file(database);
    std::vector<std::string> problems;
    try {
        db::CampaignDb db = db::CampaignDb::open(database);
        problems = db.integrity_problems(/*thorough=*/false, 5);
    } catch (const db::SqliteError& e) {
        // Only SQLite's verdicts on the file's content mean damage; a file that cannot be
        // opened or locked (a read-only copy, a busy writer) is no reason to restore a backup.
        const int primary = e.code() & 0xff;
        if (primary != SQLITE_CORRUPT && primary != SQLITE_NOTADB)
            throw std::runtime_error("cannot read the campaign database '" + database.string() +
                                     "': " + printable(e.sqlite_message(), 400));
        problems.push_back(e.sqlite_message());
    }
    if (!problems.empty())
        throw std::runtime_error("the campaign database '" + database.string() +
                                 "' is damaged (SQLite's quick_check: " + printable(problems[0], 200) +
                                 "); nothing was read from it or written to it: restore it from a backup");
}

std::string artifact_path_problem(const fs::path& campaign_dir, const std::string& path) {
    const fs::path p(path);
    if (path.empty() || p.is_absolute()) return "not a relative path";
    if (path.find('\0') != std::string::npos) return "holds a NUL byte";
    for (const fs::path& part : p) {
        const std::string s = part.string();
        if (s.empty() || s == "." || s == "..") return "has a '" + s + "' part";
    }
    // Symbolic links inside the campaign may point anywhere: the resolved path must still be inside.
    std::error_code ec;
    const fs::path root = fs::weakly_canonical(campaign_dir, ec);
    if (ec) return "cannot resolve the campaign directory (" + ec.message() + ")";
    const fs::path resolved = fs::weakly_canonical(campaign_dir / p, ec);
    if (ec) return "cannot be resolved (" + ec.message() + ")";
    const auto [end, _] = std::mismatch(root.begin(), root.end(), resolved.begin(), resolved.end());
    if (end != root.end()) return "leads outside the campaign directory (to " + resolved.string() + ")";
    return "";
}

std::vector<std::string> refused_database_paths(const fs::path& campaign_dir, db::CampaignDb& db) {
    std::vector<std::string> refused;
    {
        db::Statement q = db.connection().prepare("SELECT id, run_dir FROM tasks ORDER BY id");
        while (q.step()) {
            const std::string id = q.get<std::string>(0);
            if (const auto why = layout::task_id_problem(id)) {
                refused.push_back("task id '" + printable(id, 80) + "': " + *why);
                continue;
            }
            const auto run_dir = q.get<std::optional<std::string>>(1);
            if (run_dir)
                if (const std::string why = artifact_path_problem(campaign_dir, *run_dir); !why.empty())
                    refused.push_back("run_dir '" + printable(*run_dir, 120) + "' of task " + id + ": " + why);
        }
    }
    db::Statement q = db.connection().prepare("SELECT task_id, path FROM artifacts ORDER BY task_id, path");
    while (q.step()) {
        const std::string path = q.get<std::string>(1);
        if (const std::string why = artifact_path_problem(campaign_dir, path); !why.empty())
            refused.push_back("artifact path '" + printable(path, 120) + "': " + why);
    }
    return refused;
}

ArtifactCheck check_artifacts(const fs::path& campaign_dir, db::CampaignDb& db, std::uint64_t max_hash_bytes) {
    ArtifactCheck check;
    db::Statement q = db.connection().prepare("SELECT path, size_bytes, sha256 FROM artifacts ORDER BY task_id, path");
    while (q.step()) {
        const std::string path = q.get<std::string>(0);
        const auto size = static_cast<std::uint64_t>(q.get<int64_t>(1));
        const std::string sha = q.get<std::string>(2);
        ++check.checked;
        if (const std::string why = artifact_path_problem(campaign_dir, path); !why.empty()) {
            check.refused.push_back("'" + path + "': " + why);
            continue;
        }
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
    const std::vector<std::string> refused = refused_database_paths(dir, db);
    if (!refused.empty()) {
        for (const std::string& r : refused) out << "refused: " << r << "\n";
        throw std::runtime_error(std::to_string(refused.size()) + (refused.size() == 1 ? " path" : " paths") +
                                 " in the campaign database refused (not opened, nothing written), first: " +
                                 refused.front());
    }
    out << "paths: every task id and artifact path lies inside the campaign\n";
    ArtifactCheck artifacts = check_artifacts(dir, db);
    for (const std::string& a : artifacts.absent) artifacts.changed.push_back(a + " (missing)");
    if (!artifacts.changed.empty())
        throw std::runtime_error(std::to_string(artifacts.changed.size()) + " of " + std::to_string(artifacts.checked) +
                                 " artifacts changed after they were recorded:" + join_lines(artifacts.changed, 20));
    out << "artifacts: " << artifacts.checked << " ok (size and SHA-256 as recorded)\n";
}

}  // namespace silo::campaign
