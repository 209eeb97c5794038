// Programs the tests start (`silo`, the HDF5 mutator), with the product's own way of starting
// programs (process/child_process.hpp): one running beside the test with stdout and stderr in
// files of their own, or one run to its end.
#pragma once

#include <sys/wait.h>

#include <filesystem>
#include <string>
#include <vector>

#include "process/child_process.hpp"
#include "tests/common/read_file.hpp"

namespace silo::test {

// The exit code of a wait status, or 128 + the signal that killed the child (as a shell says).
inline int exit_code_of(int status) { return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status); }

// argv[0] a path; stdout and stderr into fresh files `output_prefix`.out and .err; `environment`
// ("NAME=value") added to this process's.
inline ChildSpec child_spec(const std::vector<std::string>& argv, const std::filesystem::path& output_prefix,
                            const std::vector<std::string>& environment = {}) {
    ChildSpec spec;
    spec.executable = argv.at(0);
    spec.args.assign(argv.begin() + 1, argv.end());
    spec.log_file = output_prefix.string() + ".out";
    spec.error_file = output_prefix.string() + ".err";
    spec.stderr_to = ChildOutput::error_file;
    spec.append_to_log = false;
    spec.environment = environment;
    return spec;
}

// A program running beside the test; killed and reaped when it goes out of scope.
class Process {
public:
    Process(const std::vector<std::string>& argv, const std::filesystem::path& output_prefix,
            const std::vector<std::string>& environment = {})
        : spec_(child_spec(argv, output_prefix, environment)), child_(ChildProcess::spawn(spec_)) {}
    void kill(int signal) { child_.kill(signal); }
    int wait() { return child_.wait(); }                     // the wait status, at the end
    int exit_code() { return exit_code_of(child_.wait()); }  // waits for the end
    std::string out() const { return read_file(spec_.log_file); }
    std::string err() const { return read_file(spec_.error_file); }
    pid_t pid() const { return child_.pid(); }

private:
    ChildSpec spec_;
    ChildProcess child_;
};

// What a program run to its end said: its exit code (exit_code_of), stdout and stderr.
struct Ran {
    int code;
    std::string out, err;
};

// Runs argv (argv[0] a path) to its end with its output captured.
inline Ran run_to_end(const std::vector<std::string>& argv) {
    ChildSpec spec = captured_command(argv);
    spec.find_in_path = false;
    const ChildOutputText done = silo::run_to_end(spec);
    return {exit_code_of(done.status), done.out, done.err};
}

}  // namespace silo::test
