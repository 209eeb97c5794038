// Batches whose members are at different steps of their own: runs that join a running batch
// (RunOptions::join_offers), paused runs at different steps resumed together, and the pieces
// that make them exact (make_batch / extract_run with step offsets, each run's chunk ends).
// Each run must give the same bits as alone.
#include <gtest/gtest.h>

#include <functional>
#include <string>
#include <vector>

#include "engine/core/batch.hpp"
#include "engine/run/run_chunk_ends.hpp"
#include "run_test_helpers.hpp"

namespace {
using namespace silo;
using namespace silo::run_test;

// run.h5 of a run alone and of the same run in a batch: the same exits, snapshots and time
// series, every bit; all but the list-rebuild counter, which is the batch's (it rebuilds when
// any of its runs needs it, which changes no result).
void expect_same_run_file(const std::string& alone, const std::string& batched) {
    RunFileReader a(alone), b(batched);
    const auto ea = a.exits(), eb = b.exits();
    ASSERT_EQ(ea.size(), eb.size()) << "exit logs differ in length";
    EXPECT_GT(ea.size(), 0u);
    for (std::size_t k = 0; k < ea.size(); ++k) EXPECT_TRUE(same_exit(ea[k], eb[k])) << "exit " << k;
    for (const char* c : {"time", "kinetic_translational", "kinetic_rotational", "active", "exited",
                          "pair_contacts", "max_overlap_ratio"}) {
        const auto ta = a.timeseries(c), tb = b.timeseries(c);
        EXPECT_GT(ta.size(), 0u) << c;
        EXPECT_TRUE(same_bits(ta, tb)) << "time series '" << c << "' differs (" << ta.size() << " vs " << tb.size()
                                       << " rows)";
    }
    ASSERT_EQ(a.snapshot_count(), b.snapshot_count());
    for (std::int64_t k = 0; k < a.snapshot_count(); ++k) {
        const Snapshot sa = a.snapshot(k), sb = b.snapshot(k);
        EXPECT_EQ(sa.step, sb.step) << "snapshot " << k;
        EXPECT_TRUE(same_bits(sa.position, sb.position)) << "snapshot " << k;
        EXPECT_TRUE(same_bits(sa.velocity, sb.velocity)) << "snapshot " << k;
        EXPECT_EQ(sa.contacts.size(), sb.contacts.size()) << "snapshot " << k;
    }
}

void expect_same_as_alone(const std::string& alone, const std::string& batched) {
    SCOPED_TRACE(batched);
    ASSERT_TRUE(fs::exists(batched + "/result.json"));
    EXPECT_EQ(read_json(alone + "/result.json")["stop_reason"], read_json(batched + "/result.json")["stop_reason"]);
    expect_identical_physics(load_state(alone + "/final_state.ckpt"), load_state(batched + "/final_state.ckpt"));
    expect_same_run_file(alone + "/run.h5", batched + "/run.h5");
}

// Three discharges of two fills (rods and spheres: different skins and sizes), of different
// lengths, with snapshots; each also run alone.
struct Discharges {
    TempDir tmp;
    std::vector<RunConfig> configs;
    std::vector<std::string> alone;

