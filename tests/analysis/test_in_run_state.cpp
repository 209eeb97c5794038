// The in-run analysis's state in checkpoints (analysis/in_run_state.cpp) and the closed field
// sums kept beside them (analysis/closed_field_sums.hpp), on a synthetic draining bed:
//  - saved mid-window and again after a window closed (its sums then in a file), restored into
//    fresh analyses and continued, it writes the outputs of an uninterrupted analysis that kept
//    everything in memory, bit for bit on every dataset;
//  - a crash after a window's file was written but before a checkpoint listed it: the run
//    resumed from the checkpoint before writes the same bytes again and the same outputs;
//  - a listed file that is missing or holds other sums is refused when the state is restored;
//  - once every window has closed the state holds no window's sums (its size is that of an
//    analysis without field maps, plus a few bytes of bookkeeping), where mid-window it holds
//    more than one window's sums;
//  - a state of the version-2 layout (every window's sums inline, the bins inline), built here
//    from its description, restores and continues to the same outputs, its closed window going
//    into a file at the next instant.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include "analysis/in_run_analysis.hpp"
#include "tests/common/hdf5_dataset.hpp"
#include "tests/common/temp_dir.hpp"

namespace silo::analysis {
namespace {

namespace fs = std::filesystem;

constexpr double kSilo = 0.05, kOrifice = 0.02, kRadius = 0.0025;
constexpr double kDstar = 2 * kRadius;
constexpr int kInstants = 13;  // 0, 0.05, ..., 0.6 s

double time_of(int k) { return 0.05 * k; }

// A lattice of spheres sinking, faster on the axis than at the wall; those below z = 0 have
// left. Every instant's fields differ.
CgSnapshot instant(int k) {
    CgSnapshot s;
    s.time = time_of(k);
    const double volume = 4.0 / 3.0 * M_PI * kRadius * kRadius * kRadius;
    long id = 0;
    for (int iz = 0; iz < 10; ++iz)
        for (int ix = -3; ix <= 3; ++ix)
            for (int iy = -3; iy <= 3; ++iy, ++id) {
                const double x = 0.0065 * ix, y = 0.0065 * iy, r2 = (x * x + y * y) / (0.022 * 0.022);
                if (r2 > 1.0) continue;
                const double speed = 0.04 + 0.12 * (1.0 - r2);
                const double z = 0.004 + 0.0055 * iz - speed * s.time;
                if (z < 0.0) continue;
                s.particles.push_back({id, {x, y, z}, {0.01 * x, 0.0, -speed}, {0.0, 0.0, 1.0}, volume, 1000 * volume});
            }
    return s;
}

InRunOptions options(std::vector<double> times, double bin_width) {
    InRunOptions o;
    o.interval = 0.05;
    o.d_star = kDstar;
    o.radius = kRadius;
    o.region = {kOrifice, 0.01};
    o.aeff.orifice_diameter = kOrifice;
    o.aeff.z_over_d_max = 2.5;
    o.aeff.bins = 5;
    o.fields.times = std::move(times);
    o.fields.half_width = 0.1;  // windows [0.05, 0.25) and [0.3, 0.5)
    o.fields.nr = 10;
    o.fields.nz = 30;
    o.fields.silo_diameter = kSilo;
    o.fields.bin_width = bin_width;
    return o;
}
InRunOptions windows_and_bins() { return options({0.15, 0.4}, 0.1); }

void add(InRunAnalysis& a, int from, int to) {
    for (int k = from; k < to; ++k) a.add_instant(instant(k), {});
}

const char* const kOutputs[] = {"analysis.h5", "cg_fields.h5", "field_bins.h5"};

// Every dataset of the three outputs, the same names and the same bits.
void expect_same_outputs(const fs::path& a, const fs::path& b) {
    for (const char* file : kOutputs) {
        SCOPED_TRACE(file);
        ASSERT_TRUE(fs::exists(a / file) && fs::exists(b / file));
        const std::set<std::string> names = silo::test::hdf5_dataset_names((a / file).string());
        EXPECT_EQ(names, silo::test::hdf5_dataset_names((b / file).string()));
        EXPECT_GE(names.size(), 3u);
        for (const std::string& d : names) {
            const std::vector<double> x = silo::test::read_hdf5_doubles((a / file).string(), d);
            const std::vector<double> y = silo::test::read_hdf5_doubles((b / file).string(), d);
            EXPECT_TRUE(x.size() == y.size() && std::memcmp(x.data(), y.data(), x.size() * sizeof(double)) == 0) << d;
        }
    }
}

std::string slurp(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// The uninterrupted analysis, everything in memory (no folder for closed sums).
fs::path uninterrupted(const silo::test::TempDir& tmp, const InRunOptions& o) {
    InRunAnalysis a(o);
    add(a, 0, kInstants);
    const fs::path out = tmp / "uninterrupted";
    fs::create_directories(out);
    a.write_outputs(out);
    EXPECT_TRUE(a.closed_sums().kept().empty());
    return out;
}

TEST(InRunState, PausedMidWindowAndAfterAWindowClosedGivesTheUninterruptedOutputs) {
    silo::test::TempDir tmp;
    const InRunOptions o = windows_and_bins();
    const fs::path straight = uninterrupted(tmp, o);
    const fs::path run = tmp / "run", closed = run / "checkpoints";

    InRunAnalysis first(o, closed);
    add(first, 0, 3);  // to 0.1 s: window 0 under way, window 1 not opened
    const std::string mid_window = first.save_state();
    EXPECT_FALSE(first.closed_sums().holds({ClosedKind::window, 0}));

    InRunAnalysis second(o, closed);
    second.restore_state(mid_window);
    add(second, 3, 7);  // to 0.3 s: window 0 closed into its file, window 1 opened
    EXPECT_TRUE(second.closed_sums().holds({ClosedKind::window, 0}));
    EXPECT_FALSE(second.closed_sums().holds({ClosedKind::window, 1}));
    EXPECT_TRUE(fs::exists(closed / "field_window_0.sums"));
    EXPECT_TRUE(second.closed_sums().holds({ClosedKind::bin, 1}));   // [0.1, 0.2)
    EXPECT_FALSE(second.closed_sums().holds({ClosedKind::bin, 3}));  // [0.3, 0.4): under way
    const std::string after_close = second.save_state();

    InRunAnalysis third(o, closed);
    third.restore_state(after_close);
    add(third, 7, kInstants);
    fs::create_directories(run);
    third.write_outputs(run);
    expect_same_outputs(straight, run);

    // Once the run is finished its closed sums' files go.
    third.remove_closed_files();
    for (const auto& e : fs::directory_iterator(closed)) ADD_FAILURE() << e.path() << " is left";

    // The comparison can fail: a run that ends earlier has other maps.
    InRunAnalysis shorter(o, tmp / "shorter" / "checkpoints");
    add(shorter, 0, 9);  // window 1 without 0.45 s
    fs::create_directories(tmp / "shorter");
    shorter.write_outputs(tmp / "shorter");
    const std::string d = "/frame_0001/packing_fraction";
    EXPECT_NE(silo::test::read_hdf5_doubles((straight / "cg_fields.h5").string(), d),
              silo::test::read_hdf5_doubles((tmp / "shorter" / "cg_fields.h5").string(), d));
}

// The window's file is written at the instant that closes it; the checkpoint after it lists it.
// A crash in between resumes from the checkpoint before, which holds the window's sums.
TEST(InRunState, AWindowWrittenJustBeforeACrashIsWrittenAgainWithTheSameBytes) {
    silo::test::TempDir tmp;
    const InRunOptions o = windows_and_bins();
    const fs::path straight = uninterrupted(tmp, o);
    const fs::path run = tmp / "run", closed = run / "checkpoints";

    InRunAnalysis crashed(o, closed);
    add(crashed, 0, 4);
    const std::string before = crashed.save_state();
    add(crashed, 4, 8);  // window 0 closes at 0.25 s: its file is written; then the crash
    const std::string written = slurp(closed / "field_window_0.sums");
    ASSERT_FALSE(written.empty());

    InRunAnalysis resumed(o, closed);
    resumed.restore_state(before);
    EXPECT_FALSE(resumed.closed_sums().holds({ClosedKind::window, 0})) << "the checkpoint holds it under way";
    add(resumed, 4, kInstants);
    EXPECT_EQ(slurp(closed / "field_window_0.sums"), written);
    fs::create_directories(run);
    resumed.write_outputs(run);
    expect_same_outputs(straight, run);
}

TEST(InRunState, AListedFileThatIsMissingOrHoldsOtherSumsIsRefused) {
    silo::test::TempDir tmp;
    const InRunOptions o = windows_and_bins();
    const fs::path closed = tmp / "checkpoints";
    InRunAnalysis a(o, closed);
    add(a, 0, 7);
    const std::string state = a.save_state();
    InRunAnalysis(o, closed).restore_state(state);  // sound

    const fs::path window = closed / "field_window_0.sums";
    const std::string bytes = slurp(window);
    fs::copy_file(closed / "field_bin_1.sums", window, fs::copy_options::overwrite_existing);
    try {
        InRunAnalysis(o, closed).restore_state(state);
        FAIL() << "restored a window from another bin's file";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("field_window_0.sums' holds other sums"), std::string::npos) << e.what();
    }
    fs::remove(window);
    try {
        InRunAnalysis(o, closed).restore_state(state);
        FAIL() << "restored without the window's file";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("field_window_0.sums"), std::string::npos) << e.what();
    }
    // An analysis without a folder for the files cannot take a state that lists some.
    std::ofstream(window, std::ios::binary) << bytes;
    EXPECT_THROW(InRunAnalysis(o).restore_state(state), std::runtime_error);
}

TEST(InRunState, OnceEveryWindowClosedTheStateHoldsNoWindowSums) {
    silo::test::TempDir tmp;
    const InRunOptions o = options({0.15, 0.4}, 0.0);  // no bins
    InRunAnalysis maps(o, tmp / "checkpoints"), plain(options({}, 0.0), tmp / "plain");
    add(maps, 0, 3);
    add(plain, 0, 3);
    const std::size_t nodes = static_cast<std::size_t>(o.fields.nr) * o.fields.nz;
    const std::size_t one_window = nodes * 33 * sizeof(double);  // 33 doubles a node
    EXPECT_GT(maps.save_state().size(), plain.save_state().size() + one_window) << "window 0 under way";
    add(maps, 3, kInstants);
    add(plain, 3, kInstants);
    const std::size_t with_maps = maps.save_state().size(), without = plain.save_state().size();
    // The difference: the two times in the options, the column top, a byte per window, and the
    // two closed windows in the list (kind, index and digest each).
    EXPECT_EQ(with_maps - without, 2 * 8 + 8 + 2 + 2 * (1 + 4 + 8));
    EXPECT_TRUE(maps.closed_sums().holds({ClosedKind::window, 1}));
}

// ---------------------------------------------------------------------------------------------
// The version-2 layout, written from its description: the options, the series, the central
// grains, whether the fields started, their column top, every window's sums, the bins.

void put_v2_options(ByteWriter& w, const InRunOptions& o) {
    w.pod(o.interval);
    w.pod(o.d_star);
    w.pod(o.radius);
    w.pod(o.half_axis);
    w.pod(o.region.diameter);
    w.pod(o.region.height);
    w.pod(o.aeff.orifice_diameter);
    w.pod(o.aeff.central_diameter);
    w.pod(o.aeff.z_over_d_min);
    w.pod(o.aeff.z_over_d_max);
    w.pod(o.aeff.bins);
    w.vec(o.fields.times);
    w.pod(o.fields.half_width);
    w.pod(o.fields.nr);
    w.pod(o.fields.nz);
    w.pod(o.fields.silo_diameter);
    w.pod(o.fields.bin_width);
    w.pod(o.fields.max_bins);
    w.pod(o.fields.frames);
}

void put_v2_series(ByteWriter& w, const InRunSeries& s) {
    w.vec(s.time);
    for (const OrificeQuantity& q : kOrificeQuantities) {
        std::vector<double> column;
        for (const OrificeAverages& a : s.orifice) column.push_back(a.*q.member);
        w.vec(column);
    }
    std::vector<std::int32_t> samples;
    for (const OrificeAverages& a : s.orifice) samples.push_back(a.samples);
    w.vec(samples);
    w.vec(s.pair_begin);
    w.vec(s.pair_end);
    w.vec(s.bottom_rods);
    w.vec(s.bottom_sum);
    w.vec(s.bottom_sum2);
    for (const AccelerationBins& b : s.aeff) {
        w.vec(b.sum);
        w.vec(b.sum2);
        w.vec(b.count);
    }
}

void put_v2_grains(ByteWriter& w, const std::vector<CentralGrain>& grains) {
    std::vector<std::int64_t> id;
    std::vector<std::int32_t> bin;
    std::vector<double> v_z;
    for (const CentralGrain& g : grains) {
        id.push_back(g.id);
        bin.push_back(g.bin);
        v_z.push_back(g.v_z);
    }
    w.vec(id);
    w.vec(bin);
    w.vec(v_z);
}

// A CgAverager's state as version 2 stored it: counters and times, the scalar sums, then the
// vectors and tensors node after node, each array byte-shuffled.
template <class M>
std::vector<double> node_major(const std::vector<M>& v) {
    std::vector<double> out;
    for (const M& m : v)
        for (int k = 0; k < M::SizeAtCompileTime; ++k) out.push_back(m.data()[k]);
    return out;
}

void put_v2_sums(ByteWriter& w, const CgAverager& a) {
    const CgFields& f = a.sums();
    w.pod(f.snapshot_count);
    w.pod(f.time_first);
    w.pod(f.time_last);
    w.pod(a.time_sum());
    w.shuffled(f.number_density);
    w.shuffled(f.packing_fraction);
    w.shuffled(f.density);
    w.shuffled(node_major(f.momentum));
    w.shuffled(node_major(f.momentum_flux));
    w.shuffled(node_major(f.orientation_sum));
    w.shuffled(node_major(f.contact_stress));
}

void put_v2_bins(ByteWriter& w, const FieldBins& bins) {
    w.pod(bins.width());
    w.pod(bins.max_bins());
    w.pod(std::uint8_t{bins.overflowed()});
    w.pod(static_cast<std::uint32_t>(bins.bins().size()));
    for (const auto& [k, bin] : bins.bins()) {
        w.pod(static_cast<std::int32_t>(k));
        put_v2_sums(w, bin);
    }
}

// The state of version 2 after the instants [0, until): the window sums and the bins summed
// here, the series taken from an analysis of the same instants (its public result).
std::string version_2_state(const InRunOptions& o, int until) {
    InRunAnalysis series_of(o);
    add(series_of, 0, until);
    double top = 0.0;
    for (const CgParticle& p : instant(0).particles) top = std::max(top, p.x.z());
    const CgOptions cg =
        column_cg_options(o.d_star, o.fields.silo_diameter, top, 0.0, o.radius, o.fields.nr, o.fields.nz);
    CoarseGrainer grain(cg);
    std::vector<CgAverager> windows(o.fields.times.size(), CgAverager(cg));
    FieldBins bins(cg, o.fields.bin_width, o.fields.max_bins);
    for (int k = 0; k < until; ++k) {
        const CgFields f = grain(instant(k));
        for (std::size_t w = 0; w < windows.size(); ++w)
            if (in_field_window(time_of(k), o.fields.times[w], o.fields.half_width, false)) windows[w].add(f);
        bins.add(time_of(k), f);
    }
    ByteWriter w;
    w.pod(std::uint32_t{2});
    put_v2_options(w, o);
    put_v2_series(w, series_of.series());
    put_v2_grains(w, central_grains(instant(until - 1), o.aeff));
    w.pod(std::uint8_t{1});
    w.pod(top);
    for (const CgAverager& a : windows) put_v2_sums(w, a);
    w.pod(std::uint8_t{1});
    put_v2_bins(w, bins);
    return std::string(w.buf.begin(), w.buf.end());
}

TEST(InRunState, AStateOfTheVersion2LayoutResumesToTheSameOutputs) {
    silo::test::TempDir tmp;
    const InRunOptions o = windows_and_bins();
    const fs::path straight = uninterrupted(tmp, o);
    const fs::path run = tmp / "run", closed = run / "checkpoints";
    // At 0.3 s: window 0 closed (inline, as version 2 kept it), window 1 opened, bins 0-2 closed.
    const std::string old = version_2_state(o, 7);

    InRunAnalysis resumed(o, closed);
    resumed.restore_state(old);
    EXPECT_TRUE(resumed.closed_sums().kept().empty());
    add(resumed, 7, 8);
    EXPECT_TRUE(resumed.closed_sums().holds({ClosedKind::window, 0})) << "closed at the next instant";
    EXPECT_TRUE(resumed.closed_sums().holds({ClosedKind::bin, 2}));
    add(resumed, 8, kInstants);
    fs::create_directories(run);
    resumed.write_outputs(run);
    expect_same_outputs(straight, run);

    // The reader is of that layout: the same bytes called version 3 are refused; and the
    // comparison can fail: a state that misses an instant gives other maps.
    std::string renamed = old;
    renamed[0] = 3;
    EXPECT_THROW(InRunAnalysis(o, tmp / "other").restore_state(renamed), std::runtime_error);
    InRunAnalysis shifted(o, tmp / "shifted" / "checkpoints");
    shifted.restore_state(version_2_state(o, 6));
    add(shifted, 7, kInstants);  // without the instant 0.3 s
    fs::create_directories(tmp / "shifted");
    shifted.write_outputs(tmp / "shifted");
    const std::string d = "/frame_0001/packing_fraction";
    EXPECT_NE(silo::test::read_hdf5_doubles((straight / "cg_fields.h5").string(), d),
              silo::test::read_hdf5_doubles((tmp / "shifted" / "cg_fields.h5").string(), d));
}

}  // namespace
}  // namespace silo::analysis
