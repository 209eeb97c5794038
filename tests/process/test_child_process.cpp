// Starting programs (process/child_process.hpp) as its callers need it: the runner's tasks (log,
// passed locks, tied to the runner), the Slurm commands (both streams captured), nvidia-smi
// (found in PATH), gnuplot (a fresh log in a working directory) and the tests' `silo` children
// (stdout and stderr in files of their own, variables added to the environment).
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <cerrno>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "process/child_process.hpp"
#include "tests/common/read_file.hpp"
#include "tests/common/temp_dir.hpp"

namespace silo {
namespace {

namespace fs = std::filesystem;
using test::read_file;
using test::TempDir;

// A path, not looked up in PATH (captured_command looks it up).
ChildSpec captured(const std::string& executable, std::vector<std::string> args) {
    args.insert(args.begin(), executable);
    ChildSpec spec = captured_command(args);
    spec.find_in_path = false;
    return spec;
}

int exit_code(int status) { return WIFEXITED(status) ? WEXITSTATUS(status) : -1; }

TEST(ChildProcess, CapturesStdoutAndStderrApartWithTheExitCode) {
    const ChildOutputText done = run_to_end(captured("/bin/sh", {"-c", "printf out; printf err >&2; exit 3"}));
    EXPECT_EQ(done.out, "out");
    EXPECT_EQ(done.err, "err");
    EXPECT_EQ(exit_code(done.status), 3);
}

TEST(ChildProcess, ReadsBothStreamsWhileTheChildFillsThem) {
    // 1 MB on stderr before stdout: a parent that read stdout to its end first would wait
    // forever on a child blocked writing a full stderr pipe (64 KiB).
    const ChildOutputText done =
        run_to_end(captured("/bin/sh", {"-c", "head -c 1000000 /dev/zero >&2; head -c 1000000 /dev/zero"}));
    EXPECT_EQ(done.err.size(), 1000000u);
    EXPECT_EQ(done.out.size(), 1000000u);
    EXPECT_EQ(exit_code(done.status), 0);
}

TEST(ChildProcess, FindsANameInPathOnlyWhenAskedTo) {
    ChildSpec spec = captured("sh", {"-c", "printf found"});
    try {
        ChildProcess::spawn(spec);
        ADD_FAILURE() << "'sh' without find_in_path started: it must be a path then";
    } catch (const ChildNotStarted& e) {
        EXPECT_EQ(e.error(), ENOENT) << e.what();
    }
    spec.find_in_path = true;
    EXPECT_EQ(run_to_end(spec).out, "found");
}

TEST(ChildProcess, SkipsAFileInPathThatMayNotBeRunAndReportsItIfNothingElseIsFound) {
    TempDir tmp;
    fs::create_directories(tmp / "a");
    fs::create_directories(tmp / "b");
    for (const char* dir : {"a", "b"}) {
        std::ofstream(tmp / dir / "prog") << "#!/bin/sh\nprintf " << dir << "\n";
    }
    fs::permissions(tmp / "b" / "prog", fs::perms::owner_all);  // a/prog has no x bit
    const char* old_path = std::getenv("PATH");
    const std::string saved = old_path ? old_path : "";
    ChildSpec spec = captured("prog", {});
    spec.find_in_path = true;
    setenv("PATH", ((tmp / "a").string() + ":" + (tmp / "b").string()).c_str(), 1);
    EXPECT_EQ(run_to_end(spec).out, "b");
    setenv("PATH", (tmp / "a").c_str(), 1);
    try {
        ChildProcess::spawn(spec);
        ADD_FAILURE() << "a file without the x bit was run";
    } catch (const ChildNotStarted& e) {
        EXPECT_EQ(e.error(), EACCES) << e.what();
    }
    setenv("PATH", saved.c_str(), 1);
}

TEST(ChildProcess, AppendsToTheLogOrStartsItAfresh) {
    TempDir tmp;
    ChildSpec spec;
    spec.executable = "/bin/sh";
    spec.args = {"-c", "echo new; echo problem >&2"};
    spec.log_file = tmp / "log";
    spec.tied_to_parent = false;
    std::ofstream(tmp / "log") << "old\n";
    ChildProcess::spawn(spec).wait();
    EXPECT_EQ(read_file(tmp / "log"), "old\nnew\nproblem\n");
    spec.append_to_log = false;
    ChildProcess::spawn(spec).wait();
    EXPECT_EQ(read_file(tmp / "log"), "new\nproblem\n");
}

TEST(ChildProcess, KeepsStderrApartInAFileOfItsOwn) {
    TempDir tmp;
    ChildSpec spec;
    spec.executable = "/bin/sh";
    spec.args = {"-c", "echo new; echo problem >&2"};
    spec.log_file = tmp / "out";
    spec.error_file = tmp / "err";
    spec.stderr_to = ChildOutput::error_file;
    spec.append_to_log = false;
    spec.tied_to_parent = false;
    std::ofstream(tmp / "err") << "old\n";
    ChildProcess::spawn(spec).wait();
    EXPECT_EQ(read_file(tmp / "out"), "new\n");
    EXPECT_EQ(read_file(tmp / "err"), "problem\n");
}

TEST(ChildProcess, AddsToTheEnvironmentReplacingTheParentsValueOfAName) {
    setenv("SILO_TEST_INHERITED", "parent", 1);
    setenv("SILO_TEST_REPLACED", "parent", 1);
    ChildSpec spec = captured("/bin/sh", {"-c", "env | grep '^SILO_TEST_' | sort"});
    EXPECT_EQ(run_to_end(spec).out, "SILO_TEST_INHERITED=parent\nSILO_TEST_REPLACED=parent\n");
    spec.environment = {"SILO_TEST_REPLACED=child", "SILO_TEST_ADDED=1"};
    EXPECT_EQ(run_to_end(spec).out, "SILO_TEST_ADDED=1\nSILO_TEST_INHERITED=parent\nSILO_TEST_REPLACED=child\n");
    unsetenv("SILO_TEST_INHERITED");
    unsetenv("SILO_TEST_REPLACED");
}

TEST(ChildProcess, RunsInTheWorkingDirectoryGiven) {
    TempDir tmp;
    ChildSpec spec = captured("/bin/sh", {"-c", "pwd -P"});
    spec.working_dir = tmp.path();
    EXPECT_EQ(run_to_end(spec).out, fs::canonical(tmp.path()).string() + "\n");
}

TEST(ChildProcess, ClosesDescriptorsNotPassedEvenWithoutCloseOnExec) {
    const int inheritable = open("/dev/null", O_RDONLY);  // no O_CLOEXEC: exec alone would keep it
    ASSERT_GE(inheritable, 0);
    const std::string probe = "test -e /proc/self/fd/" + std::to_string(inheritable);
    ASSERT_EQ(exit_code(std::system(probe.c_str())), 0) << "the shell of system() inherits it";
    EXPECT_EQ(exit_code(run_to_end(captured("/bin/sh", {"-c", probe})).status), 1);
    close(inheritable);
}

// The process group field of /proc/PID/stat (the fifth).
pid_t process_group_in(const std::string& stat) {
    std::istringstream fields(stat.substr(stat.rfind(')') + 1));
    std::string state;
    pid_t parent = 0, group = 0;
    fields >> state >> parent >> group;
    return group;
}

TEST(ChildProcess, ATiedChildHasItsOwnProcessGroupAnUntiedOneSharesThisOne) {
    ChildSpec spec = captured("/bin/cat", {"/proc/self/stat"});
    ChildProcess untied = ChildProcess::spawn(spec);
    EXPECT_EQ(process_group_in(untied.read_to_end().out), getpgrp());
    spec.tied_to_parent = true;
    ChildProcess tied = ChildProcess::spawn(spec);
    const pid_t pid = tied.pid();
    EXPECT_EQ(process_group_in(tied.read_to_end().out), pid);
}

}  // namespace
}  // namespace silo
