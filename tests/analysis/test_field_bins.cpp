// The time bins of the fields (analysis/field_bins.hpp) on synthetic fields whose packing
// fraction at every node is the instant's time: a window's map is then the mean of its instants'
// times, worked out by hand, and a bin holds the instants of [k w, (k + 1) w).
#include <gtest/gtest.h>

#include <cmath>

#include "analysis/field_bins.hpp"
#include "analysis/hdf5_helpers.hpp"
#include "tests/common/cg_grid.hpp"
#include "tests/common/temp_dir.hpp"

namespace silo::analysis {
namespace {

using silo::test::small_grid;

CgFields at(const CgOptions& o, double t) {
    CgFields f = make_empty_fields(o);
    f.snapshot_count = 1;
    f.time = f.time_first = f.time_last = t;
    for (double& v : f.packing_fraction) v = t;
    for (double& v : f.density) v = 1.0;
    for (auto& p : f.momentum) p = Eigen::Vector3d(0, 0, -t);
    return f;
}

// Instants every 0.05 s over [0, 1.2], bins of 0.25 s.
FieldBins filled(int max_bins = 100) {
    const CgOptions o = small_grid();
    FieldBins bins(o, 0.25, max_bins);
    for (int k = 0; k <= 24; ++k) bins.add(0.05 * k, at(o, 0.05 * k));
    return bins;
}

TEST(FieldBins, BinsHoldTheirInstantsAndAWindowAveragesThem) {
    const FieldBins bins = filled();
    ASSERT_EQ(bins.bins().size(), 5u);  // [0, .25) ... [1, 1.25)
    EXPECT_EQ(bins.bins().at(0).count(), 5);  // 0, .05, .1, .15, .2: 0.25 opens the next bin
    EXPECT_EQ(bins.bins().at(4).count(), 5);  // 1.0 ... 1.2
    // [0.25, 1.0): bins 1..3, instants 0.25 ... 0.95, mean 0.6; v_z = -t as well.
    const std::optional<CgAverager> w = bins.window(0.25, 1.0);
    ASSERT_TRUE(w);
    const CgFields map = w->result();
    EXPECT_EQ(map.snapshot_count, 15);
    EXPECT_NEAR(map.packing_fraction[0], 0.6, 1e-14);
    EXPECT_NEAR(map.velocity[5].z(), -0.6, 1e-14);
    EXPECT_NEAR(map.time_first, 0.25, 1e-14);
    EXPECT_NEAR(map.time_last, 0.95, 1e-14);
    // A window edge inside a bin leaves that bin out: [0.3, 1.0) holds bins 2 and 3 only.
    EXPECT_EQ(bins.window(0.3, 1.0)->count(), 10);
    EXPECT_NEAR(bins.window(0.3, 1.0)->result().packing_fraction[0], 0.725, 1e-14);
    EXPECT_FALSE(bins.window(0.3, 0.45)) << "no whole bin inside";
}

TEST(FieldBins, EvenlySpreadFramesAndTheBound) {
    const FieldBins bins = filled();
    // Frames of 2 h = 0.5 s (two bins), three over bins 0..4: starting at bins 0, 2 (rounded 1.5), 3.
    const auto frames = bins.evenly_spread(3, 0.25);
    ASSERT_EQ(frames.size(), 3u);
    EXPECT_NEAR(frames[0].first, 0.25, 1e-14);
    EXPECT_NEAR(frames[0].second.packing_fraction[0], 0.225, 1e-14);  // 0 ... 0.45
    EXPECT_NEAR(frames[2].first, 1.0, 1e-14);
    EXPECT_NEAR(frames[2].second.packing_fraction[0], 0.975, 1e-14);  // 0.75 ... 1.2
    // A bound of 2 bins keeps [0, 0.5) and says the rest was not binned.
    const FieldBins bounded = filled(2);
    EXPECT_EQ(bounded.bins().size(), 2u);
    EXPECT_TRUE(bounded.overflowed());
    EXPECT_FALSE(filled().overflowed());
}

TEST(FieldBins, CheckpointAndFileRoundTripsAreExact) {
    const FieldBins bins = filled();
    ByteWriter w;
    bins.save(w);
    FieldBins back(small_grid(), 0.25, 100);
    ByteReader r(w.buf.data(), 0, w.buf.size(), "(test)");
    back.restore(r);
    EXPECT_TRUE(r.at_end());
    silo::test::TempDir dir;
    bins.write(dir / "bins.h5");
    const FieldBins read = FieldBins::read(dir / "bins.h5");
    for (const FieldBins* b : {static_cast<const FieldBins*>(&back), &read}) {
        ASSERT_EQ(b->bins().size(), bins.bins().size());
        for (const auto& [k, a] : bins.bins()) {
            const CgAverager& other = b->bins().at(k);
            EXPECT_EQ(other.count(), a.count());
            EXPECT_EQ(other.time_sum(), a.time_sum());
            EXPECT_EQ(other.sums().packing_fraction, a.sums().packing_fraction);
            EXPECT_EQ(other.sums().momentum, a.sums().momentum);
        }
    }
    // Another width is refused by name.
    FieldBins other(small_grid(), 0.5, 100);
    ByteReader again(w.buf.data(), 0, w.buf.size(), "(test)");
    EXPECT_THROW(other.restore(again), std::runtime_error);
}

// A field-bin file is input from disk: one whose grid and bins would need more memory than any
// map's bins (2048 x 2048 nodes, 2 bins: 8.9 GB of sums) is refused by name before a buffer is
// sized, while the sound file above reads back.
TEST(FieldBins, AFileDeclaringMoreSumsThanMemoryIsRefused) {
    silo::test::TempDir dir;
    const std::string path = (dir / "huge.h5").string();
    {
        const hdf5::Handle file =
            hdf5::handle(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), "create");
        for (const auto& [name, v] : {std::pair{"kernel_width", 0.005}, std::pair{"cutoff", 0.015},
                                      std::pair{"r_max", 0.05}, std::pair{"z_min", 0.0}, std::pair{"z_max", 0.2},
                                      std::pair{"bin_width", 0.25}})
            hdf5::write_attribute(file, name, v);
        for (const auto& [name, v] : {std::pair{"nr", 2048L}, std::pair{"nz", 2048L}, std::pair{"max_bins", 100L},
                                      std::pair{"overflowed", 0L}})
            hdf5::write_attribute(file, name, v);
        hdf5::write_array<std::int64_t>(file, "index", {2}, {0, 1});
        hdf5::flush(file, "write");
    }
    try {
        (void)FieldBins::read(path);
        FAIL() << "read a file declaring 8.9 GB of sums";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("2 bins of 4194304 nodes would take"), std::string::npos) << e.what();
    }
}

}  // namespace
}  // namespace silo::analysis
