// The campaign's orifice measurement from a run's in-run series (analysis.h5) against the same
// measurement from its snapshots (run.h5), on one small CPU discharge with snapshots at the
// analysis interval: the same averages over the same window (the same sums in the same order,
// so the same bits), the same a_eff counts and means to rounding (summed per pair first), and
// block errors that only the in-run series has; and the field maps the run averaged around the
// named instants equal those write_field_frames averages from the snapshots, bit for bit.
#include "tests/engine/run_test_helpers.hpp"

#include <tuple>

#include "analysis/in_run_analysis.hpp"
#include "analysis/cg_output.hpp"
#include "analysis/field_bins.hpp"
#include "campaign/orifice_measurement.hpp"
#include "tests/common/hdf5_dataset.hpp"

namespace silo::campaign {
namespace {

using namespace silo::run_test;

TEST(InRunMeasurement, EqualsTheSnapshotMeasurementAndAddsBlockErrors) {
    TempDir tmp;
    const json fill = sphere_fill(100, 3);
    ASSERT_EQ(run(parse_run_config(fill), tmp.sub("fill")).status, "completed");
    json dj = discharge_of(fill, tmp.sub("fill/final_state.ckpt"), 0.04, 0.5, 0.6);
    dj["time"]["snapshot_interval"] = 0.05;
    dj["analysis"] = {{"interval", 0.05}, {"fields", {{"times", {0.15, 0.4}}, {"half_width", 0.1}}}};
    const std::string dir = tmp.sub("discharge");
    ASSERT_NE(run(parse_run_config(dj), dir).status, "failed");

    OrificeWindow window;
    window.t_begin = 0.1;
    window.t_end = 0.55;
    window.orifice_diameter = 0.04;
    window.silo_diameter = 0.05;
    const OrificeAnalysisOptions options;  // the defaults of both the campaign and the run config
    const OrificeMeasurement snapshots = measure_orifice(dir + "/run.h5", window, options);
    const OrificeMeasurement in_run = measure_orifice_in_run(dir + "/analysis.h5", window, options, 4);
    ASSERT_TRUE(snapshots.measured) << snapshots.note;
    ASSERT_TRUE(in_run.measured) << in_run.note;
    EXPECT_EQ(in_run.source, "in-run");
    EXPECT_EQ(in_run.snapshots, snapshots.snapshots);
    ASSERT_EQ(in_run.averages.size(), snapshots.averages.size());
    int with_error = 0;
    for (std::size_t k = 0; k < in_run.averages.size(); ++k) {
        EXPECT_EQ(in_run.averages[k].quantity, snapshots.averages[k].quantity);
        EXPECT_EQ(in_run.averages[k].value, snapshots.averages[k].value) << in_run.averages[k].quantity;
        EXPECT_FALSE(snapshots.averages[k].error.has_value());
        if (in_run.averages[k].error && *in_run.averages[k].error > 0) ++with_error;
    }
    EXPECT_GE(with_error, 6) << "the averages that vary over the window have a block error";
    ASSERT_EQ(in_run.aeff_profile.size(), snapshots.aeff_profile.size());
    ASSERT_EQ(in_run.aeff_error_over_g.size(), in_run.aeff_profile.size());
    for (std::size_t b = 0; b < in_run.aeff_profile.size(); ++b) {
        EXPECT_EQ(in_run.aeff_profile[b].z_over_d, snapshots.aeff_profile[b].z_over_d);
        EXPECT_EQ(in_run.aeff_profile[b].count, snapshots.aeff_profile[b].count);
        EXPECT_NEAR(in_run.aeff_profile[b].a_eff_over_g, snapshots.aeff_profile[b].a_eff_over_g,
                    1e-12 * (1.0 + std::abs(snapshots.aeff_profile[b].a_eff_over_g)));
    }
    EXPECT_GT(in_run.pairs, 3);

    // Field maps: the run's against the snapshots' (same instants, same grid, same sums).
    FieldFramesOptions frames;
    frames.times = {0.15, 0.4};
    frames.half_width = 0.1;
    const FieldFrames from_snapshots = write_field_frames(dir + "/run.h5", tmp.sub("snapshot_fields.h5"), 0.05, frames);
    ASSERT_TRUE(from_snapshots.written) << from_snapshots.note;
    ASSERT_TRUE(fs::exists(dir + "/cg_fields.h5"));
    for (const char* frame : {"/frame_0000/", "/frame_0001/"})
        for (const char* field : {"packing_fraction", "velocity_z", "velocity_r", "nematic_order", "kinetic_stress_zz"}) {
            const std::vector<double> a = silo::test::read_hdf5_doubles(dir + "/cg_fields.h5", std::string(frame) + field);
            const std::vector<double> b =
                silo::test::read_hdf5_doubles(tmp.sub("snapshot_fields.h5"), std::string(frame) + field);
            EXPECT_TRUE(same_bits(a, b)) << frame << field;
        }
    const std::vector<double> phi0 = silo::test::read_hdf5_doubles(dir + "/cg_fields.h5", "/frame_0000/packing_fraction");
    const std::vector<double> phi1 = silo::test::read_hdf5_doubles(dir + "/cg_fields.h5", "/frame_0001/packing_fraction");
    EXPECT_FALSE(same_bits(phi0, phi1)) << "the two instants differ: the comparison can fail";

    // Another window measures something else: the comparison can fail.
    OrificeWindow later = window;
    later.t_begin = 0.3;
    const OrificeMeasurement other = measure_orifice_in_run(dir + "/analysis.h5", later, options, 4);
    EXPECT_NE(other.averages[0].value, snapshots.averages[0].value);
}

// Without named instants the run keeps its fields in time bins: the map of a window summed from
// the bins inside it equals the snapshots' average over the same instants (write_field_frames
// with one frame over that window) to rounding, and the run's frames are spread over it.
TEST(InRunMeasurement, TheWindowMapFromTheBinsEqualsTheSnapshotAverage) {
    TempDir tmp;
    const json fill = sphere_fill(100, 3);
    ASSERT_EQ(run(parse_run_config(fill), tmp.sub("fill")).status, "completed");
    json dj = discharge_of(fill, tmp.sub("fill/final_state.ckpt"), 0.04, 0.5, 0.6);
    dj["time"]["snapshot_interval"] = 0.05;
    dj["analysis"] = {{"interval", 0.05}, {"fields", {{"bin_width", 0.1}, {"half_width", 0.1}}}};
    const std::string dir = tmp.sub("discharge");
    ASSERT_NE(run(parse_run_config(dj), dir).status, "failed");
    ASSERT_TRUE(fs::exists(dir + "/field_bins.h5"));
    const analysis::FieldBins bins = analysis::FieldBins::read(dir + "/field_bins.h5");
    const std::optional<analysis::CgAverager> window = bins.window(0.1, 0.4);
    ASSERT_TRUE(window);
    const analysis::CgFields map = window->result();
    EXPECT_EQ(map.snapshot_count, 6);  // 0.1, 0.15, ..., 0.35

    FieldFramesOptions frames;
    frames.times = {0.25, 0.45};
    frames.half_width = 0.15;  // [0.1, 0.4), open at its end as the bins (a single window would be closed)
    ASSERT_TRUE(write_field_frames(dir + "/run.h5", tmp.sub("snapshots.h5"), 0.05, frames).written);
    analysis::write_cg_fields(tmp.sub("bins.h5"), map);
    const auto close = [](const std::vector<double>& a, const std::vector<double>& b) {
        if (a.size() != b.size() || a.empty()) return false;
        double scale = 0.0;
        for (const double v : b) scale = std::max(scale, std::abs(v));
        for (std::size_t k = 0; k < a.size(); ++k)
            if (std::abs(a[k] - b[k]) > 1e-12 * scale) return false;
        return true;
    };
    for (const char* field : {"packing_fraction", "velocity_z", "velocity_r", "kinetic_stress_zz", "nematic_order"}) {
        const std::string d = std::string("/frame_0000/") + field;
        EXPECT_TRUE(close(silo::test::read_hdf5_doubles(tmp.sub("bins.h5"), d),
                          silo::test::read_hdf5_doubles(tmp.sub("snapshots.h5"), d)))
            << field;
    }
    // A window of other instants is another map: the comparison can fail.
    const analysis::CgFields later = bins.window(0.2, 0.5)->result();
    EXPECT_FALSE(close(later.packing_fraction, map.packing_fraction));

    // The run's own frames: three of 2 h = 0.2 s spread over it, their centres in analysis.h5.
    const std::vector<double> centres = analysis::read_in_run_series(dir + "/analysis.h5").field_centres;
    ASSERT_EQ(centres.size(), 3u);
    EXPECT_NEAR(centres.front(), 0.1, 1e-12);
    EXPECT_TRUE(fs::exists(dir + "/cg_fields.h5"));
}

// Rods on the rotating bottom: the in-run series' alignment over a window equals
// measure_bottom_alignment over the snapshots at the same instants (the same rods; the angles
// summed per instant first, so to rounding).
TEST(InRunMeasurement, BottomAlignmentEqualsTheSnapshotMeasurement) {
    TempDir tmp;
    const json fill = rod_fill(100, 13);
    ASSERT_EQ(run(parse_run_config(fill), tmp.sub("fill")).status, "completed");
    json dj = discharge_of(fill, tmp.sub("fill/final_state.ckpt"), 0.04, 1.0, 0.4);
    dj["time"]["snapshot_interval"] = 0.05;
    dj["analysis"] = {{"interval", 0.05}};
    const std::string dir = tmp.sub("discharge");
    ASSERT_NE(run(parse_run_config(dj), dir).status, "failed");
    const analysis::InRunSeries series = analysis::read_in_run_series(dir + "/analysis.h5");
    RunFileReader reader(dir + "/run.h5");
    for (const auto& [t0, t1, count] : {std::tuple{0.0, 0.4, 20}, std::tuple{0.1, 0.3, 3}}) {
        SCOPED_TRACE(std::to_string(t0) + " to " + std::to_string(t1));
        const analysis::BottomAlignment a = analysis::measure_bottom_alignment(reader, 0.04, t0, t1, count);
        const analysis::BottomAlignment b = analysis::bottom_alignment_window(series, t0, t1, count);
        EXPECT_GT(a.rods, 20);
        EXPECT_EQ(a.rods, b.rods);
        EXPECT_NEAR(a.mean_angle_deg, b.mean_angle_deg, 1e-9);
        EXPECT_NEAR(a.angle_stderr_deg, b.angle_stderr_deg, 1e-9);
    }
    EXPECT_NE(analysis::bottom_alignment_window(series, 0.0, 0.4).rods,
              analysis::bottom_alignment_window(series, 0.1, 0.3, 3).rods);
}

}  // namespace
}  // namespace silo::campaign
