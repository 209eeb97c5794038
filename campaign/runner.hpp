// `silo campaign run`: worker threads claim tasks from the campaign database, run each (or a
// batch of them) as a `silo simulate` child process (resuming from its checkpoints), keep a
// heartbeat while it runs, analyse the finished run and record results and state in one
// transaction. Failures are recorded and the campaign goes on. docs/campaign.md, "Running".
#pragma once

#include <chrono>
#include <filesystem>
#include <iosfwd>
#include <string>
#include <vector>

#include "db/campaign_db.hpp"

namespace silo::campaign {

struct RunnerOptions {
    std::filesystem::path campaign_dir;
    std::string simulate_executable;  // the silo binary (its `simulate` subcommand)
    int workers = 1;
    int threads_per_task = 1;  // --threads of each child
    // Runs per `silo simulate` process: > 1 packs compatible tasks (same kind, same time step and
    // sampling) into one batched ensemble, which fills a GPU.
    int batch_size = 1;
    // Pending tasks join a running batch as its members finish (docs/campaign.md). Off: a batch
    // is the fixed set it started with (to measure what refilling gains).
    bool refill_batches = true;
    // Which pending task runs next (docs/campaign.md, "Running").
    db::ClaimOrder claim_order = db::ClaimOrder::oldest;
    // Claim at most this many tasks, then finish them and return (0: no limit). For a run that
    // must end within a time slot: a device session, a test of the timing.
    int max_tasks = 0;
    // Wall-clock budget (`--for`, 0: none): once spent, the runner stops as on SIGTERM (no new
    // claims, every running task checkpointed and given back as pending) and reports it.
    std::chrono::seconds wall_budget{0};
    std::string backend = "cpu";
    // Worker k passes --device devices[k % size] to its children; empty: no --device.
    std::vector<int> devices;
    bool fake_devices = false;  // SILO_FAKE_GPUS: children run on the CPU, still with --device
    std::chrono::milliseconds heartbeat_interval{5000};
    // A running task whose heartbeat is older than this is presumed dead (for workers on other
    // hosts; on this host a dead worker is recognised from its pid at once). Must be well above
    // the heartbeat interval.
    std::chrono::milliseconds stale_after{120000};
    std::chrono::milliseconds poll_interval{500};  // claim retries while waiting for a fill
    enum class Display { automatic, live, lines, none };
    Display display = Display::automatic;  // live: redrawn on a terminal; lines: appended
    double lines_interval_s = 30;          // how often `lines` prints the running tasks
};

struct RunnerReport {
    int completed = 0;  // by this runner
    int failed_attempts = 0;
    int requeued_at_start = 0;  // left running by dead workers
    bool stopped = false;       // SIGINT / SIGTERM, or the wall budget spent
    bool budget_spent = false;  // stopped because the wall budget was spent
    bool disk_full = false;     // paused because a write found no space (no attempt charged)
    // Paused because a `silo simulate` child could not be started (no attempt charged): why.
    std::string cannot_start;
    db::StateCounts counts;     // at the end
};

// "90s", "9m", "2h", "1h30m", "1d" (or plain seconds) as seconds; throws std::invalid_argument
// naming the text and the accepted forms otherwise.
std::chrono::seconds parse_duration(const std::string& text);

// Throws std::runtime_error if the directory holds no campaign.
RunnerReport run_campaign(const RunnerOptions& options, std::ostream& display);

// Asks a running run_campaign to stop: no new claims, children terminated, their tasks given
// back as pending (they resume from their checkpoints next time). Async-signal-safe.
void request_runner_stop();

}  // namespace silo::campaign
