#include "campaign/child_process.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <algorithm>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace silo::campaign {

std::optional<unsigned long long> process_start_time(pid_t pid) {
    std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
    if (!in) return std::nullopt;
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    // The command name (field 2) is in parentheses and may contain spaces: count from after it.
    const auto paren = text.rfind(')');
    if (paren == std::string::npos) return std::nullopt;
    std::istringstream fields(text.substr(paren + 1));
    std::string field;
    // Fields 3 ... 22; the start time is field 22.
    for (int k = 3; k <= 22; ++k)
        if (!(fields >> field)) return std::nullopt;
    try {
        return std::stoull(field);
    } catch (const std::exception&) {
        return std::nullopt;
    }
}

std::string host_name() {
    char name[256] = {};
    if (gethostname(name, sizeof name - 1) != 0) return "localhost";
    return name;
}

std::string make_worker_id(int index) {
    const pid_t pid = getpid();
    return host_name() + ":" + std::to_string(pid) + ":" +
           std::to_string(process_start_time(pid).value_or(0)) + ":w" + std::to_string(index);
}

std::optional<WorkerId> parse_worker_id(const std::string& text) {
    // From the right: the host is everything before the last three fields.
    const auto w = text.rfind(':');
    if (w == std::string::npos) return std::nullopt;
    const auto s = text.rfind(':', w - 1);
    if (s == std::string::npos || s == 0) return std::nullopt;
    const auto p = text.rfind(':', s - 1);
    if (p == std::string::npos) return std::nullopt;
    try {
        WorkerId id;
        id.host = text.substr(0, p);
        id.pid = static_cast<pid_t>(std::stol(text.substr(p + 1, s - p - 1)));
        id.start_time = std::stoull(text.substr(s + 1, w - s - 1));
        return id;
    } catch (const std::exception&) {
        return std::nullopt;
    }
}

bool worker_is_dead_on_this_host(const std::string& worker_id) {
    const auto id = parse_worker_id(worker_id);
    if (!id || id->host != host_name()) return false;
    const auto start = process_start_time(id->pid);
    return !start || *start != id->start_time;
}

// ---- Children -------------------------------------------------------------------------------

namespace {

// Between fork and exec only async-signal-safe calls are allowed (the parent has threads, any
// of which may hold a malloc or stdio lock): everything is prepared before the fork.
//
// What a child that could not exec tells its parent through the error pipe: the step that
// failed and its errno. The pipe is close-on-exec, so a successful exec closes it unread.
struct StartFailure {
    int error = 0;
    char step[32] = {};
};

[[noreturn]] void child_fail(int error_fd, const char* what) {
    const int error = errno;
    const char* reason = std::strerror(error);
    (void)!write(2, "silo campaign: cannot start the task: ", 38);
    (void)!write(2, what, std::strlen(what));
    (void)!write(2, ": ", 2);
    (void)!write(2, reason, std::strlen(reason));
    (void)!write(2, "\n", 1);
    StartFailure failure;
    failure.error = error;
    for (std::size_t k = 0; k + 1 < sizeof failure.step && what[k]; ++k) failure.step[k] = what[k];
    (void)!write(error_fd, &failure, sizeof failure);
    _exit(127);
}

void close_from(int first) {
#ifdef SYS_close_range
    if (syscall(SYS_close_range, first, ~0U, 0) == 0) return;
#endif
    struct rlimit limit {};
    const long max_fd = getrlimit(RLIMIT_NOFILE, &limit) == 0 && limit.rlim_cur != RLIM_INFINITY
                            ? static_cast<long>(limit.rlim_cur)
                            : 65536;
    for (long fd = first; fd < max_fd && fd < 65536; ++fd) close(static_cast<int>(fd));
}

}  // namespace

