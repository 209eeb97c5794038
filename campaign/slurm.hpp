// Slurm scale-out of a campaign (issue 7, docs/slurm.md):
//   submit  writes sbatch scripts for job arrays over the pending tasks (fills first, discharges
//           in arrays that depend on the fills' arrays) with manifests mapping array indices to
//           tasks, and submits them with `sbatch` (fork + exec of an argv array, no shell);
//   worker  runs one array element's task (or batch of tasks, --runs-per-element) in their task
//           directories WITHOUT touching the SQLite file (NFS-safe) and writes each task's
//           result atomically into its task directory;
//   sync    ingests those results into the database, asks squeue/sacct about the rest and
//           records the elements that were lost (they stay pending, `submit` sends them again).
#pragma once

#include <filesystem>
#include <iosfwd>
#include <string>

namespace silo::campaign::slurm {

namespace layout {
inline std::filesystem::path dir(const std::filesystem::path& campaign) { return campaign / "slurm"; }
inline std::filesystem::path jobs(const std::filesystem::path& campaign) { return dir(campaign) / "jobs.json"; }
inline std::filesystem::path script(const std::filesystem::path& campaign, int n) {
    return dir(campaign) / ("array-" + std::to_string(n) + ".sbatch");
}
inline std::filesystem::path manifest(const std::filesystem::path& campaign, int n) {
    return dir(campaign) / ("manifest-" + std::to_string(n) + ".json");
}
// In the task directory: written by the worker (temporary file, then rename), then the marker.
inline std::filesystem::path result(const std::filesystem::path& task_dir) { return task_dir / "slurm_result.json"; }
inline std::filesystem::path marker(const std::filesystem::path& task_dir) { return task_dir / "slurm_done"; }
inline std::filesystem::path ingested(const std::filesystem::path& task_dir) {
    return task_dir / "slurm_result.ingested.json";
}
}  // namespace layout

struct SubmitOptions {
    std::filesystem::path campaign_dir;
    std::string scheduler = "slurm";
    std::string partition, account, time;
    int gpus_per_task = 0;
    int cpus_per_task = 1;
    int max_running = 0;     // %K throttle; 0: none
    int max_array_size = 0;  // 0: from `scontrol show config` (MaxArraySize), default 1001
    // Runs of one element, advanced together by one `silo simulate --batch` (a GPU that one
    // 10k-particle run leaves mostly idle is filled). 0: 16 with GPUs, 1 without.
    int runs_per_element = 0;
    bool dry_run = false;
    std::string silo_executable;  // absolute path of the silo binary the elements run
};

// Throws std::invalid_argument with a message naming the option.
void validate(const SubmitOptions& options);

// Returns the exit code: 0 submitted (or nothing to submit), 1 sbatch failed, 2 bad input
// (thrown as std::invalid_argument / std::runtime_error before anything is submitted).
int submit(const SubmitOptions& options, std::ostream& out, std::ostream& err);

struct WorkerOptions {
    std::filesystem::path campaign_dir;
    int index = -1;
    std::filesystem::path manifest;  // empty: the newest manifest of DIR/slurm
};
// 0: a result (done or failed run) was written for each of the element's tasks; 1: some task
// was stopped or killed without a result (it resumes when submitted again); 3: some task cannot
// run yet (fill not done, directory locked); 2: bad input. Never opens the database.
int run_worker(const WorkerOptions& options, std::ostream& err);

struct SyncReport {
    int done = 0, failed = 0;  // results ingested
    int in_flight = 0;         // elements pending or running in Slurm
    int lost = 0;              // elements gone without a result (node failure, time limit, ...)
};
SyncReport sync(const std::filesystem::path& campaign_dir, std::ostream& out);

// For `silo campaign status`: the campaign's Slurm elements by state (as squeue / sacct see the
// ones in flight), and those running. Prints nothing for a campaign never submitted.
void print_status(const std::filesystem::path& campaign_dir, std::ostream& out);

}  // namespace silo::campaign::slurm
