// The task directory's lock (campaign/run_lock.hpp): one holder at a time, held on by a child
// that inherited it, and the Slurm worker's wait for a holder that is ending.
#include <signal.h>

#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "campaign/run_lock.hpp"
#include "process/child_process.hpp"
#include "tests/common/temp_dir.hpp"

namespace silo::campaign {
namespace {

using std::chrono::seconds;
using test::TempDir;

TEST(RunLock, IsHeldByOneOpenFileAtATime) {
    TempDir tmp;
    std::optional<RunLock> first = RunLock::try_acquire(tmp / "lock");
    ASSERT_TRUE(first);
    EXPECT_FALSE(RunLock::try_acquire(tmp / "lock")) << "a second holder while the first holds it";
    first.reset();
    EXPECT_TRUE(RunLock::try_acquire(tmp / "lock")) << "free again once the first is gone";
}

TEST(RunLock, StaysHeldByAChildThatInheritedIt) {
    TempDir tmp;
    std::optional<RunLock> lock = RunLock::try_acquire(tmp / "lock");
    ASSERT_TRUE(lock);
    ChildSpec spec;
    spec.executable = "/bin/sleep";
    spec.args = {"30"};
    spec.log_file = "/dev/null";
    spec.pass_fds = {lock->fd()};
    ChildProcess child = ChildProcess::spawn(spec);
    lock.reset();
    EXPECT_FALSE(RunLock::try_acquire(tmp / "lock")) << "the child's copy of the file holds it";
    child.kill(SIGKILL);
    child.wait();
    EXPECT_TRUE(RunLock::try_acquire(tmp / "lock"));
}

TEST(RunLock, WaitsForAHolderThatLetsGoInTime) {
    TempDir tmp;
    std::optional<RunLock> holder = RunLock::try_acquire(tmp / "lock");
    ASSERT_TRUE(holder);
    std::thread release([&] {
        std::this_thread::sleep_for(std::chrono::milliseconds(300));
        holder.reset();
    });
    EXPECT_TRUE(RunLock::acquire_within(tmp / "lock", seconds(5)));
    release.join();
}

TEST(RunLock, GivesUpOnAHolderThatKeepsIt) {
    TempDir tmp;
    const std::optional<RunLock> holder = RunLock::try_acquire(tmp / "lock");
    ASSERT_TRUE(holder);
    const auto start = std::chrono::steady_clock::now();
    EXPECT_FALSE(RunLock::acquire_within(tmp / "lock", seconds(1)));
    EXPECT_GE(std::chrono::steady_clock::now() - start, std::chrono::milliseconds(800)) << "it did not wait";
}

TEST(RunLock, AnUnopenableLockFileIsAnErrorNamingIt) {
    TempDir tmp;
    try {
        RunLock::try_acquire(tmp / "missing" / "lock");
        FAIL() << "a lock in a directory that does not exist";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find((tmp / "missing" / "lock").string()), std::string::npos) << e.what();
    }
}

}  // namespace
}  // namespace silo::campaign
