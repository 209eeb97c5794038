#include "campaign/campaign_pack.hpp"

#include <archive.h>
#include <archive_entry.h>

#include <stdlib.h>
#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <cstdio>
#include <fstream>
#include <memory>
#include <set>
#include <stdexcept>
#include <system_error>
#include <vector>

#include "analysis/closed_field_sums.hpp"
#include "campaign/campaign_dir.hpp"
#include "campaign/campaign_pack_internal.hpp"
#include "campaign/layout.hpp"
#include "db/campaign_db.hpp"

namespace silo::campaign {
namespace fs = std::filesystem;

namespace {

using ArchivePtr = std::unique_ptr<archive, int (*)(archive*)>;

// libarchive's words and, where it has one, the system's reason ("Write error" alone does not say
// that the disk was full).
std::string archive_error(archive* a, const std::string& what) {
    const char* why = archive_error_string(a);
    std::string text = what + ": " + (why ? why : "unknown error");
    if (const int code = archive_errno(a); code > 0 && text.find(std::strerror(code)) == std::string::npos)
        text += " (" + std::string(std::strerror(code)) + ")";
    return text;
}

// What a file of the campaign directory is, for the summary; "" leaves it out of the pack.
struct TaskFacts {
    db::TaskKind kind;
    bool done;
};

// newest_checkpoints: the newest checkpoint of each run directory; copied_runs: the run
// directories whose newest checkpoint has its copy of the run file.
std::string role_of(const fs::path& rel, const std::map<std::string, TaskFacts>& tasks,
                    const std::set<fs::path>& newest_checkpoints, const std::set<fs::path>& copied_runs,
                    PackScope scope) {
    const bool with_outputs = scope == PackScope::with_outputs;
    const std::string name = rel.filename().string();
    if (name == "lock" || rel.extension() == ".tmp" || name.find("campaign.db-") == 0) return "";
    auto part = rel.begin();
    if (rel == "campaign.db") return "";  // packed from a consistent copy
    if (*part != "tasks") {
        // Continuing needs the campaign file and the batches' files; the rest (a report, notes)
        // stays with a state-only pack.
        const bool needed = rel == layout::campaign_copy("") || *part == layout::batches("");
        return scope == PackScope::state_only && !needed ? "" : "campaign files";
    }
    if (++part == rel.end()) return "";
    const auto task = tasks.find(part->string());
    if (++part == rel.end()) return "";
    const bool known = task != tasks.end();
    const bool done = known && task->second.done;
    const bool fill = known && task->second.kind == db::TaskKind::fill;
    const std::string dir = part->string();
    if (dir == "task.json" || dir == "simulate.log") return "task configs and logs";
    if (dir != layout::kRunDirName) return with_outputs ? "failed attempts" : "";  // failed-N/, unresumable-N/
    const bool in_checkpoints = rel.parent_path().filename() == "checkpoints";
    if (rel.extension() == ".ckpt") {
        if (name == "final_state.ckpt") return fill || with_outputs ? "final states" : "";
        if (with_outputs) return "checkpoints";
        return !done && newest_checkpoints.count(rel) ? "checkpoints" : "";
    }
    if (in_checkpoints && rel.extension() == analysis::kClosedSumsExtension) {
        // The in-run analysis's sums that its checkpoints list rather than hold: a resume needs them.
        if (with_outputs) return "checkpoints";
        return !done ? "checkpoints" : "";
    }
    if (in_checkpoints && rel.extension() == ".h5") {
        // The run file as it was at that checkpoint: a resume starts from this copy.
        if (with_outputs) return "run files";
        return !done && newest_checkpoints.count(fs::path(rel).replace_extension(".ckpt")) ? "run files" : "";
    }
    if (name == "run.h5" || name == "run.xdmf") {
        // A paused run resumes from its checkpoint's copy of the run file; the live file is needed
        // only where no checkpoint has one.
        if (with_outputs) return "run files";
        return done || (name == "run.h5" && copied_runs.count(rel.parent_path())) ? "" : "run files";
    }
    // A state-only pack leaves the finished tasks' outputs where they are (docs/campaign.md).
    return scope == PackScope::state_only && done ? "" : "results and analysis";
}

void add_file(archive* a, const fs::path& source, const std::string& name) {
    std::ifstream in(source, std::ios::binary);
    if (!in) throw std::runtime_error("cannot read " + source.string());
    const std::uintmax_t size = fs::file_size(source);
    archive_entry* e = archive_entry_new();
    archive_entry_set_pathname(e, name.c_str());
    archive_entry_set_size(e, static_cast<la_int64_t>(size));
    archive_entry_set_filetype(e, AE_IFREG);
    archive_entry_set_perm(e, 0644);
    const int header = archive_write_header(a, e);
    archive_entry_free(e);
    if (header != ARCHIVE_OK) throw std::runtime_error(archive_error(a, "cannot add " + name));
    std::vector<char> buf(1 << 20);
    std::uintmax_t left = size;
    while (left > 0 && in) {
        in.read(buf.data(), static_cast<std::streamsize>(std::min<std::uintmax_t>(buf.size(), left)));
        const std::streamsize got = in.gcount();
        if (got <= 0) break;
        if (archive_write_data(a, buf.data(), static_cast<std::size_t>(got)) != got)
            throw std::runtime_error(archive_error(a, "cannot write " + name));
        left -= static_cast<std::uintmax_t>(got);
    }
    if (left != 0) throw std::runtime_error(source.string() + " changed while it was packed");
}

// A path from an archive, made safe: relative, normal components only, inside the target.
fs::path safe_member(const char* raw) {
    if (!raw || !*raw) throw std::invalid_argument("an entry without a name");
    const std::string text = raw;
    const fs::path p(text);
    if (p.is_absolute() || text.find('\\') != std::string::npos)
        throw std::invalid_argument("entry '" + text.substr(0, 120) + "' is not a relative path");
    fs::path clean;
    for (const fs::path& c : p) {
        const std::string s = c.string();
        if (s.empty() || s == ".") continue;
        if (s == "..") throw std::invalid_argument("entry '" + text.substr(0, 120) + "' leaves the directory");
        for (const unsigned char ch : s)
            if (ch < 0x20 || ch == 0x7f) throw std::invalid_argument("entry with a control character in its name");
        clean /= c;
    }
    if (clean.empty()) throw std::invalid_argument("entry '" + text.substr(0, 120) + "' names no file");
    return clean;
}

}  // namespace

std::string format_size(std::uintmax_t bytes) {
    char text[32];
    if (bytes < 10000) {
        std::snprintf(text, sizeof text, "%ju B", bytes);
    } else if (bytes < 10000000) {
        std::snprintf(text, sizeof text, "%.1f kB", bytes / 1e3);
    } else {
        std::snprintf(text, sizeof text, "%.1f MB", bytes / 1e6);
    }
    return text;
}

PackSummary pack_campaign(const fs::path& dir, const fs::path& out, PackScope scope) {
    require_campaign_dir(dir);
    if (fs::exists(out)) throw std::invalid_argument("--out " + out.string() + ": exists; nothing is overwritten");
    if (out.extension() != ".zst") throw std::invalid_argument("--out " + out.string() + ": must end in .tar.zst");
    std::map<std::string, TaskFacts> tasks;
    const fs::path snapshot = out.string() + ".db.tmp";
    {
        db::CampaignDb db = db::CampaignDb::open(layout::database(dir));
        int running = 0;
        for (const db::Task& t : db.tasks()) {
            tasks[t.id] = {t.kind, t.state == db::TaskState::done};
            running += t.state == db::TaskState::running;
        }
        if (running > 0)
            throw std::invalid_argument(std::to_string(running) + " tasks are running: stop `silo campaign run` (or let "
                                        "`run --for` end) before packing");
        fs::remove(snapshot);
        try {
            db::Statement copy = db.connection().prepare("VACUUM INTO ?");
            copy.bind(1, snapshot.string());
            copy.step();
        } catch (...) {
            // A full disk stops the copy half-way: nothing of it is left beside --out.
            std::error_code ignored;
            fs::remove(snapshot, ignored);
            throw;
        }
    }
    // The newest checkpoint of every run directory (names sort by step).
    std::set<fs::path> newest;
    std::map<fs::path, fs::path> newest_in;
    std::vector<fs::path> files;
    for (auto it = fs::recursive_directory_iterator(dir); it != fs::recursive_directory_iterator(); ++it) {
        if (it->is_symlink() || !it->is_regular_file()) continue;
        const fs::path rel = fs::relative(it->path(), dir);
        files.push_back(rel);
        if (rel.extension() == ".ckpt" && rel.parent_path().filename() == "checkpoints") {
            fs::path& best = newest_in[rel.parent_path()];
            if (best.empty() || rel.filename() > best.filename()) best = rel;
        }
    }
    std::set<fs::path> copied;
    for (const auto& [folder, file] : newest_in) {
        newest.insert(file);
        if (fs::exists(dir / fs::path(file).replace_extension(".h5"))) copied.insert(folder.parent_path());
    }
    std::sort(files.begin(), files.end());

    PackSummary summary;
    const fs::path tmp = out.string() + ".tmp";
    try {
        ArchivePtr a(archive_write_new(), archive_write_free);
        if (archive_write_add_filter_zstd(a.get()) != ARCHIVE_OK || archive_write_set_format_pax_restricted(a.get()) != ARCHIVE_OK ||
            archive_write_open_filename(a.get(), tmp.c_str()) != ARCHIVE_OK)
            throw std::runtime_error(archive_error(a.get(), "cannot write " + tmp.string()));
        add_file(a.get(), snapshot, "campaign.db");
        summary.bytes_by_role["database"] += fs::file_size(snapshot);
        ++summary.files_by_role["database"];
        for (const fs::path& rel : files) {
            const std::string role = role_of(rel, tasks, newest, copied, scope);
            if (role.empty()) continue;
            add_file(a.get(), dir / rel, rel.generic_string());
            summary.bytes_by_role[role] += fs::file_size(dir / rel);
            ++summary.files_by_role[role];
        }
        if (archive_write_close(a.get()) != ARCHIVE_OK) throw std::runtime_error(archive_error(a.get(), "cannot finish " + tmp.string()));
    } catch (...) {
        std::error_code ignored;
        fs::remove(tmp, ignored);
        fs::remove(snapshot, ignored);
        throw;
    }
    fs::remove(snapshot);
    fs::rename(tmp, out);
    summary.packed_bytes = fs::file_size(out);
    return summary;
}

namespace {

fs::path unpack_target(const fs::path& given_dir) {
    const fs::path dir = pack_internal::directory_path(given_dir);
    if (dir.filename().empty() || dir == dir.root_path())
        throw std::invalid_argument("--dir " + given_dir.string() + ": not a directory name");
    if (fs::exists(dir) && !(fs::is_directory(dir) && fs::is_empty(dir)))
        throw std::invalid_argument("--dir " + given_dir.string() + ": exists and is not empty; nothing is overwritten");
    return dir;
}

}  // namespace

fs::path pack_internal::directory_path(const fs::path& given) {
    fs::path dir = fs::absolute(given).lexically_normal();
    while (!dir.has_filename() && dir.has_parent_path() && dir != dir.parent_path()) dir = dir.parent_path();
    return dir;
}

// The staging directory is this unpack's own: created exclusively under a fresh name, so that
// a directory of the user's (or of another unpack to the same place) is never touched.
fs::path pack_internal::make_staging_dir(const fs::path& dir) {
    const fs::path parent = dir.parent_path();
    fs::create_directories(parent);
    std::string pattern =
        (parent / std::string(".").append(dir.filename().string()).append(".unpacking-XXXXXX")).string();
    if (!::mkdtemp(pattern.data()))
        throw std::runtime_error("cannot create a staging directory in " + parent.string() + ": " + std::strerror(errno));
    const fs::path staging = pattern;
    // mkdtemp makes it 0700; the campaign directory gets the mode any new directory gets.
    const mode_t mask = ::umask(0);
    ::umask(mask);
    ::chmod(staging.c_str(), 0777 & ~mask);
    return staging;
}

namespace {

// How much an archive may unpack to, what it has so far, and the refusal once it is more.
struct UnpackBudget {
    const fs::path& file;
    std::uintmax_t limit;
    std::uintmax_t archive_bytes;
    std::uintmax_t written = 0;

