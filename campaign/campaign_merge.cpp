#include "campaign/campaign_merge.hpp"

#include <sqlite3.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

#include "campaign/campaign_dir.hpp"
#include "campaign/campaign_pack_internal.hpp"
#include "campaign/layout.hpp"
#include "db/campaign_db.hpp"
#include "db/sqlite.hpp"
#include "db/timestamp.hpp"

namespace silo::campaign {
namespace fs = std::filesystem;

namespace {

// What the merge needs to know of one campaign database, read through its usual interface.
struct DbFacts {
    db::CampaignInfo campaign;
    std::map<std::string, db::TaskState> state;
    std::map<std::string, db::ResultRecord> results;
};

DbFacts read_facts(const fs::path& database) {
    db::CampaignDb db = db::CampaignDb::open(database);
    DbFacts f;
    const auto campaign = db.campaign();
    if (!campaign) throw std::invalid_argument(database.string() + " holds no campaign");
    f.campaign = *campaign;
    for (const db::Task& t : db.tasks()) f.state[t.id] = t.state;
    for (const db::ResultRow& r : db.results()) f.results[r.task.id] = r.result;
    return f;
}

// A finished task's result as the merge compares it: its flow rate, exits, class and details.
bool same_result(const db::ResultRecord& a, const db::ResultRecord& b) {
    return a.q_kg_s == b.q_kg_s && a.q_err_kg_s == b.q_err_kg_s && a.exits == b.exits &&
           a.classification == b.classification && a.json == b.json;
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
    // The pack's ids become paths below (a finished task's leftovers are removed here).
    for (const auto& [id, state] : pack.state)
        if (const auto problem = layout::task_id_problem(id))
            throw std::invalid_argument(why + "its database holds '" + printable(id, 80) + "', not a task id (" +
                                        *problem + "); nothing was written");
    if (here.campaign.name != pack.campaign.name || here.campaign.created_at != pack.campaign.created_at)
        throw std::invalid_argument(why + "it is campaign '" + pack.campaign.name + "' created " +
                                    db::to_iso8601(pack.campaign.created_at) + ", this directory is campaign '" +
                                    here.campaign.name + "' created " + db::to_iso8601(here.campaign.created_at) +
                                    "; nothing was written");
    for (const auto& [id, state] : here.state) {
        if (state == db::TaskState::running)
            throw std::invalid_argument(why + "task " + id + " is running here: stop `silo campaign run` first");
        const auto there = pack.state.find(id);
        if (there == pack.state.end())
            throw std::invalid_argument(why + "task " + id +
                                        " of this directory is not in the pack (a task added "
                                        "here since the pack's campaign left?); nothing was written");
        if (state != db::TaskState::done) continue;
        if (there->second != db::TaskState::done)
            throw std::invalid_argument(why + "task " + id + " is done here but " +
                                        std::string(db::to_string(there->second)) +
                                        " in the pack (an older pack?); nothing was written");
        const auto a = here.results.find(id), b = pack.results.find(id);
        if ((a == here.results.end()) != (b == pack.results.end()) ||
            (a != here.results.end() && !same_result(a->second, b->second)))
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
    const fs::path staging = pack_internal::make_staging_dir(pack_internal::directory_path(dir));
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
            const bool batch = *rel.begin() == layout::batches("");
            // Files outside tasks/ and batches/ other than the campaign file are the user's (a
            // README, a report): this directory's copy stays, whatever the pack holds.
            if (task.empty() && !batch && rel != layout::campaign_copy("")) {
                summary.kept_here.push_back(rel.generic_string());
                continue;
            }
            const bool evolving =
                batch || (!task.empty() && state != here.state.end() && state->second != db::TaskState::done);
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
            if (state != db::TaskState::done || (before != here.state.end() && before->second == db::TaskState::done))
                continue;
            ++summary.tasks_finished;
            const fs::path run = layout::run_dir(layout::task_dir(fs::path(), id));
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