ChildProcess ChildProcess::spawn(const ChildSpec& spec) {
    std::vector<std::string> argv_text;
    argv_text.push_back(spec.executable);
    argv_text.insert(argv_text.end(), spec.args.begin(), spec.args.end());
    std::vector<char*> argv;
    for (auto& a : argv_text) argv.push_back(a.data());
    argv.push_back(nullptr);
    const std::string cwd = spec.working_dir.string();

    // O_CLOEXEC everywhere: a child started by another worker thread at the same moment must
    // not inherit this child's files (a lock inherited by the wrong process is never released).
    const int log_fd = open(spec.log_file.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    if (log_fd < 0)
        throw std::runtime_error("cannot open '" + spec.log_file.string() + "': " + std::strerror(errno));
    const int null_fd = open("/dev/null", O_RDONLY | O_CLOEXEC);
    if (null_fd < 0) {
        close(log_fd);
        throw std::runtime_error(std::string("cannot open /dev/null: ") + std::strerror(errno));
    }
    int error_pipe[2];
    if (pipe2(error_pipe, O_CLOEXEC) != 0) {
        const int e = errno;
        close(log_fd);
        close(null_fd);
        throw ChildNotStarted(std::string("cannot start a child process (pipe: ") + std::strerror(e) + ")");
    }
    const int high_base = 4 + static_cast<int>(spec.pass_fds.size());
    const pid_t parent = getpid();
    const pid_t pid = fork();
    if (pid < 0) {
        const int e = errno;
        close(log_fd);
        close(null_fd);
        close(error_pipe[0]);
        close(error_pipe[1]);
        throw ChildNotStarted(std::string("cannot start a child process (fork: ") + std::strerror(e) + ")");
    }
    if (pid == 0) {
        int error_fd = error_pipe[1];
        // The child dies with the runner: a runner killed with -9 leaves no orphan writing
        // into a run directory that the next runner will resume.
        if (prctl(PR_SET_PDEATHSIG, SIGKILL) != 0) child_fail(error_fd, "prctl");
        if (getppid() != parent) _exit(127);  // the parent died before prctl took effect
        // Its own process group: a Ctrl-C in the terminal reaches the runner only, which then
        // stops its children itself and gives their tasks back.
        setpgid(0, 0);
        sigset_t none;
        sigemptyset(&none);
        sigprocmask(SIG_SETMASK, &none, nullptr);  // a blocked mask survives exec
        signal(SIGINT, SIG_DFL);
        signal(SIGTERM, SIG_DFL);
        if (dup2(null_fd, 0) < 0 || dup2(log_fd, 1) < 0 || dup2(log_fd, 2) < 0) child_fail(error_fd, "dup2");
        // Out of the way first, above every place they go to (a source may sit where another
        // one goes), then into place; dup2 clears close-on-exec, and everything above the
        // passed fds and the error pipe is closed. (Not a fixed high number: it must stay below
        // RLIMIT_NOFILE, often 1024.)
        error_fd = fcntl(error_pipe[1], F_DUPFD_CLOEXEC, high_base);
        if (error_fd < 0) child_fail(error_pipe[1], "fcntl");
        std::vector<int> high;
        for (int fd : spec.pass_fds) {
            const int h = fcntl(fd, F_DUPFD, high_base);
            if (h < 0) child_fail(error_fd, "fcntl");
            high.push_back(h);
        }
        for (std::size_t k = 0; k < high.size(); ++k)
            if (dup2(high[k], 3 + static_cast<int>(k)) < 0) child_fail(error_fd, "dup2");
        const int error_slot = 3 + static_cast<int>(high.size());
        if (dup2(error_fd, error_slot) < 0 || fcntl(error_slot, F_SETFD, FD_CLOEXEC) != 0)
            child_fail(error_fd, "dup2");
        error_fd = error_slot;
        close_from(error_slot + 1);
        if (chdir(cwd.c_str()) != 0) child_fail(error_fd, "chdir");
        execv(argv[0], argv.data());
        child_fail(error_fd, "exec");
    }
    close(log_fd);
    close(null_fd);
    close(error_pipe[1]);
    // Nothing to read (end of file) once the exec succeeded; a failure report otherwise. Another
    // thread's child forked meanwhile may hold the write end until its own exec: a short wait.
    StartFailure failure;
    ssize_t n;
    do {
        n = read(error_pipe[0], &failure, sizeof failure);
    } while (n < 0 && errno == EINTR);
    close(error_pipe[0]);
    if (n > 0) {
        int status = 0;
        while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
        }
        failure.step[sizeof failure.step - 1] = 0;
        const std::string step = failure.step;
        throw ChildNotStarted("cannot start '" + spec.executable + "' (" +
                              (step == "chdir" ? "chdir to '" + cwd + "'" : step) + ": " +
                              std::strerror(failure.error) + ")");
    }
    return ChildProcess(pid);
}

