// A task directory's lock (layout::task_lock), taken by the local runner's workers and by the
// Slurm worker alike, and held by the `silo simulate` child too (it inherits the fd as 3, 4, ...).
// flock locks belong to the open file, so it stays held until both are gone: a new attempt
// cannot start while a child of a dead runner is still writing.
#pragma once

#include <fcntl.h>
#include <sys/file.h>
#include <sys/types.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>

namespace silo::campaign {

class RunLock {
public:
    // nullopt if another process holds it; throws if the lock file cannot be opened.
    static std::optional<RunLock> try_acquire(const std::filesystem::path& path) {
        return acquire_within(path, std::chrono::seconds(0));
    }
    // Tries every 0.1 s for `wait` (a Slurm element may start while the previous holder of the
    // directory is still ending).
    static std::optional<RunLock> acquire_within(const std::filesystem::path& path, std::chrono::seconds wait) {
        const int fd = open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
        if (fd < 0) throw std::runtime_error("cannot open '" + path.string() + "': " + std::strerror(errno));
        const auto tries = std::max<long long>(1, 10 * wait.count());
        for (long long k = 0; k < tries; ++k) {
            if (flock(fd, LOCK_EX | LOCK_NB) == 0) return RunLock(fd);
            if (k + 1 < tries) std::this_thread::sleep_for(std::chrono::milliseconds(100));
        }
        close(fd);
        return std::nullopt;
    }
    RunLock(RunLock&& other) noexcept : fd_(other.fd_) { other.fd_ = -1; }
    RunLock& operator=(RunLock&&) = delete;
    RunLock(const RunLock&) = delete;
    ~RunLock() {
        if (fd_ >= 0) close(fd_);
    }
    int fd() const { return fd_; }
    // For people looking at a stuck directory: who holds it.
    void note_holder(pid_t pid) const {
        const std::string text = std::to_string(pid) + "\n";
        if (ftruncate(fd_, 0) == 0) (void)!pwrite(fd_, text.data(), text.size(), 0);
    }

private:
    explicit RunLock(int fd) : fd_(fd) {}
    int fd_;
};

}  // namespace silo::campaign
