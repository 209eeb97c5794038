// The in-run analyses (analysis/in_run_analysis.hpp) on synthetic states with known answers:
//  - a_eff of particles under a known constant acceleration returns it in every bin, also from
//    particles that leave through the orifice between two instants (their exit record); without
//    the exit records the bins they fill are empty (the estimator's old bias);
//  - the saved state restored into a fresh analysis continues to the same series bit for bit,
//    and is refused by an analysis with other options;
//  - analysis.h5 reads back what was written;
//  - window means and block errors against values worked out by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "analysis/in_run_analysis.hpp"
#include "tests/common/orifice_rows.hpp"
#include "tests/common/temp_dir.hpp"

namespace silo::analysis {
namespace {

constexpr double kD = 0.06;       // orifice diameter
constexpr double kA = -6.5;       // the constant acceleration (m/s^2)
constexpr double kDt = 0.05;      // between instants
constexpr double kMass = 1e-4, kVolume = 1e-7;

AccelerationProfileOptions aeff_options() {
    AccelerationProfileOptions o;
    o.orifice_diameter = kD;
    o.z_over_d_max = 2.0;
    o.bins = 8;
    return o;
}

CgParticle particle(long id, double z, double v_z) {
    CgParticle p;
    p.id = id;
    p.x = {0.002 * (id % 5), -0.001 * (id % 3), z};  // inside the central cylinder (r < D / 4)
    p.v = {0.0, 0.0, v_z};
    p.axis = {0.0, 0.0, 1.0};
    p.volume = kVolume;
    p.mass = kMass;
    return p;
}

// Particles over z/D in [0, 2); each moves with v_z(t) = v0 + a t. Those in the lowest quarter
// of the first bin leave between the instants: missing from the later state, with an exit record
// at a time inside the interval.
struct Pair {
    CgSnapshot earlier, later;
    std::vector<LeavingGrain> left;
};

Pair constant_acceleration_pair(double t0) {
    Pair p;
    p.earlier.time = t0;
    p.later.time = t0 + kDt;
    for (long id = 0; id < 160; ++id) {
        const double z = (id + 0.5) / 160.0 * 2.0 * kD;
        const double v0 = -0.3 - 2.0 * id / 160.0;
        p.earlier.particles.push_back(particle(id, z, v0));
        if (z < 0.25 * 0.25 * kD) {
            const double t_exit = t0 + kDt * (0.2 + 0.6 * (id % 4) / 3.0);
            p.left.push_back({id, t_exit, v0 + kA * (t_exit - t0)});
        } else {
            p.later.particles.push_back(particle(id, z + v0 * kDt, v0 + kA * kDt));
        }
    }
    return p;
}

TEST(AccelerationProfile, ConstantAccelerationInEveryBinAlsoFromLeavingGrains) {
    const Pair p = constant_acceleration_pair(1.0);
    ASSERT_GT(p.left.size(), 0u);
    AccelerationProfileBuilder builder(aeff_options());
    builder.add_pair(p.earlier, p.later, p.left);
    const AccelerationProfile profile = builder.result();
    for (int b = 0; b < 8; ++b) {
        ASSERT_GT(profile.count[b], 0) << "bin " << b;
        EXPECT_NEAR(profile.mean[b], kA, 1e-9) << "bin " << b;
        EXPECT_NEAR(profile.standard_error[b], 0.0, 1e-6) << "bin " << b;
    }
    long total = 0;
    for (long c : profile.count) total += c;
    EXPECT_EQ(total, 160) << "every particle of the earlier state is counted once";

    // Without the exit records the leaving grains are dropped: the lowest bin loses them.
    AccelerationProfileBuilder dropped(aeff_options());
    dropped.add_pair(p.earlier, p.later);
    const AccelerationProfile without = dropped.result();
    EXPECT_EQ(without.count[0] + static_cast<long>(p.left.size()), profile.count[0]);
    for (int b = 1; b < 8; ++b) EXPECT_EQ(without.count[b], profile.count[b]);

    // An exit outside the interval is not this pair's: the particle is dropped.
    std::vector<LeavingGrain> late = p.left;
    for (LeavingGrain& g : late) g.time += kDt;
    AccelerationProfileBuilder outside(aeff_options());
    outside.add_pair(p.earlier, p.later, late);
    EXPECT_EQ(outside.result().count[0], without.count[0]);
}

InRunOptions in_run_options() {
    InRunOptions o;
    o.interval = kDt;
    o.d_star = 0.006;
    o.region = {kD, 0.01};
    o.aeff = aeff_options();
    return o;
}

// A sequence of states under the constant acceleration; the exits of each interval.
std::vector<Pair> sequence(int instants) {
    std::vector<Pair> out;
    for (int k = 0; k + 1 < instants; ++k) out.push_back(constant_acceleration_pair(k * kDt));
    return out;
}

void feed(InRunAnalysis& a, const std::vector<Pair>& pairs, std::size_t from, std::size_t to) {
    for (std::size_t k = from; k < to; ++k) {
        // The states of one pair are each other's neighbours; every instant stands on its own.
        if (k == 0) a.add_instant(pairs[0].earlier, {});
        a.add_instant(pairs[k].later, pairs[k].left);
    }
}

template <class T>
bool same_bits(const std::vector<T>& x, const std::vector<T>& y) {
    return x.size() == y.size() && (x.empty() || std::memcmp(x.data(), y.data(), x.size() * sizeof(T)) == 0);
}

void expect_same_series(const InRunSeries& x, const InRunSeries& y) {
    EXPECT_TRUE(same_bits(x.time, y.time));
    EXPECT_TRUE(silo::test::same_orifice_rows(x.orifice, y.orifice));
    EXPECT_TRUE(same_bits(x.pair_begin, y.pair_begin));
    EXPECT_TRUE(same_bits(x.bottom_rods, y.bottom_rods));
    EXPECT_TRUE(same_bits(x.bottom_sum, y.bottom_sum));
    EXPECT_TRUE(same_bits(x.bottom_sum2, y.bottom_sum2));
    EXPECT_TRUE(same_bits(x.pair_end, y.pair_end));
    ASSERT_EQ(x.aeff.size(), y.aeff.size());
    for (std::size_t k = 0; k < x.aeff.size(); ++k) {
        EXPECT_TRUE(same_bits(x.aeff[k].sum, y.aeff[k].sum)) << "pair " << k;
        EXPECT_TRUE(same_bits(x.aeff[k].sum2, y.aeff[k].sum2)) << "pair " << k;
        EXPECT_TRUE(same_bits(x.aeff[k].count, y.aeff[k].count)) << "pair " << k;
    }
}

TEST(InRunAnalysis, PairsOfInstantsGiveTheConstantAccelerationAndAStateContinuesExactly) {
    // Each pair's later state is rebuilt from the same earlier positions, so the instants are
    // consistent pair by pair (what the a_eff of one interval needs).
    const std::vector<Pair> pairs = sequence(2);
    InRunAnalysis a(in_run_options());
    feed(a, pairs, 0, 1);
    ASSERT_EQ(a.series().aeff.size(), 1u);
    const AeffWindow w = aeff_window(a.series(), 0.0, 1.0, 4);
    for (int b = 0; b < 8; ++b) EXPECT_NEAR(w.profile.mean[b], kA, 1e-9) << "bin " << b;
    ASSERT_EQ(a.series().time.size(), 2u);
    EXPECT_GT(a.series().orifice[0].samples, 0) << "particles stand on the orifice at the first instant";

    // Saved after the first instant, restored into a fresh analysis, fed the rest: the same.
    InRunAnalysis first(in_run_options());
    first.add_instant(pairs[0].earlier, {});
    InRunAnalysis resumed(in_run_options());
    resumed.restore_state(first.save_state());
    resumed.add_instant(pairs[0].later, pairs[0].left);
    expect_same_series(a.series(), resumed.series());
    EXPECT_EQ(a.save_state(), resumed.save_state());

    InRunOptions other = in_run_options();
    other.aeff.bins = 9;
    InRunAnalysis elsewhere(other);
    EXPECT_THROW(elsewhere.restore_state(first.save_state()), std::runtime_error);
    EXPECT_THROW(resumed.restore_state("not a state"), std::runtime_error);
    EXPECT_THROW(a.add_instant(pairs[0].earlier, {}), std::invalid_argument) << "instants must increase";
}

TEST(InRunAnalysis, TheFileReadsBackWhatWasWritten) {
    silo::test::TempDir tmp;
    InRunAnalysis a(in_run_options());
    feed(a, sequence(2), 0, 1);
    const std::string path = tmp.sub("analysis.h5");
    write_in_run_series(path, a.series());
    const InRunSeries back = read_in_run_series(path);
    expect_same_series(a.series(), back);
    EXPECT_EQ(back.options.aeff.bins, 8);
    EXPECT_EQ(back.options.interval, kDt);
    EXPECT_EQ(back.options.region.diameter, kD);
}

TEST(InRunWindows, MeanAndBlockErrorAsWorkedOutByHand) {
    InRunSeries s;
    s.options = in_run_options();
    // 8 instants in [0, 0.4): phi = 1, 1, 2, 2, 3, 3, 4, 4; one outside the window, one empty.
    const double values[] = {1, 1, 2, 2, 3, 3, 4, 4};
    for (int k = 0; k < 8; ++k) {
        OrificeAverages o;
        o.phi = values[k];
        o.samples = 1;
        s.time.push_back(0.05 * k);
        s.orifice.push_back(o);
    }
    s.time.push_back(0.41);
    s.orifice.push_back(OrificeAverages{});
    s.time.push_back(2.0);
    OrificeAverages far;
    far.phi = 100.0;
    far.samples = 1;
    s.orifice.push_back(far);
    const OrificeWindowMeans w = orifice_window(s, 0.0, 1.0, 4);
    EXPECT_EQ(w.instants, 9);
    EXPECT_EQ(w.mean.samples, 8);
    EXPECT_DOUBLE_EQ(w.phi.mean, 2.5);
    // Block means 1, 2, 3, 4: standard deviation sqrt(5/3), error sqrt(5/3) / 2.
    EXPECT_NEAR(w.phi.error, std::sqrt(5.0 / 3.0) / 2.0, 1e-12);
    EXPECT_EQ(w.phi.blocks, 4);
    // Equal values: no error.
    EXPECT_EQ(orifice_window(s, 0.0, 0.1, 4).phi.error, 0.0);

    // a_eff: four pairs, bin 0 holding a = -1, -2, -3, -4 (one particle each).
    for (int k = 0; k < 4; ++k) {
        AccelerationBins b(8);
        b.sum[0] = -(k + 1.0);
        b.sum2[0] = (k + 1.0) * (k + 1.0);
        b.count[0] = 1;
        s.pair_begin.push_back(0.05 * k);
        s.pair_end.push_back(0.05 * (k + 1));
        s.aeff.push_back(b);
    }
    const AeffWindow a = aeff_window(s, 0.0, 1.0, 4);
    EXPECT_EQ(a.pairs, 4);
    EXPECT_DOUBLE_EQ(a.profile.mean[0], -2.5);
    EXPECT_NEAR(a.block_error[0], std::sqrt(5.0 / 3.0) / 2.0, 1e-12);
    EXPECT_EQ(a.profile.count[1], 0);
    EXPECT_EQ(a.block_error[1], 0.0);
    EXPECT_EQ(aeff_window(s, 0.0, 0.12, 4).pairs, 2) << "pairs with both instants in the window";
}

}  // namespace
}  // namespace silo::analysis
