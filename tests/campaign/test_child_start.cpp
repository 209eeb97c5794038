// Children that cannot be started (issue 41): a missing or non-executable `silo`, a working
// directory that is gone, fork refused by a process limit. ChildProcess::spawn must say which
// step failed and why, and the runner must pause with its tasks given back (no attempt charged)
// instead of failing every task of the campaign one after the other.
#include <fcntl.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <sstream>

#include "campaign/child_process.hpp"
#include "campaign/layout.hpp"
#include "campaign/runner.hpp"
#include "db/sqlite.hpp"
#include "tests/campaign/campaign_test_util.hpp"

namespace silo::campaign {
namespace {

namespace fs = std::filesystem;
using test::read_file;
using test::TempDir;
using test::write_file;

// spawn's message for `executable`, or "" if it started (the child is then waited for).
std::string start_failure(const std::string& executable, const fs::path& log, const fs::path& cwd = "/") {
    try {
        ChildProcess child = ChildProcess::spawn({executable, {}, cwd, log, {}});
        child.wait();
        return "";
    } catch (const ChildNotStarted& e) {
        return e.what();
    }
}

TEST(ChildStart, AMissingExecutableIsNamedWithTheSystemsReason) {
    TempDir tmp;
    const std::string missing = (tmp / "no-such-silo").string();
    const std::string why = start_failure(missing, tmp / "log");
    EXPECT_NE(why.find(missing), std::string::npos) << why;
    EXPECT_NE(why.find("exec: No such file or directory"), std::string::npos) << why;
    // The task's log says it too, for whoever reads the log and not the runner's output.
    EXPECT_NE(read_file(tmp / "log").find("cannot start '" + missing + "': exec: No such file or directory"),
              std::string::npos);
}

TEST(ChildStart, AFileWithoutExecutePermissionIsRefusedEvenToRoot) {
    TempDir tmp;
    const fs::path file = tmp / "silo";
    write_file(file, "#!/bin/sh\nexit 0\n");
    fs::permissions(file, fs::perms::owner_read | fs::perms::owner_write);  // no x bit anywhere
    const std::string why = start_failure(file.string(), tmp / "log");
    EXPECT_NE(why.find("exec: Permission denied"), std::string::npos) << why;
    // With the bit, the very same file starts: the refusal was the permission, nothing else.
    fs::permissions(file, fs::perms::owner_all);
    EXPECT_EQ(start_failure(file.string(), tmp / "log"), "");
}

TEST(ChildStart, AnExecutableThatIsNoProgramIsRefused) {
    TempDir tmp;
    const fs::path file = tmp / "silo";
    write_file(file, "this is not a program\n");  // no #! line, no ELF header
    fs::permissions(file, fs::perms::owner_all);
    const std::string why = start_failure(file.string(), tmp / "log");
    EXPECT_NE(why.find("exec: Exec format error"), std::string::npos) << why;
}

TEST(ChildStart, AWorkingDirectoryThatIsGoneIsNamed) {
    TempDir tmp;
    const std::string why = start_failure("/bin/true", tmp / "log", tmp / "gone");
    EXPECT_NE(why.find("chdir to '" + (tmp / "gone").string() + "'"), std::string::npos) << why;
    EXPECT_NE(why.find("No such file or directory"), std::string::npos) << why;
}

// Runs `body` in a forked process (to change its limits or its user without touching the test
// process) and returns its exit code; 77 means "cannot test this here".
template <class Body>
int in_child_process(Body body) {
    const pid_t pid = fork();
    if (pid == 0) _exit(body());
    int status = 0;
    waitpid(pid, &status, 0);
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

TEST(ChildStart, PassedFilesArriveWithAFewFileDescriptorsAllowed) {
    // The passed lock goes to fd 3 through a copy above every target. That copy must stay
    // below RLIMIT_NOFILE: at 1024 (a common default) a fixed "fd 1024" failed every task.
    TempDir tmp;
    const int code = in_child_process([&] {
        const rlimit limit{64, 64};
        if (setrlimit(RLIMIT_NOFILE, &limit) != 0) return 77;
        const int fd = open((tmp / "lock").c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
        try {
            ChildProcess child =
                ChildProcess::spawn({"/bin/sh", {"-c", "test -e /proc/self/fd/3 && ! test -e /proc/self/fd/5"}, "/",
                                     tmp / "log", {fd}});
            const int status = child.wait();
            return WIFEXITED(status) ? WEXITSTATUS(status) : 100;
        } catch (const std::exception&) {
            return 101;
        }
    });
    EXPECT_EQ(code, 0) << "1: fd 3 missing or fd 5 leaked; 101: not started; log: " << read_file(tmp / "log");
}

TEST(ChildStart, AForkRefusedByTheProcessLimitIsNamed) {
    // RLIMIT_NPROC does not bind root: as root the check runs as nobody.
    const int code = in_child_process([] {
        if (geteuid() == 0 && (setgid(65534) != 0 || setuid(65534) != 0)) return 77;
        const rlimit none{0, 0};
        if (setrlimit(RLIMIT_NPROC, &none) != 0) return 77;
        try {
            ChildProcess child = ChildProcess::spawn({"/bin/true", {}, "/", "/dev/null", {}});
            child.wait();
            return 1;  // started: the limit did not hold
        } catch (const ChildNotStarted& e) {
            const std::string why = e.what();
            return why.find("fork: Resource temporarily unavailable") != std::string::npos ? 0 : 2;
        }
    });
    if (code == 77) GTEST_SKIP() << "cannot become an unprivileged user or set RLIMIT_NPROC here";
    EXPECT_EQ(code, 0) << "1: fork was not refused; 2: refused with another message";
}

long long scalar(const fs::path& dir, const std::string& sql) {
    db::Connection c = db::Connection::open(layout::database(dir));
    db::Statement s = c.prepare(sql);
    return s.step() ? s.get<long long>(0) : -1;
}

TEST(ChildStart, TheRunnerPausesWithEveryTaskGivenBackAndTheCampaignGoesOnAfterwards) {
    TempDir tmp;
    const fs::path dir = test::init_dir(tmp, "camp", test::tiny_campaign({0.0}));
    for (const std::string& executable : {(tmp / "missing").string(), std::string("/etc/passwd")}) {
        RunnerOptions options;
        options.campaign_dir = dir;
        options.simulate_executable = executable;
        options.display = RunnerOptions::Display::none;
        std::ostringstream display;
        const RunnerReport report = run_campaign(options, display);
        EXPECT_NE(report.cannot_start.find(executable), std::string::npos) << report.cannot_start;
        EXPECT_FALSE(report.disk_full);
        EXPECT_EQ(report.failed_attempts, 0);
        // Not one attempt charged, nothing failed or left running, the reason on record.
        EXPECT_EQ(scalar(dir, "SELECT COUNT(*) FROM tasks WHERE state = 'pending' AND attempts = 0"), 2);
        EXPECT_EQ(scalar(dir, "SELECT COUNT(*) FROM events WHERE kind = 'not_started' AND message LIKE '%" +
                                  executable + "%'"),
                  1);
    }
    // With `silo` itself the campaign goes on where it was.
    const auto ran = test::run_silo({"campaign", "run", dir.string(), "--max-tasks", "1", "--progress", "none"},
                                    tmp / "run");
    EXPECT_EQ(ran.code, 0) << ran.err;
    EXPECT_EQ(scalar(dir, "SELECT attempts FROM tasks WHERE kind = 'fill' AND state = 'done'"), 1);
}

}  // namespace
}  // namespace silo::campaign