    Discharges() {
        const json rods = rod_fill(100, 21);
        const json spheres = sphere_fill(100, 23);
        EXPECT_EQ(run(parse_run_config(rods), tmp.sub("rods")).status, "completed");
        EXPECT_EQ(run(parse_run_config(spheres), tmp.sub("spheres")).status, "completed");
        const double rates[] = {0.5, 0.0, 1.28};
        const double orifices[] = {0.045, 0.04, 0.035};
        const double lengths[] = {0.10, 0.06, 0.08};
        for (int k = 0; k < 3; ++k) {
            json d = k < 2 ? discharge_of(rods, tmp.sub("rods/final_state.ckpt"), orifices[k], rates[k], lengths[k])
                           : discharge_of(spheres, tmp.sub("spheres/final_state.ckpt"), orifices[k], rates[k], lengths[k]);
            d["name"] = "d" + std::to_string(k);
            d["time"]["snapshot_interval"] = 0.03;
            configs.push_back(parse_run_config(d));
            alone.push_back(tmp.sub("alone" + std::to_string(k)));
            EXPECT_NE(run(configs.back(), alone.back()).status, "failed");
        }
    }
    std::string dir(const std::string& name) const { return tmp.sub(name); }
};

// Runs that join a running batch at chunk ends (one before any member has ended, one after the
// first has ended and left) give the bits they give alone, and so do the members they joined.
TEST(BatchRefill, RunsJoiningARunningBatchEqualTheRunsAlone) {
    Discharges d;
    const std::vector<std::string> out = {d.dir("b0"), d.dir("b1"), d.dir("b2")};
    auto cpu = make_cpu_backend(2);
    RunOptions opt;
    int asked = 0;
    std::vector<std::string> answers;
    opt.join_offers = [&](int) {
        std::vector<JoinOffer> offers;
        ++asked;
        auto answer = [&](bool joined, const std::string& why) { answers.push_back(joined ? "joined" : why); };
        if (asked == 7) offers.push_back({d.configs[1], out[1], answer});
        if (asked == 31) offers.push_back({d.configs[2], out[2], answer});
        return offers;
    };
    const std::vector<RunSummary> s = run_batch({d.configs[0]}, {out[0]}, *cpu, opt);
    ASSERT_EQ(s.size(), 3u);
    EXPECT_EQ(answers, (std::vector<std::string>{"joined", "joined"}));
    for (int k = 0; k < 3; ++k) expect_same_as_alone(d.alone[k], out[k]);
}

// Runs paused at different steps of their own (and one not started) resume as one batch, are
// paused again mid-way and resumed: each equals its uninterrupted run.
TEST(BatchRefill, PausedRunsAtDifferentStepsResumeTogetherAsUninterrupted) {
    Discharges d;
    const std::vector<std::string> out = {d.dir("p0"), d.dir("p1"), d.dir("p2")};
    EXPECT_EQ(run(d.configs[0], out[0], 1, false, 2300).status, "interrupted");
    EXPECT_EQ(run(d.configs[1], out[1], 1, false, 4100).status, "interrupted");
    auto cpu = make_cpu_backend(2);
    RunOptions opt;
    opt.resume = true;
    opt.halt_after_steps = 1700;
    for (const RunSummary& s : run_batch(d.configs, out, *cpu, opt)) EXPECT_EQ(s.status, "interrupted");
    EXPECT_EQ(load_state(out[0] + "/checkpoints/ckpt_000000004000.ckpt").step, 4000);
    EXPECT_EQ(load_state(out[1] + "/checkpoints/ckpt_000000005800.ckpt").step, 5800);
    EXPECT_EQ(load_state(out[2] + "/checkpoints/ckpt_000000001700.ckpt").step, 1700);
    opt.halt_after_steps = 0;
    for (const RunSummary& s : run_batch(d.configs, out, *cpu, opt)) EXPECT_NE(s.status, "interrupted");
    for (int k = 0; k < 3; ++k) expect_same_as_alone(d.alone[k], out[k]);
}

// An offer that cannot join (other time settings; a start state that is not there) is refused
// with the reason, leaves no run directory, and the batch goes on as if it had not come.
TEST(BatchRefill, AnOfferThatCannotJoinIsRefusedAndTheBatchGoesOn) {
    Discharges d;
    RunConfig other_dt = d.configs[1];
    other_dt.time.dt = 2e-5;
    RunConfig no_start = d.configs[2];
    no_start.discharge.initial_state = d.dir("missing/final_state.ckpt");
    auto cpu = make_cpu_backend(1);
    RunOptions opt;
    int asked = 0;
    std::vector<std::pair<bool, std::string>> answers;
    opt.join_offers = [&](int) {
        std::vector<JoinOffer> offers;
        if (++asked != 5) return offers;
        auto answer = [&](bool joined, const std::string& why) { answers.push_back({joined, why}); };
        offers.push_back({other_dt, d.dir("x1"), answer});
        offers.push_back({no_start, d.dir("x2"), answer});
        offers.push_back({d.configs[0], d.dir("b0"), answer});  // the directory of a member
        return offers;
    };
    run_batch({d.configs[0]}, {d.dir("b0")}, *cpu, opt);
    ASSERT_EQ(answers.size(), 3u);
    for (const auto& [joined, why] : answers) EXPECT_FALSE(joined);
    EXPECT_NE(answers[0].second.find("time.dt"), std::string::npos) << answers[0].second;
    EXPECT_NE(answers[1].second.find("missing"), std::string::npos) << answers[1].second;
    EXPECT_NE(answers[2].second.find("already in this batch"), std::string::npos) << answers[2].second;
    EXPECT_FALSE(fs::exists(d.dir("x1")));
    EXPECT_FALSE(fs::exists(d.dir("x2")));
    expect_same_as_alone(d.alone[0], d.dir("b0"));
}

// make_batch counts from the furthest run; each run's exit steps go into the batch's count and
// come back out unchanged, at the run's own step.
TEST(BatchRefill, MakeBatchKeepsEachRunsOwnStepAndExitSteps) {
    auto state = [](std::int64_t step, std::vector<std::int64_t> exits) {
        SimState s;
        s.resize(static_cast<int>(exits.size()));
        s.runs.resize(1);
        s.step = step;
        s.exit_step = exits;
        return s;
    };
    const SimState a = state(500, {120, -1, 499}), b = state(2000, {-1, 1999}), c = state(0, {-1});
    const SimState batch = make_batch({a, b, c});
    EXPECT_EQ(batch.step, 2000);
    EXPECT_EQ(batch.step_offset, (std::vector<std::int64_t>{1500, 0, 2000}));
    // In the batch's count: a's exit at its own step 120 was at batch step 1620.
    EXPECT_EQ(batch.exit_step, (std::vector<std::int64_t>{1620, -1, 1999, -1, 1999, -1}));
    EXPECT_EQ(own_step(batch, 0), 500);
    EXPECT_EQ(own_step(batch, 2), 0);
    const SimState* inputs[] = {&a, &b, &c};
    for (int k = 0; k < 3; ++k) {
        const SimState r = extract_run(batch, k);
        EXPECT_EQ(r.step, inputs[k]->step);
        EXPECT_EQ(r.exit_step, inputs[k]->exit_step);
        EXPECT_TRUE(r.step_offset.empty());
    }
    // A batch of runs at steps of their own is written run by run, never as one checkpoint.
    TempDir tmp;
    EXPECT_THROW(write_checkpoint(tmp.sub("batch.ckpt"), batch, DriverProgress{}, "{}"), std::invalid_argument);
}

// A run's chunks end at the multiples of each of its intervals and at its max_time.
TEST(BatchRefill, ChunkEndsFallOnEachIntervalsMultiplesAndOnMaxTime) {
    RunChunkEnds e;
    e.sample = 100;
    e.snapshot = 250;
    e.precision = 0;
    e.last = 1030;
    EXPECT_EQ(e.next_after(0), 100);
    EXPECT_EQ(e.next_after(230), 250);
    EXPECT_EQ(e.next_after(250), 300);
    EXPECT_EQ(e.next_after(1017), 1030);  // max_time before the next sample
    EXPECT_TRUE(e.at(300));
    EXPECT_TRUE(e.at(750));
    EXPECT_TRUE(e.at(1030));
    EXPECT_FALSE(e.at(1017));
    EXPECT_FALSE(e.at(260));
    e.precision = 70;
    EXPECT_EQ(e.next_after(0), 70);
    EXPECT_EQ(e.next_after(140), 200);
    EXPECT_TRUE(e.at(210));
    EXPECT_FALSE(e.at(215));
}

}  // namespace
