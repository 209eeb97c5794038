// `silo campaign sync` and the Slurm part of `silo campaign status`: results from the task
// directories into the database, squeue / sacct about the rest, lost elements (slurm.hpp).

#include <map>
#include <ostream>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "campaign/format.hpp"
#include "campaign/integrity.hpp"
#include "campaign/layout.hpp"
#include "campaign/slurm.hpp"
#include "campaign/slurm_internal.hpp"
#include "campaign/slurm_notes.hpp"
#include "db/campaign_db.hpp"
#include "db/sqlite.hpp"
#include "engine/io/json_file.hpp"

namespace silo::campaign::slurm {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// Slurm's state of the elements that jobs.json lists as submitted: squeue (-t all also shows
// those that ended within MinJobAge), then sacct for the ones that left the queue.
struct QueueStates {
    bool known = true;                         // false: squeue could not be asked
    std::map<std::string, std::string> state;  // "job_index" (or "job" / "job_[a-b]") -> state
};

QueueStates query_queue(const json& jobs) {
    QueueStates r;
    std::set<std::string> job_ids;
    for (const auto& s : jobs["submissions"])
        for (const auto& [i, e] : s["elements"].items())
            if (e.value("state", "") == "submitted") job_ids.insert(s.at("job_id").get<std::string>());
    if (job_ids.empty()) return r;
    std::string list;
    for (const auto& j : job_ids) list += (list.empty() ? "" : ",") + j;
    const Captured q = run_program({"squeue", "-h", "-r", "-t", "all", "-o", "%i %T", "-j", list});
    // squeue fails ("Invalid job id specified") once every job has left.
    if (!q.started || (!q.ok() && q.err.find("Invalid job id") == std::string::npos)) r.known = false;
    std::istringstream lines(q.out);
    std::string id, state;
    while (lines >> id >> state) r.state[id] = state;
    const Captured a = run_program({"sacct", "-n", "-P", "-X", "-o", "JobID,State", "-j", list});
    if (a.ok()) {
        std::istringstream al(a.out);
        std::string line;
        while (std::getline(al, line)) {
            const auto bar = line.find('|');
            if (bar == std::string::npos) continue;
            const std::string jid = line.substr(0, bar);
            std::string st = line.substr(bar + 1);
            if (const auto sp = st.find(' '); sp != std::string::npos) st.resize(sp);  // "CANCELLED by 0"
            if (!r.state.count(jid)) r.state[jid] = st;
        }
    }
    return r;
}

// The state Slurm gives element `index` of `job`: its own line, the whole array's, or a
// non-expanded pending range.
std::string element_state(const QueueStates& q, const std::string& job, const std::string& index) {
    if (auto it = q.state.find(job + "_" + index); it != q.state.end()) return it->second;
    if (auto it = q.state.find(job); it != q.state.end()) return it->second;
    for (const auto& [id, st] : q.state)
        if (id.rfind(job + "_[", 0) == 0) return st;
    return q.known ? "gone from the queue" : "unknown (squeue unavailable)";
}

}  // namespace

void print_status(const fs::path& campaign_dir, std::ostream& out) {
    const fs::path dir = fs::absolute(campaign_dir).lexically_normal();
    if (!fs::exists(layout::jobs(dir))) return;
    const json jobs = load_jobs(dir);
    const QueueStates queue = query_queue(jobs);
    std::map<std::string, int> by_state;  // jobs.json state, or Slurm's for submitted elements
    std::vector<std::string> running;
    int total = 0;
    for (const auto& s : jobs["submissions"]) {
        const std::string job = s.at("job_id").get<std::string>();
        for (const auto& [index, e] : s["elements"].items()) {
            ++total;
            std::string st = e.value("state", "?");
            if (st == "submitted") {
                st = element_state(queue, job, array_index_of(index));
                const std::string task = e.value("task", "");
                const bool has_result = !campaign::layout::task_id_problem(task) &&
                                        fs::exists(layout::result(campaign::layout::task_dir(dir, task)));
                if (has_result) st += ", result waiting for sync";
                if (st == "RUNNING")
                    running.push_back("  " + job + "_" + array_index_of(index) + "  task " + printable(e.value("task", "?"), 80));
            } else {
                st = "synced: " + st;
            }
            ++by_state[st];
        }
    }
    out << "\nSlurm (" << jobs["submissions"].size() << " submission" << (jobs["submissions"].size() == 1 ? "" : "s")
        << ", " << total << " elements):";
    for (const auto& [st, n] : by_state) out << "\n  " << n << " " << st;
    out << "\n";
    if (!running.empty()) {
        out << "running in Slurm:\n";
        for (const auto& line : running) out << line << "\n";
    }
    if (by_state.count("gone from the queue"))
        out << "elements gone from the queue without a result: `silo campaign sync " << campaign_dir.string()
            << "` marks them lost, `submit` sends them again\n";
}

