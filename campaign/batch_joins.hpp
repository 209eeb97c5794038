// Runs joining a running batch: the protocol between the campaign runner, which owns the
// database and claims the tasks, and the batch's `silo simulate --batch FILE --join-dir DIR`
// child, which has no database and takes the runs up at the end of a chunk of steps. One
// directory per batch, DIR = DIR/batches/<name>.joins/ (layout: beside the batch file):
//   <n>.request.json  written (atomically) by the runner: one {"config", "out"} entry, paths
//                     relative to the batch file's directory, as in the batch file itself
//   <n>.taken         the request, renamed by the child as it takes it up (so it is read once)
//   <n>.answer.json   written by the child once the run has joined or was refused:
//                     {"joined": true} or {"joined": false, "reason": "..."}
// The child takes requests up while it has fewer runs going than its --batch-size; the runner
// keeps a few requests waiting (waiting_requests), so that a run joins at the very end of chunk
// where a member finished. The runner marks the task running when the answer says joined, and
// gives back a task whose request has no answer when the child has exited. The files are input to the child like its
// batch file: a request names nothing outside the child's working directory (DIR/tasks), and
// anything else in the directory is ignored (docs/security.md).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace silo::campaign::batch_joins {

// How many requests the runner keeps waiting for a batch of batch_size: enough for the members
// that finish at one chunk end to be replaced there, few enough that a worker does not hold
// back tasks that another (another GPU) could run.
inline int waiting_requests(int batch_size) { return 1 + batch_size / 8; }

// DIR/batches/<name>.joins for the batch file DIR/batches/<name>.json.
std::filesystem::path join_dir(const std::filesystem::path& batch_file);

// ---- The runner's side -------------------------------------------------------------------------

// Writes request n.
void write_request(const std::filesystem::path& dir, int n, const nlohmann::json& entry);

struct Answer {
    bool joined = false;
    std::string reason;  // why not
};
// Request n's answer, once the child has written it.
std::optional<Answer> read_answer(const std::filesystem::path& dir, int n);

// Removes request n (as written or taken) and its answer.
void remove_request(const std::filesystem::path& dir, int n);

// The batch that a run waits to join, for `campaign status`: the name of the join directory under
// `batches_dir` holding a request (written or taken) whose "out" is `out` and that has no answer
// yet; none if no such request exists.
std::optional<std::string> awaited_batch(const std::filesystem::path& batches_dir, const std::string& out);

// ---- The child's side --------------------------------------------------------------------------

struct TakenRequest {
    int n = 0;
    std::optional<nlohmann::json> entry;  // none: the file was not JSON (problem says why)
    std::string problem;
};
// Takes up to `most` requests not yet taken, in the order of n (renamed to <n>.taken).
std::vector<TakenRequest> take_requests(const std::filesystem::path& dir, int most);

void write_answer(const std::filesystem::path& dir, int n, bool joined, const std::string& reason);

}  // namespace silo::campaign::batch_joins
