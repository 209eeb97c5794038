// The campaign database: the one place where a campaign's tasks, their states and their results
// live. Several worker processes share one file; every state change is one BEGIN IMMEDIATE
// transaction, so a task is claimed by exactly one worker, and a task is either done with all its
// results or not done. docs/database.md describes the schema and the guarantees.
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <iosfwd>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "db/campaign_point.hpp"
#include "db/sqlite.hpp"
#include "db/timestamp.hpp"

namespace silo::db {

enum class TaskKind { fill, discharge };
// pending -> running (claim_next) -> done (complete)
//                                 -> pending (fail with attempts left, requeue_stale)
//                                 -> failed (fail with no attempts left) -> pending (retry_failed)
enum class TaskState { pending, running, done, failed };
// Which runnable task claim_next offers first, after the fills (each unlocks many discharges).
enum class ClaimOrder {
    oldest,            // the order the tasks were added in: the campaign file's blocks
    fewest_particles,  // fewer grains (params.run.particles.count) first, then the oldest: the
                       // cheaper runs finish first, so a slot of device time ends whole points
};

std::string_view to_string(TaskKind kind);
std::string_view to_string(TaskState state);
TaskKind task_kind_from_string(std::string_view text);     // throws std::invalid_argument
TaskState task_state_from_string(std::string_view text);   // throws std::invalid_argument

struct CampaignInfo {
    std::string name;
    nlohmann::json config;  // the campaign file as given
    std::string code_version;
    std::string host;
    TimePoint created_at{};  // read back only; set_campaign uses the clock
    TimePoint updated_at{};
};

// What the campaign expansion produces for one task.
struct TaskSpec {
    std::string id;  // stable, derived by the caller from the resolved parameters
    TaskKind kind = TaskKind::discharge;
    nlohmann::json params = nlohmann::json::object();  // the resolved parameters
    CampaignPoint point;  // a fill's D and f are stored as NULL: it has neither
    std::optional<std::string> depends_on;  // id of the task that must be done first (the fill)
    int max_attempts = 3;
    std::optional<std::string> run_dir;  // relative to the campaign directory
};

// A task as stored, with its progress.
struct Task : TaskSpec {
    TaskState state = TaskState::pending;
    int attempts = 0;  // claims so far, not counting attempts lost to dead workers
    TimePoint created_at{};
    std::optional<TimePoint> started_at;
    std::optional<TimePoint> finished_at;
    std::optional<TimePoint> heartbeat_at;
    std::optional<std::string> worker;  // holder while running, else the last holder
    std::optional<std::string> error;   // reason of the last failure or interruption
};

// The numbers of one finished run. Everything is optional: a fill has no flow rate.
struct ResultRecord {
    std::optional<double> q_kg_s;
    std::optional<double> q_err_kg_s;
    std::optional<double> q_particles_s;
    std::optional<double> window_begin;   // stationary window, simulated seconds
    std::optional<double> window_end;
    std::optional<double> excluded_time;  // seconds cut out as clogs
    std::optional<int64_t> clog_count;
    std::optional<double> flowing_fraction;
    std::optional<int64_t> exits;
    std::optional<std::string> classification;
    std::optional<double> wall_time_s;
    std::optional<double> particle_steps_per_s;
    nlohmann::json json = nlohmann::json::object();  // anything else worth keeping
};

struct OrificeAverage {
    std::string quantity;  // phi, v_z, p_k, O_rr, O_tt, O_zz, S, ...
    double value = 0.0;
    std::optional<double> error;
};

struct AeffPoint {
    double z_over_d = 0.0;
    double a_eff_over_g = 0.0;
    int64_t count = 0;
};

struct Artifact {
    std::string kind;  // checkpoint, exit_log, snapshots, ...
    std::string path;  // relative to the campaign directory
    int64_t size_bytes = 0;
    std::string sha256;  // lower-case hex
};

// Everything complete() records for one task, in one transaction.
struct TaskOutput {
    ResultRecord result;
    std::vector<OrificeAverage> orifice_averages;
    std::vector<AeffPoint> aeff_profile;
    std::vector<Artifact> artifacts;
};

struct ResultRow {
    Task task;
    ResultRecord result;
};

struct StateCounts {
    int64_t pending = 0, running = 0, done = 0, failed = 0;
    int64_t total() const { return pending + running + done + failed; }
};

struct Event {
    int64_t id = 0;
    TimePoint at{};
    std::optional<std::string> task_id;
    std::optional<std::string> worker;
    std::string kind;
    std::string message;
};

// A task's result computed where the database is never opened (a Slurm element, docs/slurm.md),
// for CampaignDb::record_external.
struct ExternalResult {
    std::string worker;                     // who computed it (a Slurm element's synthetic worker id)
    std::string claim_kind, claim_message;  // the event of its claim ("slurm_ingest", ...)
    std::optional<TaskOutput> output;       // done; nullopt: failed with `reason`
    std::string reason;
};

enum class ExportFormat { csv, json };
ExportFormat export_format_from_string(std::string_view text);  // "csv" | "json"

struct CampaignDbOptions {
    ConnectionOptions connection;
    std::function<TimePoint()> clock = [] { return Clock::now(); };  // replaceable in tests
};

class CampaignDb {
public:
    // Opens the file, creating it if needed, and brings its schema up to date.
    static CampaignDb open(const std::filesystem::path& path, CampaignDbOptions options = {});

