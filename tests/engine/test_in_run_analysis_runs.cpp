// The in-run analyses of a real (small, CPU) discharge:
//  - they equal the snapshot-based computation (the functions campaign/orifice_measurement.cpp
//    applies to run.h5) on the same instants, bit for bit: snapshots taken at the analysis
//    interval, each coarse grained on the orifice grid, a_eff from consecutive snapshots and the
//    exit log;
//  - switching them on changes nothing of the physics (final state, exits);
//  - a run halted and resumed from its checkpoints writes the same analysis.h5 as an
//    uninterrupted one;
//  - in a batch, each run's analysis equals the run's alone (its particles and exits are found
//    among the batch's), also through a resume and with the instants analysed on a thread beside
//    the stepping, and a run without the analysis beside them writes none;
//  - a config without the analysis resolves without the key, as before it existed.
#include "tests/engine/run_test_helpers.hpp"

#include "analysis/in_run_analysis.hpp"
#include "tests/common/orifice_rows.hpp"
#include "analysis/run_snapshots.hpp"
#include "tests/common/hdf5_dataset.hpp"

namespace silo::run_test {
namespace {

using namespace silo::analysis;

template <class T>
bool bits(const std::vector<T>& a, const std::vector<T>& b) {
    return same_bits(a, b);
}

void expect_same_series(const InRunSeries& x, const InRunSeries& y) {
    EXPECT_TRUE(bits(x.time, y.time));
    EXPECT_TRUE(silo::test::same_orifice_rows(x.orifice, y.orifice));
    EXPECT_TRUE(bits(x.pair_begin, y.pair_begin));
    EXPECT_TRUE(bits(x.bottom_rods, y.bottom_rods));
    EXPECT_TRUE(bits(x.bottom_sum, y.bottom_sum));
    EXPECT_TRUE(bits(x.bottom_sum2, y.bottom_sum2));
    ASSERT_EQ(x.aeff.size(), y.aeff.size());
    for (std::size_t k = 0; k < x.aeff.size(); ++k) {
        EXPECT_TRUE(bits(x.aeff[k].sum, y.aeff[k].sum)) << "pair " << k;
        EXPECT_TRUE(bits(x.aeff[k].count, y.aeff[k].count)) << "pair " << k;
    }
}

class InRunDischarge : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        tmp_ = new TempDir;
        const json fill = sphere_fill(100, 3);
        ASSERT_EQ(run(parse_run_config(fill), tmp_->sub("fill")).status, "completed");
        discharge_ = discharge_of(fill, tmp_->sub("fill/final_state.ckpt"), 0.04, 0.5, 0.6);
    }
    static void TearDownTestSuite() { delete tmp_; }
    static json with_analysis(json j) {
        j["analysis"] = {{"interval", 0.05},
                         {"orifice", {{"aeff_bins", 10}, {"aeff_z_over_d_max", 2.5}}},
                         {"fields", {{"times", {0.15, 0.3}}, {"half_width", 0.1}, {"bin_width", 0.1}}}};
        return j;
    }
    static TempDir* tmp_;
    static json discharge_;
};
TempDir* InRunDischarge::tmp_ = nullptr;
json InRunDischarge::discharge_;

