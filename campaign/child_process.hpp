// Child processes of the campaign runner (`silo simulate` per task) and process identities.
// Children are started with fork + exec of an argv array (never a shell), die with the thread
// that started them (PR_SET_PDEATHSIG), and get only the file descriptors meant for them.
#pragma once

#include <sys/types.h>

#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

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

struct ChildSpec {
    std::string executable;
    std::vector<std::string> args;  // argv[1...]; argv[0] is the executable
    std::filesystem::path working_dir;
    std::filesystem::path log_file;  // stdout and stderr, appended; stdin is /dev/null
    // Become fds 3, 4, ... of the child: locks it keeps holding (one per run of a batch).
    std::vector<int> pass_fds;
};

// The child could not be started: fork failed, or the exec of the executable (missing, not
// executable, not a program) or the setup just before it (its working directory, its files).
// That is the environment's fault and the same for every task, never the task's own.
class ChildNotStarted : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

class ChildProcess {
public:
    // Throws ChildNotStarted (with errno's text and the step that failed) if the child cannot be
    // started: the call returns only once the child runs the executable. Throws
    // std::runtime_error if the log file cannot be opened.
    static ChildProcess spawn(const ChildSpec& spec);

    ChildProcess(ChildProcess&& other) noexcept;
    ChildProcess& operator=(ChildProcess&&) = delete;
    ChildProcess(const ChildProcess&) = delete;
    ~ChildProcess();  // kills and reaps a child still running

    pid_t pid() const { return pid_; }
    // The wait status once the child has ended, nullopt while it runs. Does not block.
    std::optional<int> poll();
    int wait();  // blocks
    void kill(int signal);
    // SIGTERM, then SIGKILL after `grace_ms`; reaps it.
    int terminate(int grace_ms = 2000);

private:
    explicit ChildProcess(pid_t pid) : pid_(pid) {}
    pid_t pid_ = -1;
    std::optional<int> status_;
};

// "exit code 2", "killed by signal 9 (Killed)".
std::string describe_wait_status(int status);

// Runs a program to its end and returns its stdout (empty if it cannot be run). For short
// queries such as `nvidia-smi -L`; the program is looked up in PATH.
std::optional<std::string> capture_output(const std::vector<std::string>& argv);

// The child's own explanation of a failure, from its log: its last "silo: ..." line (bad input,
// unreadable files), else its last line.
std::string last_error_line(const std::filesystem::path& log);

}  // namespace silo::campaign
