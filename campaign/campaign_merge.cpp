#include "campaign/campaign_merge.hpp"

#include <sqlite3.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

#include "campaign/campaign_dir.hpp"
#include "campaign/campaign_pack_internal.hpp"
#include "campaign/layout.hpp"
#include "db/sqlite.hpp"

namespace silo::campaign {
namespace fs = std::filesystem;

namespace {

// A finished task's result as the merge compares it: every number it holds and its details.
struct ResultKey {
    std::optional<double> q, q_err;
    std::optional<int64_t> exits;
    std::optional<std::string> classification;
    std::string details;
    bool operator==(const ResultKey&) const = default;
};

// What the merge needs to know of one campaign database.
struct DbFacts {
    std::string name, created;
    std::map<std::string, std::string> state;  // task id -> state
    std::map<std::string, ResultKey> results;
};

DbFacts read_facts(const fs::path& database) {
    db::Connection c = db::Connection::open(database);
    DbFacts f;
    {
        db::Statement s = c.prepare("SELECT name, created_at FROM campaign WHERE id = 1");
        if (!s.step()) throw std::invalid_argument(database.string() + " holds no campaign");
        f.name = s.get<std::string>(0);
        f.created = s.get<std::string>(1);
    }
    db::Statement tasks = c.prepare("SELECT id, state FROM tasks");
    while (tasks.step()) f.state[tasks.get<std::string>(0)] = tasks.get<std::string>(1);
    db::Statement results = c.prepare("SELECT task_id, q_kg_s, q_err_kg_s, exits, classification, json FROM results");
    while (results.step())
        f.results[results.get<std::string>(0)] = {
            results.get<std::optional<double>>(1), results.get<std::optional<double>>(2),
            results.get<std::optional<int64_t>>(3), results.get<std::optional<std::string>>(4),
            results.get<std::string>(5)};
    return f;
}

bool same_bytes(const fs::path& a, const fs::path& b) {
    if (fs::file_size(a) != fs::file_size(b)) return false;
    std::ifstream x(a, std::ios::binary), y(b, std::ios::binary);
    std::vector<char> u(1 << 16), v(1 << 16);
    while (x && y) {
        x.read(u.data(), static_cast<std::streamsize>(u.size()));
        y.read(v.data(), static_cast<std::streamsize>(v.size()));
        if (x.gcount() != y.gcount() || std::memcmp(u.data(), v.data(), static_cast<std::size_t>(x.gcount())) != 0)
            return false;
    }
    return x.eof() && y.eof();
}

// The task a campaign file belongs to ("" for files outside tasks/).
std::string task_of(const fs::path& rel) {
    auto part = rel.begin();
    if (part == rel.end() || *part != "tasks" || ++part == rel.end()) return "";
    return part->string();
}

// Refuses the merge unless the pack continues this campaign and loses nothing finished here.
void require_continuation(const DbFacts& here, const DbFacts& pack, const fs::path& file, const fs::path& dir) {
    const std::string why = file.string() + " cannot be merged into " + dir.string() + ": ";
    if (here.name != pack.name || here.created != pack.created)
        throw std::invalid_argument(why + "it is campaign '" + pack.name + "' created " + pack.created +
                                    ", this directory is campaign '" + here.name + "' created " + here.created +
                                    "; nothing was written");
    for (const auto& [id, state] : here.state) {
        if (state == "running")
            throw std::invalid_argument(why + "task " + id + " is running here: stop `silo campaign run` first");
        const auto there = pack.state.find(id);
        if (there == pack.state.end())
            throw std::invalid_argument(why + "task " + id +
                                        " of this directory is not in the pack (a task added "
                                        "here since the pack's campaign left?); nothing was written");
        if (state != "done") continue;
        if (there->second != "done")
            throw std::invalid_argument(why + "task " + id + " is done here but " + there->second +
                                        " in the pack (an older pack?); nothing was written");
        const auto a = here.results.find(id), b = pack.results.find(id);
        if ((a == here.results.end()) != (b == pack.results.end()) ||
            (a != here.results.end() && !(a->second == b->second)))
            throw std::invalid_argument(why + "task " + id +
                                        " is done here and in the pack with different results; nothing was written");
    }
}

// Writes `source` over `target` through a temporary file beside it.
void write_over(const fs::path& source, const fs::path& target) {
    fs::create_directories(target.parent_path());
    const fs::path tmp = target.string() + ".merge.tmp";
    fs::copy_file(source, tmp, fs::copy_options::overwrite_existing);
    fs::rename(tmp, target);
}

// The pack's database into this directory's, in one transaction (SQLite's online backup, which
// also leaves this database's write-ahead log consistent).
void copy_database(const fs::path& from, const fs::path& to) {
    db::Connection source = db::Connection::open(from);
    db::Connection target = db::Connection::open(to);
    sqlite3_backup* backup = sqlite3_backup_init(target.handle(), "main", source.handle(), "main");
    if (!backup)
        throw std::runtime_error("cannot copy the pack's database: " + std::string(sqlite3_errmsg(target.handle())));
    const int step = sqlite3_backup_step(backup, -1);
    const int finish = sqlite3_backup_finish(backup);
    if (step != SQLITE_DONE || finish != SQLITE_OK)
        throw std::runtime_error("cannot copy the pack's database (" + std::string(sqlite3_errstr(step)) +
                                 "): the files were written, the database is as it was; merge again");
}

}  // namespace

MergeSummary merge_campaign_pack(const fs::path& file, const fs::path& dir, std::uintmax_t max_bytes) {
    require_campaign_dir(dir);
    // "camp/" is camp: the staging directory goes beside it, never inside it.
    fs::path where = fs::absolute(dir).lexically_normal();
    while (!where.has_filename() && where.has_parent_path() && where != where.parent_path())
        where = where.parent_path();
    const fs::path staging = pack_internal::make_staging_dir(where);
    std::error_code ignored;
    try {
        pack_internal::extract_pack(file, staging, max_bytes);
        require_campaign_dir(staging);
        const DbFacts here = read_facts(layout::database(dir));
        const DbFacts pack = read_facts(layout::database(staging));
        require_continuation(here, pack, file, dir);

        // Every file checked before any is written.
        std::vector<fs::path> to_write;
        MergeSummary summary;
        for (auto it = fs::recursive_directory_iterator(staging); it != fs::recursive_directory_iterator(); ++it) {
            if (!it->is_regular_file()) continue;
            const fs::path rel = fs::relative(it->path(), staging);
            // The database is copied below; its journal files (the staging copy's own, or a
            // pack's) never go beside this directory's database.
            if (rel.parent_path().empty() && rel.filename().string().rfind("campaign.db", 0) == 0) continue;
            const fs::path target = dir / rel;
            if (!fs::exists(target)) {
                to_write.push_back(rel);
                continue;
            }
            if (!fs::is_regular_file(target))
                throw std::invalid_argument(file.string() + ": " + rel.string() +
                                            " is not a file here; nothing was written");
            if (same_bytes(it->path(), target)) {
                ++summary.files_unchanged;
                continue;
            }
            const std::string task = task_of(rel);
            const auto state = here.state.find(task);
            // Files outside tasks/ and batches/ other than the campaign file are the user's (a
            // README, a report): this directory's copy stays, whatever the pack holds.
            if (task.empty() && *rel.begin() != "batches" && rel != layout::campaign_copy("")) {
                summary.kept_here.push_back(rel.generic_string());
                continue;
            }
            const bool evolving =
                *rel.begin() == "batches" || (!task.empty() && state != here.state.end() && state->second != "done");
            if (!evolving)
                throw std::invalid_argument(file.string() + " cannot be merged into " + dir.string() + ": " +
                                            rel.string() + " differs from this directory's" +
                                            (task.empty() ? "" : " (task " + task + " is done here)") +
                                            "; nothing was written");
            to_write.push_back(rel);
        }
        for (const fs::path& rel : to_write) write_over(staging / rel, dir / rel);
        summary.files_written = static_cast<int>(to_write.size());
        copy_database(layout::database(staging), layout::database(dir));

        // What the tasks finished there left here of their runs in progress.
        const std::set<fs::path> written(to_write.begin(), to_write.end());
        for (const auto& [id, state] : pack.state) {
            const auto before = here.state.find(id);
            if (state != "done" || (before != here.state.end() && before->second == "done")) continue;
            ++summary.tasks_finished;
            const fs::path run = fs::path("tasks") / id / layout::kRunDirName;
            std::vector<fs::path> leftovers;
            if (fs::is_directory(dir / run / "checkpoints"))
                for (const auto& e : fs::directory_iterator(dir / run / "checkpoints"))
                    leftovers.push_back(run / "checkpoints" / e.path().filename());
            for (const char* name : {"run.h5", "run.xdmf"}) leftovers.push_back(run / name);
            for (const fs::path& rel : leftovers)
                if (!written.count(rel)) fs::remove_all(dir / rel, ignored);
        }
        fs::remove_all(staging, ignored);
        return summary;
    } catch (...) {
        fs::remove_all(staging, ignored);
        throw;
    }
}

}  // namespace silo::campaign