    CampaignDb(CampaignDb&&) noexcept = default;
    CampaignDb& operator=(CampaignDb&&) noexcept = default;

    // Creates or replaces the campaign row (keeping its created_at).
    void set_campaign(const CampaignInfo& info);
    std::optional<CampaignInfo> campaign();

    // Inserts the tasks whose id is new; existing tasks are left exactly as they are (finished
    // work is never overwritten). Returns how many were new. Throws if an existing id comes with
    // different kind or parameters: the id function would be broken, and reusing the old
    // results would be wrong.
    int upsert_tasks(const std::vector<TaskSpec>& specs);

    // Atomically takes the next runnable task: pending, its dependency done, of `kind` if
    // given; fills first (each unlocks many discharges), then in `order`. The task becomes
    // running under `worker` with attempts + 1. `worker` must be unique per process (for
    // example host:pid:start time) so a restarted worker is never taken for its predecessor.
    // With `accept`, the first runnable task in that order that `accept` takes (a batch
    // collects runs that can share one process); `accept` runs inside the write transaction.
    std::optional<Task> claim_next(const std::string& worker, std::optional<TaskKind> kind = std::nullopt,
                                   const std::function<bool(const Task&)>& accept = nullptr,
                                   ClaimOrder order = ClaimOrder::oldest);

    // Refreshes the heartbeat. False: the task is no longer running under this worker (it was
    // requeued as stale), and the worker must stop working on it.
    bool heartbeat(const std::string& task_id, const std::string& worker);

    // Records all results and marks the task done, in one transaction. Returns false, writing
    // nothing but an event, if the task is not running under `worker`.
    bool complete(const std::string& task_id, const std::string& worker, const TaskOutput& output);

    // Records a failed attempt: back to pending while attempts < max_attempts, else failed.
    // Returns the new state, or nullopt (nothing changed) if the task is not running under
    // `worker`.
    std::optional<TaskState> fail(const std::string& task_id, const std::string& worker,
                                  const std::string& reason);

    // A pending task's result from elsewhere, recorded as claim_next and then complete (or
    // fail) would record it, in one transaction: claimed by result.worker (one attempt), then
    // done with its output or failed with its reason. A disk that fills on the way leaves the
    // task pending, never claimed without its result. Returns the new state, or nullopt
    // (nothing written) if the task is not pending.
    std::optional<TaskState> record_external(const std::string& task_id, const ExternalResult& result);

    // Running tasks whose heartbeat is older than `older_than` go back to pending: their worker
    // died (kill -9, reboot). The lost attempt is not counted against max_attempts: the death of
    // a worker says nothing about the task. Returns the ids requeued.
    std::vector<std::string> requeue_stale(Clock::duration older_than);

    // Failed tasks go back to pending with attempts reset. Returns how many.
    int retry_failed();

    // Removes the tasks that never started (pending, no attempt, never claimed) whose ids are not
    // in `keep`, except a fill that a remaining task depends on. For `campaign init --prune`: a
    // campaign file that replaces runs not yet made. Returns the ids removed.
    std::vector<std::string> drop_unstarted(const std::set<std::string>& keep);

