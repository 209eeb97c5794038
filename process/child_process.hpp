// Starting other programs: `silo simulate` children of the campaign runner, the Slurm commands,
// nvidia-smi, gnuplot. One way for all of them: fork + exec of an argv array (never a shell),
// stdin from /dev/null, only the file descriptors meant for the child, and a child that could
// not exec says why (ChildNotStarted) instead of looking like a program that failed.
#pragma once

#include <sys/types.h>

#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace silo {

// Where a child's stdout or stderr goes.
enum class ChildOutput {
    log_file,    // ChildSpec::log_file (stdout and stderr share it unless one goes elsewhere)
    error_file,  // ChildSpec::error_file, for stderr kept apart from stdout's log
    captured,    // a pipe the parent reads (ChildProcess::read_to_end)
    discarded    // /dev/null
};

struct ChildSpec {
    // A path, or with find_in_path a name looked up in PATH as the shell would.
    std::string executable;
    std::vector<std::string> args;      // argv[1...]; argv[0] is the executable
    std::filesystem::path working_dir;  // empty: the parent's
    std::filesystem::path log_file;
    // Become fds 3, 4, ... of the child: locks it keeps holding (one per run of a batch). Every
    // other descriptor above 2 is closed in the child.
    std::vector<int> pass_fds;
    ChildOutput stdout_to = ChildOutput::log_file;
    ChildOutput stderr_to = ChildOutput::log_file;
    bool append_to_log = true;  // false: the log starts empty
    bool find_in_path = false;
    // The child dies with the thread that started it (PR_SET_PDEATHSIG), runs in its own process
    // group (a Ctrl-C in the terminal reaches the parent only, which stops its children itself)
    // and starts with no signal blocked. For children that must not outlive the parent's work.
    bool tied_to_parent = true;
    // With initialisers, so that a caller's positional initialiser of the first members may leave
    // these out without a warning (-Wmissing-field-initializers).
    std::filesystem::path error_file{};  // opened as log_file is (append_to_log)
    // "NAME=value" entries the child's environment has besides the parent's (replacing the
    // parent's value of NAME); empty: the parent's environment as it is.
    std::vector<std::string> environment{};
};

// The child could not be started: fork failed, or the exec of the executable (missing, not
// executable, not a program) or the setup just before it (its working directory, its files).
// That is the environment's fault, never the fault of what the child was asked to do.
class ChildNotStarted : public std::runtime_error {
public:
    ChildNotStarted(const std::string& message, int error) : std::runtime_error(message), error_(error) {}
    int error() const { return error_; }  // errno of the step that failed

private:
    int error_;
};

// What a child that ran to its end wrote to its captured streams.
struct ChildOutputText {
    int status = 0;  // wait status
    std::string out, err;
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
    // Reads the captured streams until the child closes them (both at once, so that a full pipe
    // never blocks the child), then waits for it.
    ChildOutputText read_to_end();

private:
    explicit ChildProcess(pid_t pid) : pid_(pid) {}
    pid_t pid_ = -1;
    std::optional<int> status_;
    int stdout_pipe_ = -1, stderr_pipe_ = -1;  // read ends of the captured streams
};

// A short command (sbatch, nvidia-smi): argv[0] looked up in PATH, stdout and stderr captured, not
// tied to the parent.
ChildSpec captured_command(const std::vector<std::string>& argv);

// Runs a program to its end with its output captured (ChildOutput::captured streams); throws
// ChildNotStarted as spawn does.
ChildOutputText run_to_end(const ChildSpec& spec);

// "exit code 2", "killed by signal 9 (Killed)".
std::string describe_wait_status(int status);

}  // namespace silo
