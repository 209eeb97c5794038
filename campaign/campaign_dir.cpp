#include "campaign/campaign_dir.hpp"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <map>
#include <optional>
#include <ostream>
#include <set>
#include <stdexcept>

#include <unistd.h>

#include "campaign/batch_joins.hpp"
#include "campaign/campaign_file.hpp"
#include "campaign/child_process.hpp"
#include "campaign/format.hpp"
#include "campaign/integrity.hpp"
#include "campaign/layout.hpp"
#include "campaign/resume_state.hpp"
#include "campaign/slurm.hpp"
#include "db/campaign_db.hpp"
#include "engine/core/names.hpp"
#include "engine/io/json_file.hpp"
#include "engine/version.hpp"

namespace silo::campaign {
namespace fs = std::filesystem;
using nlohmann::json;

void require_campaign_dir(const fs::path& dir) {
    if (!fs::exists(layout::database(dir)))
        throw std::runtime_error("no campaign in '" + dir.string() +
                                 "' (no campaign.db): create one with `silo campaign init CONFIG.json --dir " +
                                 dir.string() + "`");
    require_sound_database(layout::database(dir));
}

void require_writable(bool read_only, const fs::path& path, const std::string& command,
                      const std::string& what_it_writes) {
    if (!read_only) return;
    const bool database = path.filename() == layout::database(".").filename();
    throw std::runtime_error("'" + path.string() + "' cannot be written by this user (a read-only mount, or another " +
                             "user's files): `campaign " + command + "` " + what_it_writes +
                             (database ? "; `campaign status`, `export` and `silo report` read it as it is" : ""));
}

namespace {

// The nearest directory of `dir` and those above it that exists: where a new campaign's
// directories and database would be created.
fs::path nearest_existing(const fs::path& dir) {
    fs::path at = dir;
    while (!at.empty() && !fs::exists(at)) at = at.parent_path();
    return at.empty() ? fs::path(".") : at;
}

}  // namespace

InitReport init_campaign(const fs::path& campaign_file, const fs::path& dir, bool prune) {
    // Everything is checked before the first file is created.
    const CampaignPlan plan = load_campaign_file(campaign_file);
    InitReport report;
    report.name = plan.name;
    report.fills = plan.fills;
    report.discharges = plan.discharges;
    const bool has_db = fs::exists(layout::database(dir));
    if (!has_db && fs::exists(dir) && !(fs::is_directory(dir) && fs::is_empty(dir)))
        throw std::runtime_error("'" + dir.string() +
                                 "' exists and is not a campaign directory (no campaign.db): "
                                 "give a new or empty directory");
    if (has_db) require_sound_database(layout::database(dir));
    if (!has_db) {
        const fs::path parent = nearest_existing(dir);
        require_writable(::access(parent.c_str(), W_OK) != 0, parent, "init",
                         "creates " + layout::database(dir).string() + " there");
    }
    report.created = !has_db;
    fs::create_directories(dir);

    db::CampaignDb db = db::CampaignDb::open(layout::database(dir));
    require_writable(db.read_only(), layout::database(dir), "init", "records the planned tasks there");
    std::set<std::string> planned;
    for (const auto& t : plan.tasks) planned.insert(t.id);
    std::map<std::string, db::TaskState> existing;
    for (const db::Task& t : db.tasks()) existing[t.id] = t.state;
    for (const auto& [id, state] : existing) {
        if (!planned.count(id)) ++report.not_in_file;
        else if (state == db::TaskState::done) ++report.already_done;
    }
    report.added = db.upsert_tasks(plan.tasks);
    if (prune) {
        report.pruned = static_cast<int>(db.drop_unstarted(planned).size());
        report.not_in_file -= report.pruned;
    }
    db.set_campaign({plan.name, plan.source, kSiloVersion, host_name()});
    // Checked and renamed: a full disk must not leave half a copy in place of the whole one.
    write_json_atomically(layout::campaign_copy(dir), plan.source);
    return report;
}

int retry_failed_tasks(const fs::path& dir) {
    require_campaign_dir(dir);
    db::CampaignDb db = db::CampaignDb::open(layout::database(dir));
    require_writable(db.read_only(), layout::database(dir), "retry", "puts the failed tasks back to pending there");
    return db.retry_failed();
}

namespace {

std::string describe_point(const db::Task& t) {
    char text[128];
    if (t.kind == db::TaskKind::fill)
        std::snprintf(text, sizeof text, "%-9s %-10s %-8s %-8s %4lld", "fill", t.point.shape.c_str(), "", "",
                      static_cast<long long>(t.point.seed));
    else
        std::snprintf(text, sizeof text, "%-9s %-10s %-8g %-8g %4lld", "discharge", t.point.shape.c_str(),
                      t.point.orifice_mm, t.point.rotation_hz, static_cast<long long>(t.point.seed));
    return printable(text);
}

std::string progress_of(const fs::path& dir, const db::Task& t) {
    if (layout::task_id_problem(t.id)) return "not a task id: its directory is not read";
    if (t.state == db::TaskState::running) {
        // Claimed to join a running batch, not yet taken in (its progress, if any, is old).
        const auto batch =
            batch_joins::awaited_batch(dir / "batches", "../tasks/" + layout::run_dir_from_tasks_root(t.id));
        if (batch) return "waiting to join batch " + printable(*batch, 80);
    }
    std::ifstream in(layout::run_dir(layout::task_dir(dir, t.id)) / "progress.json");
    if (!in) return t.state == db::TaskState::running ? "starting" : "not started";
    json p;
    try {
        in >> p;
    } catch (const std::exception&) {
        return "?";
    }
    char text[160];
    if (t.kind == db::TaskKind::discharge)
        std::snprintf(text, sizeof text, "t %.2f/%.3g s, out %lld, Q %.1f g/s, ETA %s", p.value("simulated_time", 0.0),
                      p.value("max_time", 0.0), static_cast<long long>(p.value("exits", 0LL)),
                      1e3 * p.value("flow_rate_kg_s", 0.0), format_duration(p.value("eta_seconds", -1.0)).c_str());
    else
        std::snprintf(text, sizeof text, "t %.2f/%.3g s, ETA %s", p.value("simulated_time", 0.0),
                      p.value("max_time", 0.0), format_duration(p.value("eta_seconds", -1.0)).c_str());
    return text;
}

// "" when a pending task resumes from its newest checkpoint or starts as planned.
std::string resume_note(const fs::path& dir, const db::Task& t) {
    if (layout::task_id_problem(t.id)) return "";
    return resume_state(layout::run_dir(layout::task_dir(dir, t.id))).note();
}

// The columns that name a task in each list of print_status.
constexpr char kTaskColumns[] = "  id                kind      shape      D (mm)   f (Hz)   seed";

// Counts by kind and state, and a progress bar of all.
void print_counts(db::CampaignDb& db, std::ostream& out) {
    std::map<std::string, std::map<std::string, long long>> counts;
    {
        db::Statement q = db.connection().prepare("SELECT kind, state, COUNT(*) FROM tasks GROUP BY kind, state");
        while (q.step()) counts[q.get<std::string>(0)][q.get<std::string>(1)] = q.get<long long>(2);
    }
    const db::StateCounts all = db.counts_by_state();
    char line[200];
    std::snprintf(line, sizeof line, "%-10s %8s %8s %8s %8s %8s\n", "", "pending", "running", "done", "failed", "total");
    out << line;
    for (const char* kind : {"fill", "discharge"}) {
        auto& c = counts[kind];
        std::snprintf(line, sizeof line, "%-10s %8lld %8lld %8lld %8lld %8lld\n", kind, c["pending"], c["running"],
                      c["done"], c["failed"], c["pending"] + c["running"] + c["done"] + c["failed"]);
        out << line;
    }
    std::snprintf(line, sizeof line, "%-10s %8lld %8lld %8lld %8lld %8lld\n", "all", static_cast<long long>(all.pending),
                  static_cast<long long>(all.running), static_cast<long long>(all.done),
                  static_cast<long long>(all.failed), static_cast<long long>(all.total()));
    out << line << progress_bar(all.done, all.total()) << " " << all.done << "/" << all.total() << " done\n";
}

void print_running(db::CampaignDb& db, const fs::path& dir, std::ostream& out) {
    const auto now = db::Clock::now();
    auto running = db.tasks(db::TaskState::running);
    // A worker runs one task or one batch at a time: its running tasks are the batch's members
    // (those that joined it as others finished included), listed together.
    std::map<std::string, int> per_worker;
    for (const db::Task& t : running) ++per_worker[t.worker.value_or("?")];
    std::stable_sort(running.begin(), running.end(), [](const db::Task& a, const db::Task& b) {
        return a.worker.value_or("?") < b.worker.value_or("?");
    });
    if (running.empty()) return;
    out << "\nrunning:\n" << kTaskColumns << "  worker / heartbeat / progress\n";
    std::optional<std::string> last_worker;
    for (const db::Task& t : running) {
        const std::string w = t.worker.value_or("?");
        if (per_worker[w] > 1 && last_worker != w)
            out << "  batch of " << per_worker[w] << " runs in one process, by " << printable(w, 100) << ":\n";
        last_worker = w;
        const double age = t.heartbeat_at ? std::chrono::duration<double>(now - *t.heartbeat_at).count() : -1;
        const bool gone = t.worker && worker_is_dead_on_this_host(*t.worker);
        out << "  " << printable(t.id, 80) << "  " << describe_point(t) << "  "
            << printable(t.worker.value_or("?"), 100) << ", heartbeat " << format_duration(age) << " ago"
            << (gone ? " (worker gone: `run` resumes it)" : "") << ", " << progress_of(dir, t) << "\n";
    }
}

void print_failed(db::CampaignDb& db, const fs::path& dir, std::ostream& out) {
    const auto failed = db.tasks(db::TaskState::failed);
    if (failed.empty()) return;
    out << "\nfailed (`silo campaign retry " << dir.string() << " --failed` runs them again):\n"
        << kTaskColumns << "  attempts  reason\n";
    for (const db::Task& t : failed)
        out << "  " << printable(t.id, 80) << "  " << describe_point(t) << "  " << t.attempts << "/" << t.max_attempts
            << "  " << printable(t.error.value_or("?"), 300) << "\n";
}

// Pending tasks with an error: those paused ("paused: ..."), then those after an interruption or a
// failed attempt.
void print_interrupted(db::CampaignDb& db, const fs::path& dir, std::ostream& out) {
    std::vector<db::Task> retrying, paused;
    for (db::Task& t : db.tasks(db::TaskState::pending)) {
        if (t.error && t.error->rfind("paused:", 0) == 0) {
            paused.push_back(std::move(t));
        } else if (t.error) {
            retrying.push_back(std::move(t));
        }
    }
    if (!paused.empty()) {
        out << "\npaused (`silo campaign run " << dir.string()
            << "` continues them from their checkpoints, unless said otherwise):\n"
            << kTaskColumns << "  progress\n";
        for (const db::Task& t : paused) {
            // The checkpoint may be gone or damaged since (a copy that left it behind): then
            // the progress is not where the run goes on from.
            const std::string resume = resume_note(dir, t);
            out << "  " << printable(t.id, 80) << "  " << describe_point(t) << "  "
                << (resume.empty() ? progress_of(dir, t) : printable(resume, 300) + " (was at " + progress_of(dir, t) + ")")
                << "\n";
        }
    }
    if (!retrying.empty()) {
        out << "\npending after an interruption or a failed attempt:\n" << kTaskColumns << "  attempts  last error\n";
        for (const db::Task& t : retrying) {
            const std::string resume = resume_note(dir, t);
            out << "  " << printable(t.id, 80) << "  " << describe_point(t) << "  " << t.attempts << "/" << t.max_attempts << "  "
                << printable(*t.error, 300) << (resume.empty() ? "" : "; " + printable(resume, 300)) << "\n";
        }
    }
}

}  // namespace

void print_status(const fs::path& dir, std::ostream& out) {
    require_campaign_dir(dir);
    db::CampaignDb db = db::CampaignDb::open(layout::database(dir));
    const auto info = db.campaign();
    out << "campaign " << printable(info ? info->name : "?", 100) << " in " << dir.string();
    if (info) out << " (initialised " << db::to_iso8601(info->updated_at) << " by silo " << info->code_version << ")";
    out << "\n";
    print_counts(db, out);
    print_running(db, dir, out);
    print_failed(db, dir, out);
    print_interrupted(db, dir, out);
    slurm::print_status(dir, out);  // nothing unless the campaign was submitted to Slurm
}

void archive_run(const fs::path& task_dir, const std::string& prefix) {
    const fs::path run = layout::run_dir(task_dir);
    if (!fs::exists(run)) return;
    for (int k = 1;; ++k) {
        const fs::path to = task_dir / (prefix + "-" + std::to_string(k));
        if (!fs::exists(to)) {
            fs::rename(run, to);
            return;
        }
    }
}

}  // namespace silo::campaign
