// The analysis files read back from disk (docs/security.md, "What comes back from disk"):
// analysis.h5 (the campaign's orifice averages, a_eff, bottom alignment), field_bins.h5 (the
// stationary window's map) and cg_fields.h5 / cg_window.h5 (the report's field maps). Each is
// written valid by its own writer, then one object is damaged by tests/hostile/mutate_hdf5_file
// (missing, another rank or extent, text, 2^40 values declared, NaN, an attribute turned into an
// array) or the file is truncated: the reader must throw a std::runtime_error naming the file,
// the object and what it expected, never crash, read out of bounds or size a buffer by the
// file's word (std::bad_alloc is not a runtime_error, so it fails the test).
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "analysis/cg_output.hpp"
#include "analysis/field_bins.hpp"
#include "analysis/in_run_analysis.hpp"
#include "reports/field_frames.hpp"
#include "tests/common/cg_grid.hpp"
#include "tests/common/child_runs.hpp"
#include "tests/common/temp_dir.hpp"

namespace {

using silo::test::TempDir;
namespace fs = std::filesystem;
using namespace silo::analysis;
using silo::test::small_grid;

CgFields fields_at(const CgOptions& o, double t) {
    CgFields f = make_empty_fields(o);
    f.snapshot_count = 1;
    f.time = f.time_first = f.time_last = t;
    for (double& v : f.packing_fraction) v = 0.5;
    return f;
}

// Three instants, two pairs of a_eff bins (4 bins), one field map.
void write_in_run(const fs::path& path) {
    InRunSeries s;
    s.options.interval = 0.05;
    s.options.d_star = 0.01;
    s.options.radius = 0.005;
    s.options.region = {0.03, 0.01};
    s.options.aeff.bins = 4;
    s.options.fields.half_width = 0.1;
    s.time = {0.05, 0.1, 0.15};
    s.orifice.resize(3);
    for (OrificeAverages& a : s.orifice) a.samples = 2;
    s.pair_begin = {0.05, 0.1};
    s.pair_end = {0.1, 0.15};
    s.aeff = {AccelerationBins(4), AccelerationBins(4)};
    s.field_centres = {0.1};
    s.bottom_rods = {0, 1, 2};
    s.bottom_sum = {0, 1, 2};
    s.bottom_sum2 = {0, 1, 4};
    write_in_run_series(path, s);
}

// Five bins of 0.25 s.
void write_bins(const fs::path& path) {
    const CgOptions o = small_grid();
    FieldBins bins(o, 0.25, 100);
    for (int k = 0; k <= 24; ++k) bins.add(0.05 * k, fields_at(o, 0.05 * k));
    bins.write(path);
}

void write_cg(const fs::path& path) {
    const CgOptions o = small_grid();
    const std::vector<CgFields> frames = {fields_at(o, 0.5), fields_at(o, 1.0)};
    write_cg_fields(path, frames);
}

struct Kind {
    const char* name;
    std::function<void(const fs::path&)> write;
    std::function<void(const fs::path&)> read;
};

const Kind kKinds[] = {
    {"analysis.h5", write_in_run, [](const fs::path& p) { (void)read_in_run_series(p); }},
    {"field_bins.h5", write_bins, [](const fs::path& p) { (void)FieldBins::read(p); }},
    {"cg_fields.h5", write_cg, [](const fs::path& p) { (void)silo::reports::read_cg_file(p, {}); }},
};

struct Case {
    const char* file;
    const char* mutation;  // of mutate_hdf5_file, or "truncate"
    const char* path;
    const char* name;                  // an attribute's, or ""
    std::vector<std::string> message;  // besides the file's name
};

const std::vector<Case> kCases = {
    {"analysis.h5", "drop", "/orifice/time", "", {"/orifice/time", "missing"}},
    {"analysis.h5", "huge", "/orifice/time", "", {"/orifice/time", "1099511627776", "more than this file can hold"}},
    {"analysis.h5", "rank", "/orifice/time", "", {"/orifice/time", "3 x 2", "expected a list"}},
    {"analysis.h5", "nan", "/orifice/time", "", {"/orifice/time", "nan", "expected finite"}},
    {"analysis.h5", "short", "/orifice/v_z", "", {"/orifice/v_z", "is 2, expected 3"}},
    {"analysis.h5", "short", "/bottom/rods", "", {"/bottom/rods", "is 2, expected 3"}},
    {"analysis.h5", "strings", "/orifice/samples", "", {"/orifice/samples", "expected integers"}},
    {"analysis.h5", "short", "/aeff/sum", "", {"/aeff/sum", "is 1 x 4, expected 2 x 4"}},
    {"analysis.h5", "huge", "/aeff/pair_begin", "", {"/aeff/pair_begin", "more than this file can hold"}},
    {"analysis.h5", "short", "/aeff/pair_end", "", {"/aeff/pair_end", "expected 2"}},
    {"analysis.h5", "nan", "/fields/centres", "", {"/fields/centres", "expected finite"}},
    {"analysis.h5", "drop", "/fields", "", {"group /fields", "missing"}},
    {"analysis.h5", "attr_array", "/", "interval", {"attribute /interval", "1000 values", "expected one number"}},
    {"analysis.h5", "attr_array", "/", "format", {"attribute /format", "not one short text"}},
    {"analysis.h5", "attr_nan", "/aeff", "bins", {"attribute /aeff/bins", "expected a finite number"}},
    {"analysis.h5", "attr_nan", "/", "d_star", {"attribute /d_star", "expected a finite number"}},
    {"analysis.h5", "truncate", "", "", {"cannot be"}},
    {"field_bins.h5", "huge", "/index", "", {"/index", "more than this file can hold"}},
    {"field_bins.h5", "rank", "/index", "", {"/index", "expected a list"}},
    {"field_bins.h5", "short", "/time_first", "", {"/time_first", "is 4, expected 5"}},
    {"field_bins.h5", "nan", "/time_sum", "", {"/time_sum", "expected finite"}},
    {"field_bins.h5", "short", "/momentum", "", {"/momentum", "is 4 x 12 x 3, expected 5 x 12 x 3"}},
    {"field_bins.h5", "rank", "/density", "", {"/density", "is 5 x 2, expected 5 x 12"}},
    {"field_bins.h5", "strings", "/snapshot_count", "", {"/snapshot_count", "expected integers"}},
    {"field_bins.h5", "drop", "/contact_stress", "", {"/contact_stress", "missing"}},
    {"field_bins.h5", "attr_nan", "/", "r_max", {"attribute /r_max", "expected a finite number"}},
    {"field_bins.h5", "attr_nan", "/", "bin_width", {"attribute /bin_width", "expected a finite number"}},
    {"field_bins.h5", "attr_array", "/", "nr", {"attribute /nr", "expected one number"}},
    {"field_bins.h5", "truncate", "", "", {"cannot be"}},
    {"cg_fields.h5", "huge", "/grid/r", "", {"/grid/r", "more than this file can hold"}},
    {"cg_fields.h5", "rank", "/grid/z", "", {"/grid/z", "expected a list"}},
    {"cg_fields.h5", "nan", "/grid/r", "", {"/grid/r", "expected finite"}},
    {"cg_fields.h5", "drop", "/grid", "", {"group /grid", "missing"}},
    {"cg_fields.h5", "short", "/frame_0001/packing_fraction", "", {"/frame_0001/packing_fraction", "expected 4 x 3"}},
    {"cg_fields.h5", "strings", "/frame_0000/velocity_z", "", {"/frame_0000/velocity_z", "expected floating-point"}},
    {"cg_fields.h5", "huge", "/frame_0000/velocity_r", "", {"/frame_0000/velocity_r", "expected 4 x 3"}},
    {"cg_fields.h5", "drop", "/frame_0000/nematic_order", "", {"/frame_0000/nematic_order", "missing"}},
    {"cg_fields.h5", "attr_nan", "/frame_0000", "time", {"attribute /frame_0000/time", "expected a finite number"}},
    {"cg_fields.h5", "attr_array", "/frame_0001", "time_first", {"attribute /frame_0001/time_first", "one number"}},
    {"cg_fields.h5", "truncate", "", "", {"cannot be"}},
};

const Kind& kind_of(const std::string& file) {
    for (const Kind& k : kKinds)
        if (file == k.name) return k;
    throw std::logic_error("no writer for " + file);
}

void damage(const fs::path& path, const Case& c) {
    if (std::string(c.mutation) == "truncate") {
        fs::resize_file(path, fs::file_size(path) / 2);
        return;
    }
    std::vector<std::string> argv = {MUTATE_HDF5_FILE, path.string(), c.mutation, c.path};
    if (*c.name) argv.push_back(c.name);
    const silo::test::Ran ran = silo::test::run_to_end(argv);
    ASSERT_EQ(ran.code, 0) << path << " " << c.mutation << " " << c.path << " " << c.name << ": " << ran.err;
}

TEST(AnalysisFiles, EachValidFileReads) {
    TempDir dir("analysis_files_valid");
    for (const Kind& k : kKinds) {
        const fs::path path = dir.sub(k.name);
        k.write(path);
        EXPECT_NO_THROW(k.read(path)) << k.name;
    }
}

TEST(AnalysisFiles, EachDamageIsRefusedByName) {
    TempDir dir("analysis_files_damaged");
    for (const Case& c : kCases) {
        const std::string what = std::string(c.file) + " " + c.mutation + " " + c.path + " " + c.name;
        const fs::path path = dir.sub(std::string("case_") + c.file);
        fs::remove(path);
        kind_of(c.file).write(path);
        damage(path, c);
        try {
            kind_of(c.file).read(path);
            ADD_FAILURE() << what << ": read";
        } catch (const std::runtime_error& e) {
            const std::string message = e.what();
            EXPECT_NE(message.find(path.string()), std::string::npos) << what << ": " << message;
            for (const std::string& part : c.message)
                EXPECT_NE(message.find(part), std::string::npos) << what << ": '" << part << "' not in " << message;
        }
    }
}

}  // namespace
