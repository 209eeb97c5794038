// The stop on precision (discharge.precision):
//  - the estimate is the flow-rate analysis's block error: for Poisson exits it is close to
//    1 / sqrt(n) (independent of the code), for exits at a constant rate close to 0;
//  - the rule is met only with the error times its margin, 1 + 2 / sqrt(2 (blocks - 1)), at or
//    below the target and min_exits in the window;
//  - replayed check by check on seeded Poisson discharges, it stops on average where the analytic
//    error 1 / sqrt(n) is at most the target (the first passage of the bare estimate stopped about
//    15 % above it), without running far past where 1 / sqrt(n) crosses the target;
//  - checks fall on the chunks that reach a multiple of the check interval;
//  - a discharge whose target is met stops on it, with fewer exits than the fraction stop, and
//    one whose target is out of reach runs to the fraction; resumed, it stops at the same step;
//  - the config key is written out only when used, so runs without it keep their ids.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "engine/core/config.hpp"
#include "engine/run/precision_stop.hpp"
#include "run_test_helpers.hpp"

namespace silo {
namespace {

using nlohmann::json;

PrecisionStop rule(double target, std::int64_t min_exits) {
    PrecisionStop q;
    q.relative_error = target;
    q.min_exits = min_exits;
    q.start_mass_fraction = 0.1;
    q.blocks = 20;
    q.clog_gap_threshold = 1.0;
    return q;
}

// n exits of a Poisson process of rate lambda (1/s), after `skip` earlier ones.
std::vector<double> poisson_exits(int n, double lambda, std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::exponential_distribution<double> gap(lambda);
    std::vector<double> t;
    double now = 0;
    for (int k = 0; k < n; ++k) t.push_back(now += gap(rng));
    return t;
}

TEST(PrecisionStop, PoissonExitsGiveAnErrorNearOneOverRootN) {
    const int grains = 20000;
    const std::vector<double> t = poisson_exits(4000, 500.0, 7);
    // The window opens after 10 % of the 20000 grains (2000 exits): 2000 exits in it.
    const PrecisionEstimate e = estimate_precision(rule(0.045, 1000), t, 1e-3, grains, t.back());
    ASSERT_TRUE(e.measured);
    EXPECT_NEAR(static_cast<double>(e.exits_in_window), 2000.0, 2.0);
    const double poisson = 1.0 / std::sqrt(2000.0);  // 2.24 %
    // A 20-block estimate of a standard error scatters by about 1 / sqrt(2 * 19) = 16 %.
    EXPECT_GT(e.relative_error, 0.6 * poisson);
    EXPECT_LT(e.relative_error, 1.4 * poisson);
    // With the margin (1.32 e) a 4.5 % target is met for any error below 3.4 %.
    EXPECT_TRUE(estimate_precision(rule(0.045, 1000), t, 1e-3, grains, t.back()).met) << e.relative_error;
    EXPECT_FALSE(estimate_precision(rule(0.01, 1000), t, 1e-3, grains, t.back()).met) << "1 % is out of reach";
    EXPECT_FALSE(estimate_precision(rule(0.045, 2500), t, 1e-3, grains, t.back()).met)
        << "2000 exits in the window are fewer than min_exits";
}

TEST(PrecisionStop, ExitsAtAConstantRateMeetTheTargetOnceMinExitsAreIn) {
    std::vector<double> t;
    for (int k = 1; k <= 3000; ++k) t.push_back(k * 0.002);
    // 2700 exits in the window: Poisson exits would give 1.9 %; a steady stream gives only the
    // rounding of 20 blocks to whole exits.
    const PrecisionEstimate e = estimate_precision(rule(0.005, 1500), t, 1e-3, 10000, t.back());
    ASSERT_TRUE(e.measured);
    EXPECT_LT(e.relative_error, 0.005);
    EXPECT_TRUE(e.met);
    EXPECT_FALSE(estimate_precision(rule(0.005, 2800), t, 1e-3, 10000, t.back()).met);
    // Before the window opens (fewer than 10 % of the grains out) there is nothing to measure.
    const std::vector<double> early(t.begin(), t.begin() + 900);
    EXPECT_FALSE(estimate_precision(rule(0.5, 2), early, 1e-3, 10000, early.back()).measured);
}

TEST(PrecisionStop, TimeLeftScalesWithTheSquareOfTheErrorRatio) {
    PrecisionEstimate e;
    e.measured = true;
    e.relative_error = 0.05;
    e.bound = 0.06;  // what the rule compares, the margin included
    e.exits_in_window = 1000;
    e.window_begin = 1.0;
    // 1000 exits in 2 s; a 3 % target needs (0.06 / 0.03)^2 = 4 times as many: 3000 more, 6 s.
    EXPECT_NEAR(precision_time_left(rule(0.03, 100), e, 3.0), 6.0, 1e-12);
    EXPECT_EQ(precision_time_left(rule(0.10, 100), e, 3.0), 0.0);
    e.measured = false;
    EXPECT_LT(precision_time_left(rule(0.03, 100), e, 3.0), 0.0);
}

TEST(PrecisionStop, TheEstimateMustMeetTheTargetByTwoOfItsOwnStandardDeviations) {
    // A 20-block error is uncertain by 1 / sqrt(38) of itself: the margin is 1 + 2 / sqrt(38).
    EXPECT_NEAR(precision_margin(rule(0.03, 100)), 1.324443, 1e-6);
    PrecisionStop ten = rule(0.03, 100);
    ten.blocks = 10;
    EXPECT_NEAR(precision_margin(ten), 1.471405, 1e-6) << "1 + 2 / sqrt(18)";

    const std::vector<double> t = poisson_exits(4000, 500.0, 11);
    const PrecisionEstimate bare = window_error(rule(0.03, 1000), t, 1e-3, 20000, t.back());
    ASSERT_TRUE(bare.measured);
    EXPECT_FALSE(bare.met);
    const double e = bare.relative_error;
    // Between the bare error and the error with the margin the target is not met; above, it is.
    const PrecisionEstimate short_of = estimate_precision(rule(1.2 * e, 1000), t, 1e-3, 20000, t.back());
    EXPECT_DOUBLE_EQ(short_of.relative_error, e);
    EXPECT_NEAR(short_of.bound, 1.324443 * e, 1e-6 * e);
    EXPECT_FALSE(short_of.met) << "bare error " << e << " below the target " << 1.2 * e << ", not with the margin";
    EXPECT_TRUE(estimate_precision(rule(1.35 * e, 1000), t, 1e-3, 20000, t.back()).met);
    // Exits after the instant do not count.
    const PrecisionEstimate half = window_error(rule(0.03, 1000), t, 1e-3, 20000, t[2999]);
    EXPECT_NEAR(static_cast<double>(half.exits_in_window), 1000.0, 2.0);
}

// The driver's checks replayed on a Poisson discharge of rate 500 / s: the exits in the window
// when the rule first holds (0 if never).
std::int64_t exits_at_stop(const PrecisionStop& q, const std::vector<double>& t, std::int64_t grains) {
    for (double now = q.check_interval; now <= t.back(); now += q.check_interval) {
        const auto end = std::upper_bound(t.begin(), t.end(), now);
        const PrecisionEstimate e = estimate_precision(q, std::vector<double>(t.begin(), end), 1e-3, grains, now);
        if (e.met) return e.exits_in_window;
    }
    return 0;
}

// For Poisson exits the relative error of Q over n of them is 1 / sqrt(n), whatever the code
// estimates. A 3 % target is met, on the true error, from n* = 1111 exits on. The bare first
// passage stops these at 0.84 n* on average (true error 1.12 times the target); the margin at
// 1.39 n*, the true error 0.87 times the target.
TEST(PrecisionStop, OnPoissonDischargesTheStopMeetsTheTrueErrorOnAverage) {
    const double target = 0.03, needed = 1.0 / (target * target);
    PrecisionStop q = rule(target, 200);
    q.check_interval = 0.05;                    // 25 exits between checks
    const int discharges = 60, grains = 20000;  // the window opens after 2000 exits
    double true_over_target = 0.0, exits_over_needed = 0.0;
    int stopped = 0;
    for (int k = 0; k < discharges; ++k) {
        const std::vector<double> t = poisson_exits(2000 + 3 * static_cast<int>(needed), 500.0, 100 + k);
        const std::int64_t n = exits_at_stop(q, t, grains);
        if (n == 0) continue;
        ++stopped;
        true_over_target += 1.0 / std::sqrt(static_cast<double>(n)) / target;
        exits_over_needed += static_cast<double>(n) / needed;
    }
    ASSERT_EQ(stopped, discharges) << "3 n* exits are enough for every discharge";
    true_over_target /= stopped;
    exits_over_needed /= stopped;
    // The mean of 60 true errors scatters by about 0.14 / sqrt(60) = 1.8 % of the target.
    EXPECT_LE(true_over_target, 1.0) << "the stop came early: the mean true error exceeds the target";
    EXPECT_GE(true_over_target, 0.8) << "the stop came needlessly late";
    EXPECT_LE(exits_over_needed, 1.6);

    PrecisionStop tight = q;
    tight.relative_error = 0.015;  // n* = 4444 exits, more than any of these discharges has
    EXPECT_EQ(exits_at_stop(tight, poisson_exits(2000 + 3 * static_cast<int>(needed), 500.0, 100), grains), 0);
}

// The driver ends a chunk at every multiple of the interval; a check is due in the chunk that
// reaches one, and in no other.
TEST(PrecisionStop, ChecksFallOnTheChunksThatReachAMultipleOfTheInterval) {
    PrecisionStop q = rule(0.03, 100);
    q.check_interval = 0.01;  // 1000 steps of 1e-5 s
    EXPECT_TRUE(precision_check_due(q, 1e-5, 999, 1000));
    EXPECT_TRUE(precision_check_due(q, 1e-5, 0, 1000));
    EXPECT_FALSE(precision_check_due(q, 1e-5, 1000, 1001));
    EXPECT_FALSE(precision_check_due(q, 1e-5, 1000, 1999));
    EXPECT_TRUE(precision_check_due(q, 1e-5, 1999, 2000));
    EXPECT_FALSE(precision_check_due(PrecisionStop{}, 1e-5, 0, 100000)) << "off by default";
}

TEST(PrecisionStop, TheConfigKeyIsWrittenOnlyWhenUsedAndRefusedWhenWrong) {
    run_test::TempDir tmp;
    std::ofstream(tmp.sub("fill.ckpt")) << "x";
    const json fill = run_test::sphere_fill(100, 3);
    json d = run_test::discharge_of(fill, tmp.sub("fill.ckpt"), 0.03, 0.0, 1.0);
    EXPECT_FALSE(to_json(parse_run_config(d))["discharge"].contains("precision"));
    d["discharge"]["precision"] = {{"relative_error", 0.03}};
    const json written = to_json(parse_run_config(d))["discharge"]["precision"];
    EXPECT_EQ(written["relative_error"], 0.03);
    EXPECT_EQ(written["min_exits"], 1000);
    EXPECT_EQ(written["start_mass_fraction"], 0.1);
    EXPECT_EQ(written["blocks"], 20);
    for (const auto& [key, value, field] : std::vector<std::tuple<std::string, json, std::string>>{
             {"relative_error", 0.0, "discharge.precision.relative_error"},
             {"relative_error", 1.5, "discharge.precision.relative_error"},
             {"blocks", 1, "discharge.precision.blocks"},
             {"check_interval", 1e-9, "discharge.precision.check_interval"},
             {"typo", 1, "discharge.precision.typo"}}) {
        json bad = d;
        bad["discharge"]["precision"][key] = value;
        try {
            parse_run_config(bad);
            ADD_FAILURE() << key << " = " << value << " was accepted";
        } catch (const ConfigError& e) {
            EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
        }
    }
}

TEST(PrecisionStop, ADischargeStopsOnItsTargetAndResumedAtTheSameStep) {
    run_test::TempDir tmp;
    const json fill = run_test::sphere_fill(100, 3);
    ASSERT_EQ(run_test::run(parse_run_config(fill), tmp.sub("fill")).status, "completed");
    json dj = run_test::discharge_of(fill, tmp.sub("fill/final_state.ckpt"), 4.0 * 0.0099, 0.5, 3.0);
    dj["discharge"]["stop_remaining_fraction"] = 0.55;  // 45 exits; this small bed clogs near 58

    const RunSummary to_fraction = run_test::run(parse_run_config(dj), tmp.sub("fraction"));
    ASSERT_EQ(to_fraction.status, "completed") << to_fraction.stop_reason << " " << to_fraction.exits << " exits, t "
                                                << to_fraction.simulated_time;
    ASSERT_EQ(to_fraction.stop_reason, "discharged");

    json loose = dj;
    loose["discharge"]["precision"] = {{"relative_error", 0.5}, {"min_exits", 20}, {"check_interval", 0.01}};
    const RunSummary stopped = run_test::run(parse_run_config(loose), tmp.sub("loose"));
    EXPECT_EQ(stopped.status, "completed");
    EXPECT_EQ(stopped.stop_reason.rfind("precision: ", 0), 0u) << stopped.stop_reason;
    EXPECT_LT(stopped.exits, to_fraction.exits);
    EXPECT_GE(stopped.exits, 10 + 20) << "10 % of the grains before the window, then min_exits in it";
    EXPECT_EQ(stopped.steps % 1000, 0) << "a check falls on a multiple of check_interval";

    json tight = dj;
    tight["discharge"]["precision"] = {{"relative_error", 1e-6}, {"min_exits", 20}, {"check_interval", 0.01}};
    const RunSummary unmet = run_test::run(parse_run_config(tight), tmp.sub("tight"));
    EXPECT_EQ(unmet.stop_reason, "discharged") << "a target out of reach runs to the fraction";
    EXPECT_EQ(unmet.exits, to_fraction.exits);
    EXPECT_EQ(unmet.steps, to_fraction.steps);

    // Halted twice and resumed: the same stop, at the same step.
    const RunConfig cfg = parse_run_config(loose);
    const std::int64_t third = std::max<std::int64_t>(1, stopped.steps / 3);
    run_test::run(cfg, tmp.sub("resumed"), 1, false, third, third);
    run_test::run(cfg, tmp.sub("resumed"), 1, true, third, third);
    const RunSummary resumed = run_test::run(cfg, tmp.sub("resumed"), 1, true);
    EXPECT_EQ(resumed.stop_reason, stopped.stop_reason);
    EXPECT_EQ(resumed.steps, stopped.steps);
    EXPECT_EQ(resumed.exits, stopped.exits);
}

}  // namespace
}  // namespace silo
