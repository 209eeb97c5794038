// `silo campaign init|run|status|retry|export`: whole campaigns (docs/campaign.md).
#include <signal.h>
#include <unistd.h>

#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <thread>

#include "app/commands.hpp"
#include "app/output_file.hpp"
#include "campaign/campaign_dir.hpp"
#include "campaign/campaign_file.hpp"
#include "campaign/campaign_merge.hpp"
#include "campaign/campaign_pack.hpp"
#include "campaign/devices.hpp"
#include "campaign/integrity.hpp"
#include "campaign/layout.hpp"
#include "campaign/runner.hpp"
#include "campaign/slurm.hpp"  // Slurm scale-out (issue 7)
#include "db/campaign_db.hpp"
#include "db/disk_full.hpp"
#include "engine/core/backend.hpp"
#include "engine/core/names.hpp"
#include "engine/io/json_file.hpp"

namespace silo::cli {
namespace {

namespace fs = std::filesystem;

// A write that found no space (db::is_disk_full) is nobody's bad input: one line saying so, and
// the exit code of a pause, 3, as `campaign run` ends on a full disk.
int report_full_disk(const std::exception& e) {
    std::cerr << "silo: paused: the disk is full (" << printable(e.what(), 300)
              << "); what was not written is written again once there is room: free space and run the command again\n";
    return 3;
}

// Every failure of a campaign command is a message for people on stderr; the exit code says
// what kind: 1 the work did not all succeed, 2 bad input (a file, a directory, an option), 3 a
// full disk.
int report_bad_input(const std::exception& error) {
    if (db::is_disk_full(error)) return report_full_disk(error);
    std::string text = error.what();
    std::size_t begin = 0;
    while (begin <= text.size()) {
        const auto end = text.find('\n', begin);
        std::cerr << "silo: " << printable(text.substr(begin, end == std::string::npos ? end : end - begin)) << "\n";
        if (end == std::string::npos) break;
        begin = end + 1;
    }
    return 2;
}

struct InitArgs {
    std::string config, dir;
    bool prune = false;
};

int run_init(const InitArgs& args) {
    try {
        const campaign::InitReport r = campaign::init_campaign(args.config, args.dir, args.prune);
        std::cout << (r.created ? "created" : "updated") << " campaign " << r.name << " in " << args.dir << ": "
                  << r.fills + r.discharges << " tasks (" << r.fills << " fills, " << r.discharges << " discharges), "
                  << r.added << " new, " << r.already_done << " already done\n";
        if (r.pruned > 0)
            std::cout << "pruned: " << r.pruned << " tasks that the file no longer makes and that never started\n";
        if (r.not_in_file > 0)
            std::cout << "note: " << r.not_in_file
                      << " tasks in the database are not made by this file (from an earlier version of it); "
                         "they are kept, and `silo campaign run` still runs those not done\n";
        std::cout << "next: silo campaign run " << args.dir << "\n";
        return 0;
    } catch (const std::exception& e) {
        return report_bad_input(e);
    }
}

struct RunArgs {
    std::string dir;
    int workers = 0;
    int threads = 0;
    int batch_size = 0;
    bool fixed_batches = false;
    std::string order = "campaign";
    int max_tasks = 0;
    std::string backend = "cpu";
    std::string gpus;
    double stale_after = 120;
    double heartbeat = 5;
    std::string display = "auto";
    std::optional<std::string> for_duration;  // --for: wall budget (given empty: refused)
};

void on_stop_signal(int) { campaign::request_runner_stop(); }

constexpr int kDefaultGpuBatch = 16;

// The GPUs of --gpus / --backend cuda (or fake ones a test sets up), and one worker per GPU,
// else one, unless --workers says; a worker's child uses the cores left to it.
void choose_devices_and_workers(const RunArgs& args, campaign::RunnerOptions& options) {
    if (!args.gpus.empty() || args.backend == "cuda") {
        const campaign::VisibleDevices visible = campaign::visible_devices();
        if (args.backend != "cuda" && !visible.fake)
            throw std::invalid_argument("--gpus " + args.gpus + " needs --backend cuda");
        options.devices = campaign::parse_gpu_list(args.gpus.empty() ? "all" : args.gpus, visible);
        options.fake_devices = visible.fake;
    }
    options.workers =
        args.workers > 0 ? args.workers : (options.devices.empty() ? 1 : static_cast<int>(options.devices.size()));
    const int cores = std::max(1u, std::thread::hardware_concurrency());
    // Each worker runs a `silo simulate` child: more than a few per core (or GPU) only
    // thrash, and hundreds exhaust the threads and processes a user may start.
    const int most_workers = std::max(4 * cores, static_cast<int>(options.devices.size()));
    if (options.workers > most_workers)
        throw std::invalid_argument("--workers " + std::to_string(options.workers) + ": at most " +
                                    std::to_string(most_workers) + " on this machine (4 per core)");
    options.threads_per_task = args.threads > 0 ? args.threads : std::max(1, cores / options.workers);
}

// The runner's options from the command line; throws on bad input.
campaign::RunnerOptions runner_options(const RunArgs& args) {
    campaign::RunnerOptions options;
    campaign::require_campaign_dir(args.dir);
    options.campaign_dir = args.dir;
    // The children run the very binary of the runner, found through /proc/self/exe even if
    // the file was rebuilt or replaced meanwhile: all tasks of one runner run the same code.
    options.simulate_executable = "/proc/self/exe";
    options.backend = args.backend;
    choose_devices_and_workers(args, options);
    // One 10k-particle run leaves a GPU mostly idle: batch there by default (docs/performance.md).
    options.batch_size = args.batch_size > 0 ? args.batch_size : (args.backend == "cuda" ? kDefaultGpuBatch : 1);
    options.refill_batches = !args.fixed_batches;
    options.claim_order = args.order == "fewest-grains" ? db::ClaimOrder::fewest_particles : db::ClaimOrder::oldest;
    options.max_tasks = args.max_tasks;
    if (args.for_duration) options.wall_budget = campaign::parse_duration(*args.for_duration);
    options.heartbeat_interval = std::chrono::milliseconds(static_cast<long long>(1000 * args.heartbeat));
    options.stale_after = std::chrono::milliseconds(static_cast<long long>(1000 * args.stale_after));
    using D = campaign::RunnerOptions::Display;
    options.display = args.display == "live"    ? D::live
                      : args.display == "lines" ? D::lines
                      : args.display == "none"  ? D::none
                                                : D::automatic;
    return options;
}

// The runner, with SIGINT, SIGTERM and SIGHUP asking it to stop (checkpointing its tasks) while
// it runs. Nullopt (after saying why, and the exit code in `failed`) when the runner could not run.
std::optional<campaign::RunnerReport> run_until_stopped(const campaign::RunnerOptions& options, int& failed) {
    struct sigaction action {};
    action.sa_handler = on_stop_signal;
    sigemptyset(&action.sa_mask);
    struct sigaction old_int {}, old_term {}, old_hup {};
    sigaction(SIGINT, &action, &old_int);
    sigaction(SIGTERM, &action, &old_term);
    sigaction(SIGHUP, &action, &old_hup);
    campaign::RunnerReport report;
    try {
        report = campaign::run_campaign(options, std::cerr);
    } catch (const std::exception& e) {
        failed = db::is_disk_full(e) ? report_full_disk(e) : 2;
        if (failed == 2) std::cerr << "silo: campaign run: " << e.what() << "\n";
        return std::nullopt;
    }
    sigaction(SIGINT, &old_int, nullptr);
    sigaction(SIGTERM, &old_term, nullptr);
    sigaction(SIGHUP, &old_hup, nullptr);
    return report;
}

// What this run did and where the campaign stands, and the exit code that says it: 0 done (or
// paused by --for, --max-tasks), 1 stopped, failed or tasks left, 3 paused for want of disk or of
// a `silo` that starts.
int report_runner_outcome(const RunArgs& args, const campaign::RunnerOptions& options,
                          const campaign::RunnerReport& report) {
    const auto& c = report.counts;
    std::cerr << "this run: " << report.completed << " tasks done, " << report.failed_attempts
              << " failed attempts; campaign: " << c.done << "/" << c.total() << " done, " << c.failed << " failed, "
              << c.pending << " pending, " << c.running << " running elsewhere\n";
    if (report.disk_full) {
        // One message and its own exit code: nothing failed, the runner cannot go on until space is freed.
        std::cerr << "paused: the disk holding " << args.dir << " is full; free space, then `silo campaign run "
                  << args.dir << "` continues (no attempt was charged)\n";
        return 3;
    }
    if (!report.cannot_start.empty()) {
        // Its own line and the exit code of a pause: no task is at fault, none was charged.
        std::cerr << "paused: " << printable(report.cannot_start, 300)
                  << "; no attempt was charged: once `silo` can be "
                  << "started again, `silo campaign run " << args.dir << "` continues\n";
        return 3;
    }
    if (report.budget_spent) {
        std::cerr << "paused: the wall budget is spent and every running task is checkpointed; `silo campaign run "
                  << args.dir << "` continues (also elsewhere, after `silo campaign pack` / `unpack`)\n";
        return 0;
    }
    if (report.stopped) {
        std::cerr << "stopped: the interrupted tasks resume from their checkpoints with `silo campaign run " << args.dir
                  << "`\n";
        return 1;
    }
    if (c.failed > 0) {
        std::cerr << "some tasks failed: `silo campaign status " << args.dir << "` lists them with their reasons\n";
        return 1;
    }
    if (c.pending > 0 && options.max_tasks > 0 && report.completed >= options.max_tasks) {
        std::cerr << "--max-tasks " << options.max_tasks << " reached; `silo campaign run " << args.dir
                  << "` goes on with the " << c.pending << " pending\n";
        return 0;
    }
    if (c.pending > 0) return 1;  // blocked (by a failed fill) or left for another runner
    return 0;
}

// `silo campaign run DIR`: runs the campaign's tasks until all are done, or it is stopped or paused.
int run_campaign_command(const RunArgs& args) {
    campaign::RunnerOptions options;
    try {
        options = runner_options(args);
    } catch (const std::exception& e) {
        return report_bad_input(e);
    }
    int failed = 2;
    const std::optional<campaign::RunnerReport> r = run_until_stopped(options, failed);
    if (!r) return failed;
    return report_runner_outcome(args, options, *r);
}

struct DirArgs {
    std::string dir;
    bool failed = false;
    bool check = false;
};

int run_status(const DirArgs& args) {
    try {
        campaign::print_status(args.dir, std::cout);
        if (args.check) campaign::check_campaign(args.dir, std::cout);
        return 0;
    } catch (const std::exception& e) {
        return report_bad_input(e);
    }
}

struct PackArgs {
    std::string dir;
    std::string out;
    bool with_outputs = false;
    bool state_only = false;
    std::string into;         // unpack: merge into this existing campaign instead of --dir
    double max_size_mib = 0;  // unpack: 0 = the default cap
};

int run_pack(const PackArgs& args) {
    try {
        if (args.with_outputs && args.state_only)
            throw std::invalid_argument("--with-outputs and --state-only: a pack is one or the other");
        const campaign::PackSummary s = campaign::pack_campaign(args.dir, args.out,
                                                                args.state_only     ? campaign::PackScope::state_only
                                                                : args.with_outputs ? campaign::PackScope::with_outputs
                                                                                    : campaign::PackScope::standard);
        std::uintmax_t raw = 0;
        for (const auto& [role, bytes] : s.bytes_by_role) {
            std::cout << "  " << role << ": " << s.files_by_role.at(role) << " files, " << campaign::format_size(bytes) << "\n";
            raw += bytes;
        }
        std::cout << "packed " << args.dir << " into " << args.out << ": " << campaign::format_size(raw) << " -> "
                  << campaign::format_size(s.packed_bytes) << "; continue elsewhere with `silo campaign unpack "
                  << args.out << " --dir DIR` and `silo campaign run DIR`\n";
        return 0;
    } catch (const std::exception& e) {
        return report_bad_input(e);
    }
}

int run_unpack(const PackArgs& args) {
    try {
        if (args.dir.empty() == args.into.empty())
            throw std::invalid_argument(
                "give --dir NEW_DIR (a new directory) or --into DIR (this campaign's directory)");
        if (!args.into.empty()) {
            const campaign::MergeSummary m = campaign::merge_campaign_pack(
                args.out, args.into, static_cast<std::uintmax_t>(args.max_size_mib * 1048576.0));
            std::cout << "merged " << args.out << " into " << args.into << ": " << m.files_written << " files written, "
                      << m.files_unchanged << " unchanged, " << m.tasks_finished
                      << " tasks finished there; `silo campaign status " << args.into << "` shows where it stands\n";
            for (const std::string& kept : m.kept_here)
                std::cout << "  kept as it is here: " << kept << " (the pack's differs)\n";
            return 0;
        }
        const int n =
            campaign::unpack_campaign(args.out, args.dir, static_cast<std::uintmax_t>(args.max_size_mib * 1048576.0));
        std::cout << "unpacked " << n << " files into " << args.dir << "; `silo campaign status " << args.dir
                  << "` shows where it stands\n";
        return 0;
    } catch (const std::exception& e) {
        return report_bad_input(e);
    }
}

int run_retry(const DirArgs& args) {
    try {
        const int n = campaign::retry_failed_tasks(args.dir);
        std::cout << n << " failed task" << (n == 1 ? "" : "s") << " back to pending, attempts reset"
                  << (n > 0 ? ": run them with `silo campaign run " + args.dir + "`" : std::string()) << "\n";
        return 0;
    } catch (const std::exception& e) {
        return report_bad_input(e);
    }
}

struct ExportArgs {
    std::string dir;
    std::string format = "csv";
    std::string table = "results_with_params";
    std::string out;
    bool force = false;
};

int run_export(const ExportArgs& args) {
    try {
        campaign::require_campaign_dir(args.dir);
        db::CampaignDb db = db::CampaignDb::open(campaign::layout::database(args.dir));
        bool known = false;
        std::string tables;
        for (const auto& t : db.exportable_tables()) {
            known = known || t == args.table;
            tables += (tables.empty() ? "" : ", ") + t;
        }
        if (!known)
            throw std::invalid_argument("--table " + args.table + ": no such table (available: " + tables + ")");
        const db::ExportFormat format = db::export_format_from_string(args.format);
        if (args.out.empty() || args.out == "-") {
            db.export_table(args.table, format, std::cout);
        } else {
            const fs::path database = campaign::layout::database(args.dir);
            const std::string problem = output_file_problem(
                "--out", args.out, args.force,
                {database, database.string() + "-wal", database.string() + "-shm", database.string() + "-journal"});
            if (!problem.empty()) throw std::invalid_argument(problem);
            // Written whole to a temporary file and renamed: a failed export leaves no half file.
            std::ostringstream text;
            db.export_table(args.table, format, text);
            write_text_atomically(args.out, text.str());
        }
        return 0;
    } catch (const std::exception& e) {
        return report_bad_input(e);
    }
}

// ---- Slurm scale-out (issue 7, docs/slurm.md): submit, worker, sync --------------------------

struct SubmitArgs {
    campaign::slurm::SubmitOptions o;
    std::string dir;
};

int run_submit(const SubmitArgs& args) {
    try {
        campaign::slurm::SubmitOptions o = args.o;
        o.campaign_dir = args.dir;
        campaign::slurm::validate(o);
        campaign::require_campaign_dir(args.dir);
        return campaign::slurm::submit(o, std::cout, std::cerr);
    } catch (const std::exception& e) {
        return report_bad_input(e);
    }
}

struct WorkerArgs {
    std::string dir, manifest;
    int index = -1;
};

int run_worker(const WorkerArgs& args) {
    try {
        return campaign::slurm::run_worker({args.dir, args.index, args.manifest}, std::cerr);
    } catch (const std::exception& e) {
        return report_bad_input(e);
    }
}

int run_sync(const DirArgs& args) {
    try {
        campaign::require_campaign_dir(args.dir);
        const campaign::slurm::SyncReport r = campaign::slurm::sync(args.dir, std::cout);
        return r.failed > 0 ? 1 : 0;
    } catch (const std::exception& e) {
        return report_bad_input(e);
    }
}

void register_slurm(CLI::App* campaign) {
    auto submit = std::make_shared<SubmitArgs>();
    CLI::App* c = campaign->add_subcommand("submit", "Submit the pending tasks as Slurm job arrays (docs/slurm.md)");
    c->add_option("dir", submit->dir, "Campaign directory")->required();
    c->add_option("--scheduler", submit->o.scheduler, "Batch scheduler (slurm)")->required();
    c->add_option("--partition", submit->o.partition, "Slurm partition");
    c->add_option("--account", submit->o.account, "Slurm account");
    c->add_option("--time", submit->o.time, "Time limit of each array element (Slurm format, e.g. 2:00:00)");
    c->add_option("--gpus-per-task", submit->o.gpus_per_task, "GPUs of each element (> 0: backend cuda)");
    c->add_option("--cpus-per-task", submit->o.cpus_per_task, "Cores of each element (its --threads)");
    c->add_option("--max-running", submit->o.max_running, "Elements of an array running at once (%K)")
        ->check(CLI::Range(1, 1000000));
    c->add_option("--runs-per-element", submit->o.runs_per_element,
                  "Runs batched in one process per element (default: 16 with GPUs, 1 without)")
        ->check(CLI::Range(1, 4096));
    c->add_option("--max-array-size", submit->o.max_array_size, "Override the site's MaxArraySize")->group("");
    c->add_flag("--dry-run", submit->o.dry_run, "Print the scripts; write and submit nothing");
    c->callback([submit] { set_exit_code(run_submit(*submit)); });

    auto worker = std::make_shared<WorkerArgs>();
    CLI::App* w = campaign->add_subcommand("worker", "Run one array element's task (inside Slurm; no database writes)");
    w->add_option("dir", worker->dir, "Campaign directory")->required();
    w->add_option("--index", worker->index, "Array index ($SLURM_ARRAY_TASK_ID)")->required()->check(CLI::NonNegativeNumber);
    w->add_option("--manifest", worker->manifest, "Manifest of the array (default: the newest)");
    w->callback([worker] { set_exit_code(run_worker(*worker)); });

    auto sync = std::make_shared<DirArgs>();
    CLI::App* s = campaign->add_subcommand("sync", "Ingest the results of Slurm elements; find lost ones");
    s->add_option("dir", sync->dir, "Campaign directory")->required();
    s->callback([sync] { set_exit_code(run_sync(*sync)); });
}
// ---- end Slurm --------------------------------------------------------------------------------

}  // namespace

void register_campaign(CLI::App& app) {
    CLI::App* campaign = app.add_subcommand("campaign", "Whole campaigns: expand a campaign file, run, watch, resume");
    campaign->require_subcommand(1);

    auto init = std::make_shared<InitArgs>();
    CLI::App* c_init = campaign->add_subcommand("init", "Validate a campaign file and create (or update) its directory");
    c_init->add_option("config", init->config, "Campaign file (JSON, docs/campaign.md)")->required()->check(CLI::ExistingFile);
    c_init->add_option("--dir", init->dir, "Campaign directory")->required();
    c_init->add_flag("--prune", init->prune,
                     "Remove the tasks that the file no longer makes and that never started (finished ones are kept)");
    c_init->callback([init] { set_exit_code(run_init(*init)); });

    auto run = std::make_shared<RunArgs>();
    CLI::App* c_run = campaign->add_subcommand("run", "Run the campaign's tasks (resuming interrupted ones)");
    c_run->add_option("dir", run->dir, "Campaign directory")->required();
    c_run->add_option("--workers", run->workers, "Tasks run at once (default: 1, or one per GPU)")->check(CLI::Range(1, 4096));
    c_run->add_option("--threads", run->threads, "Threads of each task (default: cores / workers)")->check(CLI::Range(1, 1024));
    c_run->add_option("--batch-size", run->batch_size,
                      "Runs per simulate process, advanced together (default: 16 with cuda, else 1)")
        ->check(CLI::PositiveNumber);
    c_run->add_flag("--fixed-batches", run->fixed_batches,
                    "A batch keeps the runs it started with (default: pending tasks join as members finish)");
    c_run
        ->add_option("--order", run->order,
                     "Which pending task runs next: campaign (the order the campaign file added them) or "
                     "fewest-grains (smaller runs first, so that a time slot finishes whole points)")
        ->check(CLI::IsMember({"campaign", "fewest-grains"}));
    c_run->add_option("--max-tasks", run->max_tasks, "Claim at most N tasks, finish them and stop")
        ->check(CLI::PositiveNumber);
    c_run->add_option("--for", run->for_duration,
                      "Wall budget (e.g. 9m, 2h, 1h30m): then checkpoint every running task and exit 0");
    c_run->add_option("--backend", run->backend, "cpu or cuda")->check(CLI::IsMember(backend_names()));
    c_run->add_option("--gpus", run->gpus, "GPUs for the workers, round robin: 'all' or a list such as 0,1 (cuda)");
    c_run->add_option("--stale-after", run->stale_after,
                      "Seconds without heartbeat after which a task of another host's worker is presumed dead")
        ->check(CLI::Range(10.0, 1e6));
    c_run->add_option("--heartbeat", run->heartbeat, "Seconds between heartbeats")->check(CLI::Range(0.1, 3600.0))->group("");
    c_run->add_option("--progress", run->display, "auto, live (redrawn), lines (appended) or none")
        ->check(CLI::IsMember({"auto", "live", "lines", "none"}));
    c_run->callback([run] { set_exit_code(run_campaign_command(*run)); });

    auto status = std::make_shared<DirArgs>();
    CLI::App* c_status = campaign->add_subcommand("status", "Counts by state, running and failed tasks");
    c_status->add_option("dir", status->dir, "Campaign directory")->required();
    c_status->add_flag("--check", status->check,
                       "Also run SQLite's integrity_check and compare every artifact with its recorded SHA-256");
    c_status->callback([status] { set_exit_code(run_status(*status)); });

    auto retry = std::make_shared<DirArgs>();
    auto pack = std::make_shared<PackArgs>();
    CLI::App* c_pack = campaign->add_subcommand("pack", "Pack the campaign's live state into one .tar.zst (to continue elsewhere)");
    c_pack->add_option("dir", pack->dir, "Campaign directory")->required();
    c_pack->add_option("--out", pack->out, "Archive to write (FILE.tar.zst; must not exist)")->required();
    c_pack->add_flag("--with-outputs", pack->with_outputs,
                     "Also run files, snapshots and final states of finished runs, all checkpoints, failed attempts");
    c_pack->add_flag("--state-only", pack->state_only,
                     "Only what continuing needs, without the finished tasks' outputs (bring it back with "
                     "`unpack --into`)");
    c_pack->callback([pack] { set_exit_code(run_pack(*pack)); });

    auto unpack = std::make_shared<PackArgs>();
    CLI::App* c_unpack = campaign->add_subcommand(
        "unpack", "Unpack a campaign pack into a new directory, or merge it back into its campaign");
    c_unpack->add_option("file", unpack->out, "Archive written by `campaign pack`")->required();
    c_unpack->add_option("--dir", unpack->dir, "Directory to create (must not exist or be empty)");
    c_unpack->add_option("--into", unpack->into,
                         "This campaign's directory: merge a pack of it continued elsewhere (nothing finished here "
                         "is overwritten)");
    c_unpack->add_option("--max-size", unpack->max_size_mib,
                         "Most MiB the archive may unpack to (default: 100 times its size, at least 256 MiB)")
        ->check(CLI::Range(1.0, 1e9));
    c_unpack->callback([unpack] { set_exit_code(run_unpack(*unpack)); });

    CLI::App* c_retry = campaign->add_subcommand("retry", "Put failed tasks back to pending (attempts reset)");
    c_retry->add_option("dir", retry->dir, "Campaign directory")->required();
    c_retry->add_flag("--failed", retry->failed, "Retry the failed tasks (the default and only choice)");
    c_retry->callback([retry] { set_exit_code(run_retry(*retry)); });

    auto exp = std::make_shared<ExportArgs>();
    CLI::App* c_export = campaign->add_subcommand("export", "Write a table of the database as CSV or JSON");
    c_export->add_option("dir", exp->dir, "Campaign directory")->required();
    c_export->add_option("--format", exp->format, "csv or json")->required()->check(CLI::IsMember({"csv", "json"}));
    c_export->add_option("--table", exp->table, "Table or view (default: results_with_params)");
    c_export->add_option("--out", exp->out, "File to write (default: stdout; an existing one needs --force)");
    c_export->add_flag("--force", exp->force, "Replace an existing --out file");
    c_export->callback([exp] { set_exit_code(run_export(*exp)); });

    register_slurm(campaign);  // Slurm scale-out (issue 7)
}

}  // namespace silo::cli