namespace {

// Slurm's states of a job that is not over.
bool active_in_slurm(const std::string& state) {
    static const std::set<std::string> active = {"PENDING", "RUNNING", "CONFIGURING", "COMPLETING", "REQUEUED",
                                                 "RESIZING", "SUSPENDED", "REQUEUE_HOLD", "REQUEUE_FED", "SIGNALING",
                                                 "STAGE_OUT", "RESV_DEL_HOLD"};
    return active.count(state) > 0;
}

// A pending task's result into the database, completed or failed as the local runner's workers
// do (same checks, the claim and the results in one transaction): whether it was recorded.
bool ingest_result(db::CampaignDb& db, const fs::path& dir, const db::Task& t, const json& r, SyncReport& report,
                   std::ostream& out) {
    db::ExternalResult external;
    external.worker = r.value("worker", std::string("slurm"));
    external.claim_kind = "slurm_ingest";
    external.claim_message = "result of Slurm job " + r.value("job", std::string("?"));
    // A result file is input: the artifact paths it names must lie inside the campaign.
    std::string refused;
    if (r.value("status", "") == "done") {
        external.output = output_from_json(r.at("output"));
        for (const db::Artifact& a : external.output->artifacts)
            if (const std::string why = campaign::artifact_path_problem(dir, a.path); !why.empty() && refused.empty())
                refused = "its result names the artifact '" + printable(a.path, 120) + "', which " + why;
    }
    if (!refused.empty()) external.output.reset();
    external.reason = refused.empty() ? r.value("reason", std::string("failed in Slurm")) : refused;
    const std::optional<db::TaskState> state = db.record_external(t.id, external);
    if (!state) return false;  // taken meanwhile (a local runner): left alone
    const std::string label = printable(t.params.value("label", ""), 160);
    if (*state == db::TaskState::done) {
        ++report.done;
        out << "done   " << label << " (" << t.id << ")\n";
    } else {
        ++report.failed;
        out << "failed " << label << " (" << t.id << "): " << printable(external.reason, 300) << "\n";
    }
    return true;
}

// 1. Results in task directories, whether or not jobs.json knows them; each recorded result is
// renamed to its ingested name.
void ingest_results(db::CampaignDb& db, const fs::path& dir, SyncReport& report, std::ostream& out) {
    for (const db::Task& t : db.tasks()) {
        if (campaign::layout::task_id_problem(t.id)) {
            out << "refused: task id '" << printable(t.id, 80) << "' is not a task id; nothing read for it\n";
            continue;
        }
        const fs::path task_dir = campaign::layout::task_dir(dir, t.id);
        // The worker's notes first: they tell what happened before its result.
        import_worker_notes(db, task_dir, t.id, out);
        const auto r = read_json_file(layout::result(task_dir));
        if (!r) continue;
        bool ingested = false;
        if (t.state == db::TaskState::pending)
            ingested = ingest_result(db, dir, t, *r, report, out);
        else if (t.state == db::TaskState::done || t.state == db::TaskState::failed)
            ingested = true;  // recorded already (an earlier sync stopped before the rename)
        if (ingested) {
            fs::rename(layout::result(task_dir), layout::ingested(task_dir));
            std::error_code ignored;
            fs::remove(layout::marker(task_dir), ignored);
        }
    }
}

// Slurm's entry for an element: its own, the whole array's while it is pending, or, where squeue
// shows a held array as a non-expanded "123_[0-4]", any entry of the job.
std::map<std::string, std::string>::const_iterator queue_entry(const std::map<std::string, std::string>& queue_state,
                                                               const std::string& job, const std::string& element) {
    auto q = queue_state.find(element);
    if (q == queue_state.end()) q = queue_state.find(job);
    if (q == queue_state.end()) {
        for (auto it = queue_state.begin(); it != queue_state.end(); ++it)
            if (it->first.rfind(job + "_[", 0) == 0) q = it;
    }
    return q;
}

// Marks an element that left Slurm without a result lost; its task is pending again.
void mark_lost(db::CampaignDb& db, json& e, const std::string& element, const std::string& task,
               const std::string& why, SyncReport& report, std::ostream& out) {
    e["state"] = "lost";
    e["slurm_state"] = why;
    ++report.lost;
    const std::string message = "Slurm job " + element + " ended without a result (" + why +
                                "); pending again, `silo campaign submit` sends it again and it resumes "
                                "from its checkpoints";
    db.log_event("slurm_lost", message, task);
    db.connection().prepare("UPDATE tasks SET error = ?1 WHERE id = ?2 AND state = 'pending'").bind_all(message, task).run();
    out << "lost   " << element << " (task " << task << "): " << why << "\n";
}

// 2. Elements still listed as submitted: done or failed by their task's state, in flight while
// Slurm lists them (or cannot be asked), else lost.
void update_elements(db::CampaignDb& db, json& jobs, const QueueStates& queue, SyncReport& report, std::ostream& out) {
    std::map<std::string, db::TaskState> state_of;
    for (const auto& t : db.tasks()) state_of[t.id] = t.state;
    for (auto& s : jobs["submissions"]) {
        const std::string job = s.at("job_id").get<std::string>();
        for (auto& [index, e] : s["elements"].items()) {
            if (e.value("state", "") != "submitted") continue;
            const std::string task = e.at("task").get<std::string>();
            const auto st = state_of.find(task);
            if (st != state_of.end() && st->second == db::TaskState::done) {
                e["state"] = "done";
                continue;
            }
            if (st != state_of.end() && st->second == db::TaskState::failed) {
                e["state"] = "failed";
                continue;
            }
            const std::string element = job + "_" + array_index_of(index);
            const auto q = queue_entry(queue.state, job, element);
            const bool pending_now = st != state_of.end() && st->second == db::TaskState::pending;
            if ((q != queue.state.end() && active_in_slurm(q->second)) || !queue.known) {
                ++report.in_flight;  // !queue.known: squeue unavailable, cannot tell
                continue;
            }
            if (!pending_now) continue;  // running under a local runner, say
            mark_lost(db, e, element, task, q != queue.state.end() ? q->second : std::string("gone from the queue"),
                      report, out);
        }
    }
}

}  // namespace

SyncReport sync(const fs::path& campaign_dir, std::ostream& out) {
    const fs::path dir = fs::absolute(campaign_dir).lexically_normal();
    if (!fs::exists(campaign::layout::database(dir)))
        throw std::runtime_error("no campaign in '" + dir.string() + "' (no campaign.db)");
    SyncReport report;
    json jobs = load_jobs(dir);
    // Ask Slurm first, read the results after: an element that is not in the queue any more and
    // has left no result then really ended without one.
    const QueueStates queue = query_queue(jobs);
    db::CampaignDb db = db::CampaignDb::open(campaign::layout::database(dir));
    ingest_results(db, dir, report, out);
    update_elements(db, jobs, queue, report, out);
    if (fs::exists(layout::jobs(dir))) save_jobs(dir, jobs);
    const db::StateCounts c = db.counts_by_state();
    out << "sync: " << report.done << " done, " << report.failed << " failed, " << report.in_flight
        << " in Slurm, " << report.lost << " lost; campaign: " << c.done << "/" << c.total() << " done, " << c.pending
        << " pending, " << c.failed << " failed\n";
    return report;
}

}  // namespace silo::campaign::slurm