TEST_F(InRunDischarge, EqualsTheSnapshotComputationOnTheSameInstants) {
    json dj = with_analysis(discharge_);
    dj["time"]["snapshot_interval"] = 0.05;
    const RunConfig cfg = parse_run_config(dj);
    const std::string dir = tmp_->sub("with-snapshots");
    const RunSummary sum = run(cfg, dir);
    ASSERT_NE(sum.status, "failed") << sum.stop_reason;
    const InRunSeries series = read_in_run_series(dir + "/analysis.h5");

    RunFileReader f(dir + "/run.h5");
    const ParticleAttributes particle = f.particle();
    const std::vector<double> times = f.snapshot_times();
    ASSERT_EQ(times.size(), series.time.size());
    ASSERT_GE(times.size(), 10u);
    std::vector<LeavingGrain> left;
    for (const ExitRecord& e : f.exits()) left.push_back({static_cast<long>(e.particle), e.time, e.velocity.z});
    ASSERT_GT(left.size(), 10u) << "the discharge should let particles out";

    const OrificeRegion region{0.04, 0.01};
    CoarseGrainer grain(orifice_cg_options(particle.equivalent_diameter, region));
    AccelerationProfileOptions aeff;
    aeff.orifice_diameter = 0.04;
    aeff.z_over_d_max = 2.5;
    aeff.bins = 10;
    std::optional<CgSnapshot> previous;
    int populated = 0;
    long with_exits = 0, without_exits = 0;
    for (std::size_t k = 0; k < times.size(); ++k) {
        EXPECT_EQ(times[k], series.time[k]);
        const CgSnapshot snap = to_cg_snapshot(f.snapshot(static_cast<std::int64_t>(k)), particle, false);
        CgFields fields;
        grain(snap, fields);
        const OrificeAverages a = orifice_average(fields, region);
        EXPECT_TRUE(silo::test::same_bits(a, series.orifice[k])) << "instant " << k;
        populated += a.samples;
        if (previous) {
            AccelerationProfileBuilder one(aeff), dropped(aeff);
            one.add_pair(*previous, snap, left);
            dropped.add_pair(*previous, snap);
            const AccelerationProfile p = one.result();
            const AccelerationProfile q = profile_of(series.aeff[k - 1], aeff);
            EXPECT_TRUE(bits(p.mean, q.mean)) << "pair " << k - 1;
            EXPECT_TRUE(bits(p.count, q.count)) << "pair " << k - 1;
            for (long c : p.count) with_exits += c;
            for (long c : dropped.result().count) without_exits += c;
        }
        previous = snap;
    }
    std::printf("%zu instants, %zu exits; a_eff samples %ld with the exit records, %ld without\n", times.size(),
                left.size(), with_exits, without_exits);
    EXPECT_GT(populated, 5) << "particles stand above the orifice at most instants";
    EXPECT_GT(with_exits, without_exits) << "particles that left between instants are counted";
}

