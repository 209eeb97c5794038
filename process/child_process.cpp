#include "process/child_process.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <thread>

namespace silo {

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

void close_fd(int& fd) {
    if (fd >= 0) close(fd);
    fd = -1;
}

// The descriptors a spawn opens in the parent, closed on every way out.
struct SpawnFds {
    int log = -1, error_log = -1, null = -1;
    int out[2] = {-1, -1}, err[2] = {-1, -1}, error[2] = {-1, -1};
    ~SpawnFds() {
        for (int* fd : {&log, &error_log, &null, &out[0], &out[1], &err[0], &err[1], &error[0], &error[1]})
            close_fd(*fd);
    }
};

// Everything the child reads after the fork.
struct ChildPlan {
    std::vector<std::string> argv_text;
    std::vector<char*> argv;
    std::vector<std::string> env_text;
    std::vector<char*> envp;              // the parent's environ where the spec adds nothing
    std::vector<std::string> exec_paths;  // tried in order, as execvp tries PATH
    std::string cwd;
    std::string failure_line;  // "silo: cannot start 'X': ", for the child's stderr
    int stdin_fd = -1, stdout_fd = -1, stderr_fd = -1;
    std::vector<int> pass_fds;
    std::vector<int> high_fds;  // the passed fds' copies on their way, sized before the fork
    bool tied_to_parent = true;
    pid_t parent = 0;
};

std::vector<std::string> exec_paths(const ChildSpec& spec) {
    if (!spec.find_in_path || spec.executable.find('/') != std::string::npos) return {spec.executable};
    const char* path = std::getenv("PATH");
    const std::string dirs = path ? path : "/bin:/usr/bin";  // glibc's default
    std::vector<std::string> paths;
    std::size_t begin = 0;
    for (;;) {
        const std::size_t end = dirs.find(':', begin);
        const std::string dir = dirs.substr(begin, end == std::string::npos ? std::string::npos : end - begin);
        paths.push_back((dir.empty() ? std::string(".") : dir) + "/" + spec.executable);
        if (end == std::string::npos) return paths;
        begin = end + 1;
    }
}

void write_all(int fd, const char* text) { (void)!write(fd, text, std::strlen(text)); }

[[noreturn]] void child_fail(const ChildPlan& plan, int error_fd, const char* step) {
    const int error = errno;
    write_all(2, plan.failure_line.c_str());
    write_all(2, step);
    write_all(2, ": ");
    write_all(2, std::strerror(error));
    write_all(2, "\n");
    StartFailure failure;
    failure.error = error;
    for (std::size_t k = 0; k + 1 < sizeof failure.step && step[k]; ++k) failure.step[k] = step[k];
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

void tie_to_parent(const ChildPlan& plan, int error_fd) {
    // A parent killed with -9 leaves no orphan writing into a directory that the next runner
    // will resume.
    if (prctl(PR_SET_PDEATHSIG, SIGKILL) != 0) child_fail(plan, error_fd, "prctl");
    if (getppid() != plan.parent) _exit(127);  // the parent died before prctl took effect
    setpgid(0, 0);
    sigset_t none;
    sigemptyset(&none);
    sigprocmask(SIG_SETMASK, &none, nullptr);  // a blocked mask survives exec
    signal(SIGINT, SIG_DFL);
    signal(SIGTERM, SIG_DFL);
}

// Returns the error pipe's new place: fds 0-2 are the streams, the passed fds follow from 3, the
// error pipe after them, and everything above is closed.
int arrange_fds(ChildPlan& plan, int error_fd) {
    if (dup2(plan.stdin_fd, 0) < 0 || dup2(plan.stdout_fd, 1) < 0 || dup2(plan.stderr_fd, 2) < 0)
        child_fail(plan, error_fd, "dup2");
    // Out of the way first, above every place they go to (a source may sit where another one
    // goes), then into place; dup2 clears close-on-exec. (Not a fixed high number: it must stay
    // below RLIMIT_NOFILE, often 1024.)
    const int high_base = 4 + static_cast<int>(plan.pass_fds.size());
    const int high_error = fcntl(error_fd, F_DUPFD_CLOEXEC, high_base);
    if (high_error < 0) child_fail(plan, error_fd, "fcntl");
    const std::size_t passed = plan.pass_fds.size();
    for (std::size_t k = 0; k < passed; ++k) {
        plan.high_fds[k] = fcntl(plan.pass_fds[k], F_DUPFD, high_base);
        if (plan.high_fds[k] < 0) child_fail(plan, high_error, "fcntl");
    }
    for (std::size_t k = 0; k < passed; ++k)
        if (dup2(plan.high_fds[k], 3 + static_cast<int>(k)) < 0) child_fail(plan, high_error, "dup2");
    const int error_slot = 3 + static_cast<int>(passed);
    if (dup2(high_error, error_slot) < 0 || fcntl(error_slot, F_SETFD, FD_CLOEXEC) != 0)
        child_fail(plan, high_error, "dup2");
    close_from(error_slot + 1);
    return error_slot;
}

[[noreturn]] void run_child(ChildPlan& plan, int error_fd) {
    if (plan.tied_to_parent) tie_to_parent(plan, error_fd);
    error_fd = arrange_fds(plan, error_fd);
    if (!plan.cwd.empty() && chdir(plan.cwd.c_str()) != 0) child_fail(plan, error_fd, "chdir");
    // As execvp: a path that is not there lets the next one be tried; one that exists but may
    // not be run is remembered, so that "Permission denied" wins over "No such file".
    bool denied = false;
    for (const std::string& path : plan.exec_paths) {
        execve(path.c_str(), plan.argv.data(), plan.envp.data());
        if (errno == EACCES)
            denied = true;
        else if (errno != ENOENT && errno != ENOTDIR)
            break;
    }
    if (denied && (errno == ENOENT || errno == ENOTDIR)) errno = EACCES;
    child_fail(plan, error_fd, "exec");
}

int open_or_throw(const std::filesystem::path& path, int flags) {
    // O_CLOEXEC everywhere: a child started by another thread at the same moment must not
    // inherit this child's files (a lock inherited by the wrong process is never released).
    const int fd = open(path.c_str(), flags | O_CLOEXEC, 0644);
    if (fd < 0) throw std::runtime_error("cannot open '" + path.string() + "': " + std::strerror(errno));
    return fd;
}

void pipe_or_throw(int ends[2]) {
    if (pipe2(ends, O_CLOEXEC) != 0) {
        const int e = errno;
        throw ChildNotStarted(std::string("cannot start a child process (pipe: ") + std::strerror(e) + ")", e);
    }
}

int stream_fd(ChildOutput to, const SpawnFds& fds, int pipe_write_end) {
    switch (to) {
        case ChildOutput::log_file: return fds.log;
        case ChildOutput::error_file: return fds.error_log;
        case ChildOutput::captured: return pipe_write_end;
        case ChildOutput::discarded: break;
    }
    return fds.null;
}

// The parent's environment with the spec's entries added, each replacing the parent's entry of
// its name.
void plan_environment(const ChildSpec& spec, ChildPlan& plan) {
    for (char** entry = environ; *entry; ++entry) {
        const std::string text = *entry;
        const std::string name = text.substr(0, text.find('='));
        bool replaced = false;
        for (const std::string& added : spec.environment) replaced = replaced || added.rfind(name + "=", 0) == 0;
        if (!replaced) plan.env_text.push_back(text);
    }
    plan.env_text.insert(plan.env_text.end(), spec.environment.begin(), spec.environment.end());
    for (std::string& entry : plan.env_text) plan.envp.push_back(entry.data());
    plan.envp.push_back(nullptr);
}

ChildPlan plan_child(const ChildSpec& spec, SpawnFds& fds) {
    ChildPlan plan;
    plan.argv_text.push_back(spec.executable);
    plan.argv_text.insert(plan.argv_text.end(), spec.args.begin(), spec.args.end());
    for (auto& a : plan.argv_text) plan.argv.push_back(a.data());
    plan.argv.push_back(nullptr);
    plan.exec_paths = exec_paths(spec);
    plan.cwd = spec.working_dir.string();
    plan.failure_line = "silo: cannot start '" + spec.executable + "': ";
    plan_environment(spec, plan);
    const int log_flags = O_WRONLY | O_CREAT | (spec.append_to_log ? O_APPEND : O_TRUNC);
    if (spec.stdout_to == ChildOutput::log_file || spec.stderr_to == ChildOutput::log_file)
        fds.log = open_or_throw(spec.log_file, log_flags);
    if (spec.stdout_to == ChildOutput::error_file || spec.stderr_to == ChildOutput::error_file)
        fds.error_log = open_or_throw(spec.error_file, log_flags);
    fds.null = open_or_throw("/dev/null", O_RDWR);
    if (spec.stdout_to == ChildOutput::captured) pipe_or_throw(fds.out);
    if (spec.stderr_to == ChildOutput::captured) pipe_or_throw(fds.err);
    pipe_or_throw(fds.error);
    plan.stdin_fd = fds.null;
    plan.stdout_fd = stream_fd(spec.stdout_to, fds, fds.out[1]);
    plan.stderr_fd = stream_fd(spec.stderr_to, fds, fds.err[1]);
    plan.pass_fds = spec.pass_fds;
    plan.high_fds.resize(spec.pass_fds.size());
    plan.tied_to_parent = spec.tied_to_parent;
    plan.parent = getpid();
    return plan;
}

}  // namespace

ChildProcess ChildProcess::spawn(const ChildSpec& spec) {
    SpawnFds fds;
    ChildPlan plan = plan_child(spec, fds);
    const pid_t pid = fork();
    if (pid < 0) {
        const int e = errno;
        throw ChildNotStarted(std::string("cannot start a child process (fork: ") + std::strerror(e) + ")", e);
    }
    if (pid == 0) run_child(plan, fds.error[1]);
    for (int* fd : {&fds.log, &fds.error_log, &fds.null, &fds.out[1], &fds.err[1], &fds.error[1]}) close_fd(*fd);
    // Nothing to read (end of file) once the exec succeeded; a failure report otherwise. Another
    // thread's child forked meanwhile may hold the write end until its own exec: a short wait.
    StartFailure failure;
    ssize_t n;
    do {
        n = read(fds.error[0], &failure, sizeof failure);
    } while (n < 0 && errno == EINTR);
    if (n > 0) {
        int status = 0;
        while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {}
        failure.step[sizeof failure.step - 1] = 0;
        const std::string step = failure.step;
        throw ChildNotStarted("cannot start '" + spec.executable + "' (" +
                                  (step == "chdir" ? "chdir to '" + plan.cwd + "'" : step) + ": " +
                                  std::strerror(failure.error) + ")",
                              failure.error);
    }
    ChildProcess child(pid);
    std::swap(child.stdout_pipe_, fds.out[0]);
    std::swap(child.stderr_pipe_, fds.err[0]);
    return child;
}

ChildProcess::ChildProcess(ChildProcess&& other) noexcept
    : pid_(other.pid_), status_(other.status_), stdout_pipe_(other.stdout_pipe_), stderr_pipe_(other.stderr_pipe_) {
    other.pid_ = -1;
    other.stdout_pipe_ = other.stderr_pipe_ = -1;
}

ChildProcess::~ChildProcess() {
    close_fd(stdout_pipe_);
    close_fd(stderr_pipe_);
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
        if (r == pid_)
            status_ = status;
        else if (r < 0 && errno != EINTR)
            status_ = 0;  // not our child any more: nothing to wait for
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

ChildOutputText ChildProcess::read_to_end() {
    ChildOutputText text;
    int* pipes[2] = {&stdout_pipe_, &stderr_pipe_};
    std::string* targets[2] = {&text.out, &text.err};
    while (stdout_pipe_ >= 0 || stderr_pipe_ >= 0) {
        pollfd ready[2] = {{stdout_pipe_, POLLIN, 0}, {stderr_pipe_, POLLIN, 0}};  // poll skips fd -1
        if (::poll(ready, 2, -1) < 0) {
            if (errno == EINTR) continue;
            break;
        }
        for (int k = 0; k < 2; ++k) {
            if (*pipes[k] < 0 || ready[k].revents == 0) continue;
            char buffer[4096];
            const ssize_t n = read(*pipes[k], buffer, sizeof buffer);
            if (n > 0)
                targets[k]->append(buffer, static_cast<std::size_t>(n));
            else if (n == 0 || errno != EINTR)
                close_fd(*pipes[k]);
        }
    }
    close_fd(stdout_pipe_);
    close_fd(stderr_pipe_);
    text.status = wait();
    return text;
}

ChildSpec captured_command(const std::vector<std::string>& argv) {
    ChildSpec spec;
    spec.executable = argv.at(0);
    spec.args.assign(argv.begin() + 1, argv.end());
    spec.stdout_to = ChildOutput::captured;
    spec.stderr_to = ChildOutput::captured;
    spec.find_in_path = true;
    spec.tied_to_parent = false;
    return spec;
}

ChildOutputText run_to_end(const ChildSpec& spec) { return ChildProcess::spawn(spec).read_to_end(); }

std::string describe_wait_status(int status) {
    if (WIFEXITED(status)) return "exit code " + std::to_string(WEXITSTATUS(status));
    if (WIFSIGNALED(status)) {
        const int sig = WTERMSIG(status);
        const char* name = strsignal(sig);
        return "killed by signal " + std::to_string(sig) + (name ? std::string(" (") + name + ")" : "");
    }
    return "wait status " + std::to_string(status);
}

}  // namespace silo