    std::invalid_argument too_big(const std::string& at) const {
        return std::invalid_argument(file.string() + " unpacks to more than " + format_size(limit) + " (at " + at +
                                     "; the archive is " + format_size(archive_bytes) +
                                     "): refused, nothing is kept; --max-size MIB allows more");
    }
};

// One plain file of the archive to `target`, its bytes counted against the budget.
void extract_file(archive* a, archive_entry* e, const fs::path& rel, const fs::path& target, UnpackBudget& budget,
                  std::vector<char>& buf) {
    // The declared size is checked before anything of the entry is written, the bytes as they come.
    const la_int64_t declared = archive_entry_size_is_set(e) ? archive_entry_size(e) : 0;
    if (declared < 0 || budget.written + static_cast<std::uintmax_t>(declared) > budget.limit)
        throw budget.too_big(rel.string());
    fs::create_directories(target.parent_path());
    std::ofstream o(target, std::ios::binary);
    la_ssize_t got;
    while ((got = archive_read_data(a, buf.data(), buf.size())) > 0) {
        budget.written += static_cast<std::uintmax_t>(got);
        if (budget.written > budget.limit) throw budget.too_big(rel.string());
        o.write(buf.data(), got);
    }
    if (got < 0) throw std::invalid_argument(archive_error(a, budget.file.string() + " is damaged at " + rel.string()));
    o.close();
    // The system's reason (a full disk: "No space left on device") decides the exit code.
    if (!o) throw std::runtime_error("cannot write " + target.string() + ": " + std::strerror(errno));
}

// The archive's members into `staging`: directories and plain files only, each once. Returns
// the number of files.
int extract_members(const fs::path& file, const fs::path& staging, UnpackBudget& budget) {
    ArchivePtr a(archive_read_new(), archive_read_free);
    archive_read_support_filter_zstd(a.get());
    archive_read_support_format_tar(a.get());
    if (archive_read_open_filename(a.get(), file.c_str(), 1 << 16) != ARCHIVE_OK)
        throw std::invalid_argument(archive_error(a.get(), file.string() + " is not a campaign pack"));
    archive_entry* e = nullptr;
    int r;
    std::vector<char> buf(1 << 20);
    int count = 0;
    while ((r = archive_read_next_header(a.get(), &e)) == ARCHIVE_OK) {
        const fs::path rel = safe_member(archive_entry_pathname(e));
        const fs::path target = staging / rel;
        const auto type = archive_entry_filetype(e);
        if (type == AE_IFDIR) {
            fs::create_directories(target);
            continue;
        }
        if (type != AE_IFREG || archive_entry_hardlink(e) || archive_entry_symlink(e))
            throw std::invalid_argument("entry '" + rel.string() + "' is not a plain file");
        if (fs::exists(target)) throw std::invalid_argument("entry '" + rel.string() + "' appears twice");
        extract_file(a.get(), e, rel, target, budget, buf);
        ++count;
    }
    if (r != ARCHIVE_EOF) throw std::invalid_argument(archive_error(a.get(), file.string() + " is damaged"));
    return count;
}

}  // namespace

int pack_internal::extract_pack(const fs::path& file, const fs::path& staging, std::uintmax_t max_bytes) {
    if (!fs::is_regular_file(file)) throw std::invalid_argument(file.string() + ": no such file");
    const std::uintmax_t archive_bytes = fs::file_size(file);
    UnpackBudget budget{
        file, max_bytes > 0 ? max_bytes : std::max<std::uintmax_t>(kUnpackFloorBytes, kUnpackRatio * archive_bytes),
        archive_bytes};
    return extract_members(file, staging, budget);
}

int unpack_campaign(const fs::path& file, const fs::path& given_dir, std::uintmax_t max_bytes) {
    if (!fs::is_regular_file(file)) throw std::invalid_argument(file.string() + ": no such file");
    const fs::path dir = unpack_target(given_dir);
    const fs::path staging = pack_internal::make_staging_dir(dir);
    std::error_code ignored;
    try {
        const int count = pack_internal::extract_pack(file, staging, max_bytes);
        require_campaign_dir(staging);
        db::CampaignDb::open(layout::database(staging));  // a sound database, or the archive is refused
        if (fs::exists(dir)) fs::remove(dir);  // empty, checked above (a non-empty one throws)
        fs::rename(staging, dir);
        return count;
    } catch (const fs::filesystem_error& e) {
        fs::remove_all(staging, ignored);
        throw std::runtime_error("cannot unpack into " + dir.string() + ": " + e.code().message() +
                                 " (the directory was taken meanwhile, or the disk is full); nothing is kept");
    } catch (...) {
        fs::remove_all(staging, ignored);
        throw;
    }
}

}  // namespace silo::campaign