TEST_F(InRunDischarge, ChangesNoPhysicsAndResumesToTheSameSeries) {
    const std::string off = tmp_->sub("off"), straight = tmp_->sub("straight"), halted = tmp_->sub("halted");
    const RunConfig plain = parse_run_config(discharge_);
    EXPECT_FALSE(to_json(plain).contains("analysis")) << "no analysis: the resolved config is as before";
    const RunConfig cfg = parse_run_config(with_analysis(discharge_));
    ASSERT_TRUE(to_json(cfg).contains("analysis"));
    EXPECT_EQ(parse_run_config(to_json(cfg)).analysis.aeff_bins, 10);

    const RunSummary a = run(plain, off);
    const RunSummary b = run(cfg, straight);
    EXPECT_EQ(a.steps, b.steps);
    EXPECT_EQ(a.exits, b.exits);
    expect_identical_physics(load_state(off + "/final_state.ckpt"), load_state(straight + "/final_state.ckpt"));
    EXPECT_FALSE(fs::exists(off + "/analysis.h5"));

    // Halted twice (checkpoints between instants and on them), resumed to the end.
    RunSummary s = run(cfg, halted, 1, false, 17000, 6000);
    ASSERT_EQ(s.status, "interrupted");
    // At 0.17 s the window [0.05, 0.25) is under way (in the checkpoint), [0.2, 0.4) not opened.
    EXPECT_FALSE(fs::exists(halted + "/checkpoints/field_window_0.sums"));
    s = run(cfg, halted, 1, true, 17000, 6000);
    ASSERT_EQ(s.status, "interrupted");
    // At 0.34 s the first has closed: its sums are in a file the checkpoints list; the second is
    // under way, and the bins below [0.3, 0.4) are closed too.
    EXPECT_TRUE(fs::exists(halted + "/checkpoints/field_window_0.sums"));
    EXPECT_FALSE(fs::exists(halted + "/checkpoints/field_window_1.sums"));
    EXPECT_TRUE(fs::exists(halted + "/checkpoints/field_bin_2.sums"));
    const RunSummary fin = run(cfg, halted, 1, true);
    EXPECT_EQ(fin.steps, b.steps);
    expect_same_series(read_in_run_series(straight + "/analysis.h5"), read_in_run_series(halted + "/analysis.h5"));
    EXPECT_EQ(slurp(straight + "/analysis.h5").size(), slurp(halted + "/analysis.h5").size());
    // Every dataset of the outputs, the field maps and bins included.
    for (const char* file : {"/analysis.h5", "/cg_fields.h5", "/field_bins.h5"}) {
        const std::set<std::string> names = silo::test::hdf5_dataset_names(straight + file);
        EXPECT_EQ(names, silo::test::hdf5_dataset_names(halted + file)) << file;
        for (const std::string& d : names)
            EXPECT_TRUE(same_bits(silo::test::read_hdf5_doubles(straight + file, d),
                                  silo::test::read_hdf5_doubles(halted + file, d)))
                << file << d;
    }
    EXPECT_FALSE(same_bits(silo::test::read_hdf5_doubles(straight + "/cg_fields.h5", "/frame_0000/packing_fraction"),
                           silo::test::read_hdf5_doubles(straight + "/cg_fields.h5", "/frame_0001/packing_fraction")))
        << "the two windows differ: the comparison can fail";
    // The finished run keeps no closed sums beside its checkpoints.
    for (const auto& e : fs::directory_iterator(halted + "/checkpoints"))
        EXPECT_NE(e.path().extension(), ".sums") << e.path();
}

TEST_F(InRunDischarge, RunsOfABatchHaveTheAnalysisOfTheRunsAlone) {
    std::vector<RunConfig> configs;
    std::vector<std::string> alone, batched;
    const double rates[] = {0.0, 0.5, 1.28};
    const double orifices[] = {0.04, 0.045, 0.035};
    for (int k = 0; k < 3; ++k) {
        json dj = discharge_;
        dj["name"] = "b" + std::to_string(k);
        dj["silo"]["orifice_diameter"] = orifices[k];
        dj["silo"]["rotation_hz"] = rates[k];
        dj["time"]["max_time"] = 0.2;
        if (k != 1) dj = with_analysis(dj);
        configs.push_back(parse_run_config(dj));
        alone.push_back(tmp_->sub("batch-alone" + std::to_string(k)));
        batched.push_back(tmp_->sub("batch-batched" + std::to_string(k)));
        ASSERT_NE(run(configs.back(), alone.back()).status, "failed");
    }
    auto cpu = make_cpu_backend(1);
    RunOptions opt;
    opt.overlap_analysis = true;  // the batch's instants analysed beside the stepping, the runs alone's before it
    opt.halt_after_steps = 12000;
    opt.checkpoint_every_steps = 5000;
    for (const RunSummary& s : run_batch(configs, batched, *cpu, opt)) EXPECT_EQ(s.status, "interrupted");
    opt.resume = true;
    opt.halt_after_steps = 0;
    run_batch(configs, batched, *cpu, opt);
    for (int k = 0; k < 3; ++k) {
        SCOPED_TRACE("run " + std::to_string(k));
        expect_identical_physics(load_state(alone[k] + "/final_state.ckpt"), load_state(batched[k] + "/final_state.ckpt"));
        if (k == 1) {
            EXPECT_FALSE(fs::exists(batched[k] + "/analysis.h5"));
            continue;
        }
        const InRunSeries a = read_in_run_series(alone[k] + "/analysis.h5");
        const InRunSeries b = read_in_run_series(batched[k] + "/analysis.h5");
        EXPECT_GE(a.time.size(), 4u);
        expect_same_series(a, b);
    }
    // The runs differ from one another: the comparison can fail.
    EXPECT_FALSE(silo::test::same_orifice_rows(read_in_run_series(alone[0] + "/analysis.h5").orifice,
                                               read_in_run_series(alone[2] + "/analysis.h5").orifice));
}

