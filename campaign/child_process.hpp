// The campaign runner's children (`silo simulate` per task, started with process/'s
// ChildProcess, tied to the thread that started them) and process identities.
#pragma once

#include <sys/types.h>

#include <filesystem>
#include <optional>
#include <string>

#include "process/child_process.hpp"

namespace silo::campaign {

// ---- Who is alive ---------------------------------------------------------------------------

// The start time of a process (clock ticks since boot, /proc/PID/stat), nullopt if there is no
// such process. With the pid it names a process uniquely: a reused pid has another start time.
std::optional<unsigned long long> process_start_time(pid_t pid);
std::string host_name();

// Workers are named "<host>:<pid>:<start time>:w<index>", so that a runner can tell, for a
// task left `running`, whether its worker's process still exists on this host.
std::string make_worker_id(int index);

struct WorkerId {
    std::string host;
    pid_t pid = 0;
    unsigned long long start_time = 0;
};
std::optional<WorkerId> parse_worker_id(const std::string& text);

// True if the worker's process is gone: same host, and no process with its pid and start time.
// Workers of other hosts are never presumed dead here (their heartbeat decides).
bool worker_is_dead_on_this_host(const std::string& worker_id);

// ---- Children -------------------------------------------------------------------------------

// `silo simulate`'s exit code after a SIGTERM / SIGINT: it checkpointed and stopped; the run
// resumes from there (app/simulate_command.cpp).
inline constexpr int kSimulateInterrupted = 3;

// The child's own explanation of a failure, from its log: its last "silo: ..." line (bad input,
// unreadable files), else its last line.
std::string last_error_line(const std::filesystem::path& log);

}  // namespace silo::campaign