ChildProcess::ChildProcess(ChildProcess&& other) noexcept : pid_(other.pid_), status_(other.status_) {
    other.pid_ = -1;
}

ChildProcess::~ChildProcess() {
    if (pid_ > 0 && !status_) {
        ::kill(pid_, SIGKILL);
        wait();
    }
}

std::optional<int> ChildProcess::poll() {
    if (status_ || pid_ <= 0) return status_;
    int status = 0;
    const pid_t r = waitpid(pid_, &status, WNOHANG);
    if (r == pid_) status_ = status;
    return status_;
}

int ChildProcess::wait() {
    while (!status_ && pid_ > 0) {
        int status = 0;
        const pid_t r = waitpid(pid_, &status, 0);
        if (r == pid_) status_ = status;
        else if (r < 0 && errno != EINTR) status_ = 0;  // not our child any more: nothing to wait for
    }
    return status_.value_or(0);
}

void ChildProcess::kill(int signal) {
    if (pid_ > 0 && !status_) ::kill(pid_, signal);
}

int ChildProcess::terminate(int grace_ms) {
    kill(SIGTERM);
    const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(grace_ms);
    while (!poll() && std::chrono::steady_clock::now() < until)
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    kill(SIGKILL);
    return wait();
}

std::string describe_wait_status(int status) {
    if (WIFEXITED(status)) return "exit code " + std::to_string(WEXITSTATUS(status));
    if (WIFSIGNALED(status)) {
        const int sig = WTERMSIG(status);
        const char* name = strsignal(sig);
        return "killed by signal " + std::to_string(sig) + (name ? std::string(" (") + name + ")" : "");
    }
    return "wait status " + std::to_string(status);
}

std::optional<std::string> capture_output(const std::vector<std::string>& args) {
    if (args.empty()) return std::nullopt;
    std::vector<std::string> text = args;
    std::vector<char*> argv;
    for (auto& a : text) argv.push_back(a.data());
    argv.push_back(nullptr);
    int out[2];
    if (pipe2(out, O_CLOEXEC) != 0) return std::nullopt;
    const int null_fd = open("/dev/null", O_RDWR | O_CLOEXEC);
    const pid_t pid = fork();
    if (pid < 0) {
        close(out[0]);
        close(out[1]);
        if (null_fd >= 0) close(null_fd);
        return std::nullopt;
    }
    if (pid == 0) {
        if (null_fd >= 0) {
            dup2(null_fd, 0);
            dup2(null_fd, 2);
        }
        dup2(out[1], 1);
        close_from(3);
        execvp(argv[0], argv.data());
        _exit(127);
    }
    close(out[1]);
    if (null_fd >= 0) close(null_fd);
    std::string output;
    char buffer[4096];
    for (;;) {
        const ssize_t n = read(out[0], buffer, sizeof buffer);
        if (n > 0) output.append(buffer, static_cast<std::size_t>(n));
        else if (n == 0 || errno != EINTR) break;
    }
    close(out[0]);
    int status = 0;
    while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) return std::nullopt;
    return output;
}

std::string last_error_line(const std::filesystem::path& log) {
    std::ifstream in(log, std::ios::binary);
    if (!in) return "(no log)";
    in.seekg(0, std::ios::end);
    const auto size = static_cast<long long>(in.tellg());
    in.seekg(std::max<long long>(0, size - 16384));
    std::string line, last, last_silo;
    while (std::getline(in, line)) {
        if (line.empty() || line.rfind("== ", 0) == 0) continue;
        last = line;
        if (line.rfind("silo", 0) == 0) last_silo = line;
    }
    return !last_silo.empty() ? last_silo : !last.empty() ? last : "(nothing in the log)";
}

}  // namespace silo::campaign
