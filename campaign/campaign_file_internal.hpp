// What the campaign file's sources share: campaign_file.cpp (validating and expanding a file),
// campaign_file_pieces.cpp (reading its parts: lists, matrices, fragments, analysis options)
// and campaign_file_runs.cpp (putting one run's config together). Internal to campaign/: other
// modules use campaign/campaign_file.hpp.
#pragma once

#include <cstddef>
#include <cstdint>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "campaign/campaign_file.hpp"
#include "db/campaign_db.hpp"

namespace silo::campaign::campaign_file_internal {

using nlohmann::json;

// Validation keeps going after a problem so that one pass reports all of them; the list is
// capped because one mistake in `base` can repeat in every run.
inline constexpr std::size_t kMaxProblems = 20;

class Problems {
public:
    void add(std::string problem) {
        if (seen_.insert(problem).second) list_.push_back(std::move(problem));
    }
    bool empty() const { return list_.empty(); }
    [[noreturn]] void throw_all() const { throw CampaignError(list_); }

private:
    std::vector<std::string> list_;
    std::set<std::string> seen_;
};

std::string quoted(const std::string& field);

// A value quoted in a message: as JSON, non-ASCII escaped, long text cut.
std::string shown(const json& v);

std::string number_text(double value);

// Unknown keys are the commonest mistake (a typo silently ignored would run the wrong physics).
bool check_object(const json& j, const std::string& field, const std::vector<std::string>& allowed,
                  Problems& problems);

// "parent.key", or "key" at the top.
std::string child(const std::string& parent, const std::string& key);

// ---- The pieces (campaign_file_pieces.cpp) ----------------------------------------------------

struct NumberList {
    std::vector<double> values;
    std::string field;  // where they came from, for messages: "matrix.orifice_mm"
};

struct SeedList {
    std::vector<std::uint64_t> values;
    std::string field;
};

// One rectangle of runs: every D with every f, for every seed; optionally with run parameters of
// its own for these discharges (over the shape's `discharge_runs`).
struct MatrixBlock {
    NumberList orifice_mm, rotation_hz;
    SeedList seeds;
    json discharge_runs = json::object();
    std::string field;  // "matrix[1]"
};

// A matrix is one block (a JSON object) or the union of several (an array of objects): the
// paper's own matrix is not a rectangle (more orifices at some rotations, more rotations at one
// orifice). A point that two blocks share is one run.
struct Matrix {
    std::vector<MatrixBlock> blocks;
};

// Reads `matrix` (an object or an array of objects); `fallback` supplies what a shape's own
// single-block matrix leaves out, when the campaign's matrix is a single block.
Matrix read_matrix(const json& j, const std::string& field, const Matrix* fallback,
                   Problems& problems);

// One discharge of a matrix: D, f, the fields they came from (for messages) and its block.
struct MatrixPoint {
    double orifice_mm = 0, rotation_hz = 0;
    std::string orifice_field, rotation_field;  // "matrix[1].orifice_mm[2]"
    const MatrixBlock* block = nullptr;
};

// The seeds of a matrix in order of first appearance, and the discharges of one seed in block
// order: a point that blocks of the same run parameters share once, a point of blocks with
// different ones once per distinct parameters (other runs of the same D and f).
std::vector<std::uint64_t> matrix_seeds(const Matrix& m);
std::vector<MatrixPoint> matrix_points(const Matrix& m, std::uint64_t seed);

// At most this many values in one list of a matrix, and at most kMaxCampaignRuns runs (fills
// and discharges of every shape) in a campaign: 170 times the paper's 588.
inline constexpr std::size_t kMaxMatrixValues = 1000;
inline constexpr std::size_t kMaxCampaignRuns = 100000;
// The runs a matrix can expand to (its fills and the discharges of its blocks, points that
// blocks share counted once per block; at most 10^12 with lists of kMaxMatrixValues and 1000
// blocks): bounded before anything is expanded.
std::size_t matrix_runs_bound(const Matrix& m);

// The object at a dotted path ("silo.diameter"), or nullptr.
const json* find_path(const json& j, const std::string& dotted);

// A fragment of a run config (base, fill_runs, ...); its contents are checked by
// parse_run_config once merged, here only what the campaign reserves.
void check_fragment(const json& j, const std::string& field, bool kind_specific, Problems& problems);

struct Shape {
    std::string label;
    std::string field;  // "shapes[2]"
    json particles = json::object();
    json base = json::object(), fill_runs = json::object(), discharge_runs = json::object();
    Matrix matrix;
};

// A shape label becomes the first part of every task label (and of report file names).
bool valid_label(const std::string& label);

AnalysisOptions read_analysis(const json& j, Problems& problems);

// ---- One run (campaign_file_runs.cpp) ---------------------------------------------------------

// One run to put together: its shape's fragments and its point (the L/d is known once the
// run's config is resolved).
struct RunRequest {
    const Shape* shape;
    db::TaskKind kind;
    CampaignPoint point;
    std::string orifice_field, rotation_field;  // a discharge's D and f in the file, for messages
    const MatrixBlock* block = nullptr;           // a discharge's block (its own run parameters)
};

// "shape/fill/s1", "shape/D25/f0.5/s1": the run's name and label.
std::string task_label(const RunRequest& r);

// Builds, validates (parse_run_config) and writes out in full one run's config. Returns false
// after recording the problem.
bool resolve_run(const json& file, const RunRequest& r, json& resolved, double& aspect_ratio,
                 Problems& problems);

}  // namespace silo::campaign::campaign_file_internal