    StateCounts counts_by_state();
    std::vector<Task> tasks(std::optional<TaskState> state = std::nullopt);  // oldest first
    std::optional<Task> task(const std::string& id);
    std::vector<ResultRow> results();  // every finished task, by kind, shape, L/d, D, f, seed
    std::vector<OrificeAverage> orifice_averages(const std::string& task_id);
    std::vector<AeffPoint> aeff_profile(const std::string& task_id);  // by z/D
    std::vector<Artifact> artifacts(const std::string& task_id);

    void log_event(std::string_view kind, std::string_view message,
                   const std::optional<std::string>& task_id = std::nullopt,
                   const std::optional<std::string>& worker = std::nullopt);
    std::vector<Event> events(const std::optional<std::string>& task_id = std::nullopt);
    // Events written down elsewhere (a Slurm worker's notes), each with its own time and
    // worker, in one transaction. One the log holds already (same time, task, worker, kind and
    // message) is not added again: the same notes read twice are in the log once. Returns how
    // many were added.
    int import_events(const std::vector<Event>& events);

    // PRAGMA integrity_check and PRAGMA foreign_key_check both clean.
    bool integrity_ok();
    // What PRAGMA quick_check (thorough = false: the b-trees and records, in a fraction of the
    // time) or integrity_check plus foreign_key_check (thorough) find; empty when clean.
    std::vector<std::string> integrity_problems(bool thorough, int limit = 20);

    // Writes a table or view (see exportable_tables) as CSV (RFC 4180 quoting, a header row,
    // empty field for NULL) or as a JSON array of objects (JSON columns embedded as JSON).
    void export_table(std::string_view table, ExportFormat format, std::ostream& out);
    std::vector<std::string> exportable_tables();

    // Called with the operation's name ("complete", "claim_next", ...) after all its writes and
    // just before COMMIT. For tests of crashes and rollbacks: throw to abort the transaction,
    // or _exit() to die holding it.
    void set_fault_hook(std::function<void(std::string_view operation)> hook);

    // The raw connection, for queries this class does not cover. Not synchronised with the
    // other methods: do not share it between threads.
    Connection& connection() { return connection_; }
    const std::filesystem::path& path() const { return path_; }
    // Opened for reading only: the file or its directory cannot be written by this user.
    bool read_only() const { return options_.connection.read_only; }

private:
    CampaignDb(std::filesystem::path path, Connection connection, CampaignDbOptions options);
    std::string now_text() const;
    void before_commit(std::string_view operation);
    void insert_event(std::string_view kind, std::string_view message,
                      const std::optional<std::string>& task_id,
                      const std::optional<std::string>& worker);
    // complete's and fail's writes, inside the caller's transaction.
    void write_output(const std::string& task_id, const std::string& worker, const TaskOutput& output);
    TaskState write_failure(const std::string& task_id, const std::string& worker, int attempts, int max_attempts,
                            const std::string& reason);

    std::filesystem::path path_;
    Connection connection_;
    CampaignDbOptions options_;
    std::function<void(std::string_view)> fault_hook_;
    // One connection must not run two transactions at once: threads of one process sharing a
    // CampaignDb take turns. (Separate processes are serialised by SQLite's own locks.)
    std::unique_ptr<std::mutex> mutex_ = std::make_unique<std::mutex>();
};

// Describes a file of a run for complete(): its size and SHA-256, with its path relative to
// the campaign directory. Do this before complete(), outside the transaction: hashing a large
// file while holding the write lock would stall every other worker.
Artifact describe_artifact(std::string kind, const std::filesystem::path& campaign_dir,
                           const std::filesystem::path& relative_path);

// Throws std::runtime_error naming the file unless it exists and starts with SQLite's header:
// a zero-byte or foreign file is an error and is never initialised as a new database (opening
// would make it one). Call it before opening an existing campaign's database.
void check_database_file(const std::filesystem::path& path);

// One CSV field, quoted when it holds a comma, a quote, CR or LF (quotes doubled); text that a
// spreadsheet would run as a formula (starting with = + - @, tab or CR) quoted behind a '.
std::string csv_field(std::string_view text);

}  // namespace silo::db