// Runs with in-run analyses that join a running batch midway (one of them after a member has
// left) have the analyses of the runs alone: the instants fall on their own steps.
TEST_F(InRunDischarge, RunsJoiningARunningBatchHaveTheAnalysisOfTheRunsAlone) {
    std::vector<RunConfig> configs;
    std::vector<std::string> alone, batched;
    const double rates[] = {0.0, 0.5, 1.28};
    const double lengths[] = {0.08, 0.2, 0.15};
    for (int k = 0; k < 3; ++k) {
        json dj = discharge_;
        dj["name"] = "j" + std::to_string(k);
        dj["silo"]["rotation_hz"] = rates[k];
        dj["time"]["max_time"] = lengths[k];
        if (k != 0) dj = with_analysis(dj);
        configs.push_back(parse_run_config(dj));
        alone.push_back(tmp_->sub("join-alone" + std::to_string(k)));
        batched.push_back(tmp_->sub("join-batched" + std::to_string(k)));
        ASSERT_NE(run(configs.back(), alone.back()).status, "failed");
    }
    auto cpu = make_cpu_backend(1);
    RunOptions opt;
    opt.overlap_analysis = true;
    int asked = 0, joined = 0;
    opt.join_offers = [&](int) {
        std::vector<JoinOffer> offers;
        ++asked;
        auto answer = [&](bool ok, const std::string& why) {
            EXPECT_TRUE(ok) << why;
            joined += ok;
        };
        if (asked == 13) offers.push_back({configs[1], batched[1], answer});
        if (asked == 90) offers.push_back({configs[2], batched[2], answer});  // after run 0 has ended
        return offers;
    };
    run_batch({configs[0]}, {batched[0]}, *cpu, opt);
    EXPECT_EQ(joined, 2);
    for (int k = 0; k < 3; ++k) {
        SCOPED_TRACE("run " + std::to_string(k));
        expect_identical_physics(load_state(alone[k] + "/final_state.ckpt"), load_state(batched[k] + "/final_state.ckpt"));
        if (k == 0) continue;
        const InRunSeries a = read_in_run_series(alone[k] + "/analysis.h5");
        const InRunSeries b = read_in_run_series(batched[k] + "/analysis.h5");
        EXPECT_GE(a.time.size(), 3u);
        expect_same_series(a, b);
    }
}

TEST_F(InRunDischarge, BadValuesNameTheField) {
    json j = sphere_fill(100, 3);
    j["analysis"] = {{"interval", 0.05}};
    EXPECT_THROW(parse_run_config(j), ConfigError) << "a fill has no in-run analysis";
    json d = discharge_;
    d["analysis"] = {{"interval", 0.0505}};
    try {
        parse_run_config(d);
        ADD_FAILURE() << "an interval off the sample grid was accepted";
    } catch (const ConfigError& e) {
        EXPECT_NE(std::string(e.what()).find("analysis.interval"), std::string::npos) << e.what();
    }
    d["analysis"] = {{"interval", 0.05}, {"orifice", {{"height", -1.0}}}};
    EXPECT_THROW(parse_run_config(d), ConfigError);
    d["analysis"] = {{"interval", 0.05}, {"unknown", 1}};
    EXPECT_THROW(parse_run_config(d), ConfigError);
    d["analysis"] = {{"interval", 0.05}};
    EXPECT_EQ(parse_run_config(d).analysis.interval, 0.05);
}

}  // namespace
}  // namespace silo::run_test
