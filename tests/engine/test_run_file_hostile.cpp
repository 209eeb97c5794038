// A run file read back is input (docs/security.md, "What comes back from disk"): every dataset's
// rank, columns, element class and size is checked before a buffer is sized, the tables of a
// snapshot must agree with each other, and a bad file is an exception naming the dataset, never
// a read out of bounds. Each case rewrites one object of a valid file as a damaged or hostile
// one would hold it; the unchanged file reads back (the rule's "agrees" side).
#include "engine/io/run_file.hpp"

#include <gtest/gtest.h>
#include <hdf5.h>

#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "tests/common/temp_dir.hpp"

using namespace silo;

namespace {

const std::string kSnap = "/snapshots/000000";

std::string write_valid_file(const std::string& path, int particles) {
    RunFileWriter w = RunFileWriter::create(path, R"({"protocol": "fill"})", {0.005, 0, 5e-7, 1e-3, 0.01},
                                            {"time", "kinetic_energy"});
    Snapshot s;
    s.time = 0.25;
    s.step = 10;
    for (int p = 0; p < particles; ++p) {
        s.id.push_back(p);
        s.position.push_back({0.001 * p, 0, 0.01});
        s.velocity.push_back({0, 0, -0.1});
        s.axis.push_back({0, 0, 1});
        s.angular_velocity.push_back({0, 0, 0});
    }
    s.contacts.push_back({0, 1, {0, 0, 0.01}, {0, 0, 1}});
    s.contacts.push_back({1, kWallBottom, {0, 0, 0}, {0, 0, 2}});
    w.write_snapshot(s);
    w.append_exits({{3, 0.5, 1e-3, {0, 0, -1}}, {4, 0.6, 1e-3, {0, 0, -1}}});
    w.flush();
    return path;
}

// Replaces dataset `path` by one of `type` and `dims` holding `value` everywhere.
void replace(const std::string& file_path, const std::string& path, hid_t type, std::vector<hsize_t> dims,
             double value, bool unwritten = false) {
    const hid_t file = H5Fopen(file_path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(file, 0);
    H5Ldelete(file, path.c_str(), H5P_DEFAULT);
    const hid_t space = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
    const hid_t plist = H5Pcreate(H5P_DATASET_CREATE);
    if (unwritten) {
        std::vector<hsize_t> chunk = dims;
        chunk[0] = 1024;
        H5Pset_chunk(plist, static_cast<int>(chunk.size()), chunk.data());
    }
    const hid_t set = H5Dcreate2(file, path.c_str(), type, space, H5P_DEFAULT, plist, H5P_DEFAULT);
    ASSERT_GE(set, 0);
    if (!unwritten) {
        hsize_t n = 1;
        for (hsize_t d : dims) n *= d;
        std::vector<double> data(n, value);
        ASSERT_GE(H5Dwrite(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()), 0);
    }
    H5Dclose(set);
    H5Pclose(plist);
    H5Sclose(space);
    H5Fclose(file);
}

void replace_time_attribute(const std::string& file_path, hsize_t values) {
    const hid_t file = H5Fopen(file_path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    const hid_t group = H5Gopen2(file, kSnap.c_str(), H5P_DEFAULT);
    H5Adelete(group, "time");
    const hid_t space = H5Screate_simple(1, &values, nullptr);
    const hid_t a = H5Acreate2(group, "time", H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT);
    std::vector<double> data(values, 1.0);
    H5Awrite(a, H5T_NATIVE_DOUBLE, data.data());
    H5Aclose(a);
    H5Sclose(space);
    H5Gclose(group);
    H5Fclose(file);
}

// Sets column `column` of row `row` of the n x 3 dataset `path` to `value`, the rest as written.
void set_value(const std::string& file_path, const std::string& path, hsize_t row, int column, double value) {
    const hid_t file = H5Fopen(file_path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(file, 0);
    const hid_t set = H5Dopen2(file, path.c_str(), H5P_DEFAULT);
    ASSERT_GE(set, 0);
    const hid_t space = H5Dget_space(set);
    hsize_t dims[2] = {};
    ASSERT_EQ(H5Sget_simple_extent_ndims(space), 2);
    H5Sget_simple_extent_dims(space, dims, nullptr);
    std::vector<double> data(dims[0] * dims[1]);
    ASSERT_GE(H5Dread(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()), 0);
    data.at(row * dims[1] + static_cast<hsize_t>(column)) = value;
    ASSERT_GE(H5Dwrite(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()), 0);
    H5Sclose(space);
    H5Dclose(set);
    H5Fclose(file);
}

// The reader's call `read` throws std::runtime_error whose text holds every one of `words`.
void expect_refused(const std::function<void()>& read, const std::vector<std::string>& words) {
    try {
        read();
        ADD_FAILURE() << "read without an error";
    } catch (const std::runtime_error& e) {
        for (const std::string& w : words) EXPECT_NE(std::string(e.what()).find(w), std::string::npos) << e.what();
    }
}

class HostileRunFile : public ::testing::Test {
protected:
    silo::test::TempDir dir{"run_file_hostile"};
    std::string path = write_valid_file((dir.path() / "run.h5").string(), 5);
};

TEST_F(HostileRunFile, TheValidFileReadsBack) {
    RunFileReader r(path);
    const Snapshot s = r.snapshot(0);
    EXPECT_EQ(s.id.size(), 5u);
    EXPECT_EQ(s.position.size(), 5u);
    EXPECT_EQ(s.contacts.size(), 2u);
    EXPECT_EQ(r.exits().size(), 2u);
    EXPECT_EQ(r.snapshot_times(), std::vector<double>{0.25});
}

TEST_F(HostileRunFile, VectorsWithOtherColumnCountsAreRefused) {
    replace(path, kSnap + "/position", H5T_IEEE_F64LE, {5, 3000}, 0.01);
    expect_refused([&] { RunFileReader(path).snapshot(0); }, {kSnap + "/position", "5 x 3000", "expected n x 3"});
}

TEST_F(HostileRunFile, AColumnOfVectorsIsRefused) {
    replace(path, kSnap + "/velocity", H5T_IEEE_F64LE, {15}, 0.01);
    expect_refused([&] { RunFileReader(path).snapshot(0); }, {kSnap + "/velocity", "is 15", "expected n x 3"});
}

TEST_F(HostileRunFile, TwoDimensionalExitTimesAreRefused) {
    replace(path, "/exits/time", H5T_IEEE_F64LE, {2, 2}, 0.1);
    expect_refused([&] { RunFileReader(path).exits(); }, {"/exits/time", "2 x 2", "expected n"});
}

TEST_F(HostileRunFile, ExitTablesOfDifferentLengthsAreRefused) {
    replace(path, "/exits/mass", H5T_IEEE_F64LE, {3}, 0.1);
    expect_refused([&] { RunFileReader(path).exits(); }, {"/exits", "differ in length"});
}

TEST_F(HostileRunFile, SnapshotTablesOfDifferentLengthsAreRefused) {
    replace(path, kSnap + "/id", H5T_STD_I64LE, {4}, 1);
    expect_refused([&] { RunFileReader(path).snapshot(0); }, {kSnap + "/position", "5 rows", kSnap + "/id 4"});
}

TEST_F(HostileRunFile, RowsTheFileCannotHoldAreRefusedBeforeAllocation) {
    replace(path, kSnap + "/axis", H5T_IEEE_F64LE, {1000000000000ull, 3}, 0, /*unwritten=*/true);
    expect_refused([&] { RunFileReader(path).snapshot(0); }, {kSnap + "/axis", "1000000000000 rows", "can hold"});
}

TEST_F(HostileRunFile, ContactsPastTheParticlesAreRefused) {
    replace(path, kSnap + "/contacts/j", H5T_STD_I32LE, {2}, 5);  // n = 5: indices 0..4
    expect_refused([&] { RunFileReader(path).snapshot(0); }, {"contact 0", "not particles of the 5"});
    replace(path, kSnap + "/contacts/j", H5T_STD_I32LE, {2}, -4);  // below the last WallId
    expect_refused([&] { RunFileReader(path).snapshot(0); }, {"contact 0", "-4"});
}

TEST_F(HostileRunFile, IntegersWhereFloatsBelongAreRefused) {
    replace(path, kSnap + "/position", H5T_STD_I64LE, {5, 3}, 1);
    expect_refused([&] { RunFileReader(path).snapshot(0); }, {kSnap + "/position", "holds integers"});
}

// The coarse graining skipped a NaN position and summed a NaN velocity into its fields: the
// reader refuses both, naming the file, the dataset, the row and the value.
TEST_F(HostileRunFile, ANanPositionIsRefusedWithItsRow) {
    set_value(path, kSnap + "/position", 3, 2, std::nan(""));
    expect_refused([&] { RunFileReader(path).snapshot(0); },
                   {"run.h5", "dataset " + kSnap + "/position row 3", "(0.003, 0, nan)", "expected finite numbers"});
}

TEST_F(HostileRunFile, AnInfiniteVelocityIsRefusedWithItsRow) {
    set_value(path, kSnap + "/velocity", 4, 0, -INFINITY);
    expect_refused([&] { RunFileReader(path).snapshot(0); }, {kSnap + "/velocity row 4", "(-inf, 0, -0.1)"});
}

TEST_F(HostileRunFile, NonFiniteAxesAndAngularVelocitiesAreRefused) {
    set_value(path, kSnap + "/angular_velocity", 0, 1, INFINITY);
    expect_refused([&] { RunFileReader(path).snapshot(0); }, {kSnap + "/angular_velocity row 0", "inf"});
    set_value(path, kSnap + "/angular_velocity", 0, 1, 0.0);
    set_value(path, kSnap + "/axis", 2, 2, std::nan(""));
    expect_refused([&] { RunFileReader(path).snapshot(0); }, {kSnap + "/axis row 2", "nan"});
}

TEST_F(HostileRunFile, LargeFiniteValuesReadBack) {
    set_value(path, kSnap + "/position", 3, 2, 1e300);
    set_value(path, kSnap + "/velocity", 4, 0, -1e300);
    const Snapshot s = RunFileReader(path).snapshot(0);
    EXPECT_EQ(s.position[3].z, 1e300);
    EXPECT_EQ(s.velocity[4].x, -1e300);
}

TEST_F(HostileRunFile, AnArrayAsTheTimeAttributeIsRefused) {
    replace_time_attribute(path, 1000);
    expect_refused([&] { RunFileReader(path).snapshot_times(); }, {"@time", "not one number", "1000 values"});
}

}  // namespace
