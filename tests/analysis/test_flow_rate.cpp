// Flow rate on synthetic exit logs whose answer is known by construction.
#include "analysis/flow_rate.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace silo::analysis {
namespace {

constexpr double kRodMass = 3.216e-4;  // kg, L/d = 3.3 (PHYSICS.md)

// Exits at t = k / 100 s, k = 1..n: a rate of exactly 100 /s; k / 100.0 is exact wherever the
// result is representable, so bounds like 2.0 or 6.5 fall exactly on an exit.
DischargeLog regular_log(int n, double mass = 1.0) {
    DischargeLog log;
    for (int k = 1; k <= n; ++k) log.exits.push_back({k / 100.0, mass});
    log.end_time = n / 100.0;
    return log;
}

// A Poisson process of the given rate on [0, duration].
DischargeLog poisson_log(double rate, double duration, std::uint64_t seed, double mass = 1.0) {
    std::mt19937_64 rng(seed);
    std::exponential_distribution<double> wait(rate);
    DischargeLog log;
    for (double t = wait(rng); t <= duration; t += wait(rng)) log.exits.push_back({t, mass});
    log.end_time = duration;
    return log;
}

// Delays every exit after `after` by `gap` s, as a clog of that length would.
void insert_gap(DischargeLog& log, double after, double gap) {
    for (ExitEvent& e : log.exits)
        if (e.time > after) e.time += gap;
    log.end_time += gap;
}

FlowRateOptions whole_log() {
    FlowRateOptions o;
    o.start_mass_fraction = 0.0;  // window opens at t = 0 ...
    o.end_mass_fraction = 1.0;    // ... and closes on the last exit
    return o;
}

TEST(FlowRate, PoissonRateIsRecoveredWithinItsStandardError) {
    const double rate = 200.0;
    const FlowRateResult r = measure_flow_rate(poisson_log(rate, 100.0, 12345));  // default window
    ASSERT_TRUE(r.has_flow_rate) << r.note;
    EXPECT_EQ(r.classification, FlowClassification::continuous);
    EXPECT_EQ(r.excluded_gaps, 0u);
    EXPECT_NEAR(r.q_particles_per_s, rate, 3.0 * r.q_particles_per_s_stderr);
    // Counting statistics of a Poisson process: the error of n / T is sqrt(rate / T).
    const double poisson_error = std::sqrt(rate / r.flowing_time);
    EXPECT_GT(r.q_particles_per_s_stderr, poisson_error / 1.5);
    EXPECT_LT(r.q_particles_per_s_stderr, poisson_error * 1.5);
    // Default window: 10 % to 60 % of the logged mass, i.e. about half of the 100 s.
    EXPECT_NEAR(r.t_begin, 10.0, 1.0);
    EXPECT_NEAR(r.t_end, 60.0, 1.0);
}

TEST(FlowRate, PoissonEnsembleHasUnitPullsAndPoissonErrors) {
    // Over many seeds, (Q - rate) / stderr must have unit spread (a Student t with 19 degrees of
    // freedom for 20 blocks: rms 1.06), and the mean stderr must match sqrt(rate / T) (c4 = 0.99).
    const double rate = 50.0;
    const int seeds = 200;
    double pull2 = 0.0, error_ratio = 0.0;
    for (int s = 0; s < seeds; ++s) {
        const FlowRateResult r = measure_flow_rate(poisson_log(rate, 40.0, 1000 + s), whole_log());
        ASSERT_TRUE(r.has_flow_rate) << r.note;
        const double pull = (r.q_particles_per_s - rate) / r.q_particles_per_s_stderr;
        pull2 += pull * pull;
        error_ratio += r.q_particles_per_s_stderr / std::sqrt(rate / r.flowing_time);
    }
    EXPECT_NEAR(std::sqrt(pull2 / seeds), 1.06, 0.15);
    EXPECT_NEAR(error_ratio / seeds, 0.99, 0.08);
}

TEST(FlowRate, RegularFlowWithoutGaps) {
    const FlowRateResult r = measure_flow_rate(regular_log(1000), whole_log());
    EXPECT_DOUBLE_EQ(r.t_begin, 0.0);
    EXPECT_DOUBLE_EQ(r.t_end, 10.0);
    EXPECT_EQ(r.exits_in_window, 1000u);
    EXPECT_NEAR(r.flowing_time, 10.0, 1e-12);
    EXPECT_NEAR(r.q_particles_per_s, 100.0, 1e-9);
    EXPECT_DOUBLE_EQ(r.flowing_fraction, 1.0);
    EXPECT_EQ(r.classification, FlowClassification::continuous);
}

TEST(FlowRate, GapLongerThanThresholdIsCutOut) {
    // A 1.5 s clog after the exit at 5.00 s turns the 0.01 s interval to the next exit into a
    // 1.51 s one. The whole interval is cut, so the flowing time is the 10 s of the unclogged log
    // less the one 0.01 s interval the gap swallowed, and the exit count is unchanged.
    DischargeLog log = regular_log(1000);
    insert_gap(log, 5.0, 1.5);
    const FlowRateResult r = measure_flow_rate(log, whole_log());
    EXPECT_EQ(r.excluded_gaps, 1u);
    EXPECT_NEAR(r.excluded_time, 1.51, 1e-9);
    EXPECT_NEAR(r.t_end - r.t_begin, 11.5, 1e-9);
    EXPECT_NEAR(r.flowing_time, 9.99, 1e-9);
    EXPECT_NEAR(r.flowing_fraction, 9.99 / 11.5, 1e-9);
    EXPECT_EQ(r.exits_in_window, 1000u);
    EXPECT_NEAR(r.q_particles_per_s, 1000.0 / 9.99, 1e-6);
    EXPECT_EQ(r.classification, FlowClassification::intermittent);
}

TEST(FlowRate, GapShorterThanThresholdIsKept) {
    DischargeLog log = regular_log(1000);
    insert_gap(log, 5.0, 0.5);  // a 0.51 s interval: slow flow, not a clog
    const FlowRateResult r = measure_flow_rate(log, whole_log());
    EXPECT_EQ(r.excluded_gaps, 0u);
    EXPECT_DOUBLE_EQ(r.excluded_time, 0.0);
    EXPECT_NEAR(r.flowing_time, 10.5, 1e-9);
    EXPECT_NEAR(r.q_particles_per_s, 1000.0 / 10.5, 1e-6);
    EXPECT_EQ(r.classification, FlowClassification::continuous);
}

TEST(FlowRate, SeveralGapsAreCountedAndThresholdIsStrict) {
    DischargeLog log = regular_log(1000);
    insert_gap(log, 2.0, 1.5);
    insert_gap(log, 4.0, 0.5);
    insert_gap(log, 7.0, 1.5);
    FlowRateResult r = measure_flow_rate(log, whole_log());
    EXPECT_EQ(r.excluded_gaps, 2u);
    EXPECT_NEAR(r.excluded_time, 2 * 1.51, 1e-9);
    EXPECT_NEAR(r.flowing_time, 10.0 - 2 * 0.01 + 0.5, 1e-9);

    // Exact binary times: an interval of exactly the threshold is kept, a longer one is cut.
    DischargeLog exact;
    for (double t : {0.25, 0.5, 0.75, 1.0, 2.0, 2.25, 2.5, 3.75, 4.0}) exact.exits.push_back({t, 1.0});
    exact.end_time = 4.0;
    FlowRateOptions o = whole_log();
    o.min_exits = 1;
    r = measure_flow_rate(exact, o);
    EXPECT_EQ(r.excluded_gaps, 1u);       // 2.5 -> 3.75; 1.0 -> 2.0 is exactly 1 s and kept
    EXPECT_DOUBLE_EQ(r.excluded_time, 1.25);
    EXPECT_DOUBLE_EQ(r.flowing_time, 2.75);
    o.clog_gap_threshold = 0.5;  // configurable: now both are cut
    r = measure_flow_rate(exact, o);
    EXPECT_EQ(r.excluded_gaps, 2u);
    EXPECT_DOUBLE_EQ(r.excluded_time, 2.25);
}

TEST(FlowRate, ConstantMassGivesMassRateEqualToMassTimesParticleRate) {
    const FlowRateResult r = measure_flow_rate(poisson_log(300.0, 60.0, 7, kRodMass));
    ASSERT_TRUE(r.has_flow_rate);
    EXPECT_NEAR(r.q_kg_per_s, kRodMass * r.q_particles_per_s, 1e-12 * r.q_kg_per_s);
    EXPECT_NEAR(r.q_kg_per_s_stderr, kRodMass * r.q_particles_per_s_stderr, 1e-12 * r.q_kg_per_s);
    EXPECT_NEAR(r.mass_in_window, kRodMass * r.exits_in_window, 1e-12 * r.mass_in_window);
}

TEST(FlowRate, MassFractionBoundsAreHonoured) {
    DischargeLog log = regular_log(1000);
    FlowRateOptions o;
    o.start_mass_fraction = 0.2;  // opens on the 200th exit (2.00 s) ...
    o.end_mass_fraction = 0.7;    // ... closes on the 700th (7.00 s)
    for (double initial_mass : {0.0, 1000.0}) {  // unknown: the logged mass is the same 1000
        log.initial_mass = initial_mass;
        const FlowRateResult r = measure_flow_rate(log, o);
        EXPECT_DOUBLE_EQ(r.t_begin, 2.0);
        EXPECT_DOUBLE_EQ(r.t_end, 7.0);
        EXPECT_EQ(r.exits_in_window, 500u);  // exits 201..700
        EXPECT_NEAR(r.q_particles_per_s, 100.0, 1e-9);
    }
    // Only half of the silo left by the run's end: the fractions refer to the initial mass, the
    // 1400 kg end bound is never reached and the window closes at the run's end.
    log.initial_mass = 2000.0;
    const FlowRateResult r = measure_flow_rate(log, o);
    EXPECT_DOUBLE_EQ(r.t_begin, 4.0);
    EXPECT_DOUBLE_EQ(r.t_end, 10.0);
    EXPECT_EQ(r.exits_in_window, 600u);
}

TEST(FlowRate, TimeBoundsAreHonoured) {
    FlowRateOptions o;
    o.start_mass_fraction = 0.2;
    o.end_mass_fraction = 0.7;
    o.min_start_time = 3.0;  // stricter than the 2.00 s of the mass bound
    o.max_end_time = 6.5;    // stricter than 7.00 s
    const FlowRateResult r = measure_flow_rate(regular_log(1000), o);
    EXPECT_DOUBLE_EQ(r.t_begin, 3.0);
    EXPECT_DOUBLE_EQ(r.t_end, 6.5);
    EXPECT_EQ(r.exits_in_window, 350u);  // exits 301..650
    EXPECT_NEAR(r.flowing_time, 3.5, 1e-12);
}

TEST(FlowRate, RunEndingClogged) {
    // 1000 of 2000 kg left in 10 s, then nothing until the run stopped at 30 s. Window: from 10 %
    // (200th exit, 2 s) to the last exit, since 60 % never left: the 20 s after it are the clog.
    DischargeLog log = regular_log(1000);
    log.end_time = 30.0;
    log.ended_clogged = true;
    log.initial_mass = 2000.0;
    FlowRateResult r = measure_flow_rate(log);
    EXPECT_EQ(r.classification, FlowClassification::permanent_clog);
    ASSERT_TRUE(r.has_flow_rate);  // it flowed before clogging
    EXPECT_DOUBLE_EQ(r.t_begin, 2.0);
    EXPECT_DOUBLE_EQ(r.t_end, 10.0);  // the last exit: the 20 s after it are the clog
    EXPECT_EQ(r.excluded_gaps, 0u);
    EXPECT_NEAR(r.excluded_time, 0.0, 1e-9);
    EXPECT_EQ(r.exits_in_window, 800u);
    EXPECT_NEAR(r.q_particles_per_s, 100.0, 1e-9);

    // A clog detected after less than clog_gap_threshold (a campaign's clog_time of 0.8 s): the
    // trailing 0.8 s without exits would otherwise count as flowing and lower Q by 10 %.
    log = regular_log(1000);
    log.end_time = 10.8;
    log.ended_clogged = true;
    log.initial_mass = 2000.0;
    r = measure_flow_rate(log);
    ASSERT_TRUE(r.has_flow_rate);
    EXPECT_DOUBLE_EQ(r.t_end, 10.0);
    EXPECT_NEAR(r.q_particles_per_s, 100.0, 1e-9);

    // Clogged after a handful of exits: still permanent_clog, but no flow rate.
    log = regular_log(5);
    log.end_time = 30.0;
    log.ended_clogged = true;
    r = measure_flow_rate(log);
    EXPECT_EQ(r.classification, FlowClassification::permanent_clog);
    EXPECT_FALSE(r.has_flow_rate);
    EXPECT_FALSE(r.note.empty());
}

TEST(FlowRate, TooFewExitsGiveNoFlow) {
    FlowRateResult r = measure_flow_rate(regular_log(10));
    EXPECT_EQ(r.classification, FlowClassification::no_flow);
    EXPECT_FALSE(r.has_flow_rate);
    EXPECT_DOUBLE_EQ(r.q_kg_per_s, 0.0);
    EXPECT_FALSE(r.note.empty());

    DischargeLog empty;
    empty.end_time = 100.0;
    r = measure_flow_rate(empty);
    EXPECT_EQ(r.classification, FlowClassification::no_flow);
    EXPECT_FALSE(r.has_flow_rate);
    EXPECT_FALSE(r.note.empty());

    DischargeLog barely_started = regular_log(1000);
    barely_started.initial_mass = 1e5;  // 10 % of it never left
    r = measure_flow_rate(barely_started);
    EXPECT_EQ(r.classification, FlowClassification::no_flow);
    EXPECT_FALSE(r.note.empty());
}

TEST(FlowRate, DriftingRateIsFlagged) {
    // 100 /s for 5 s then 200 /s for 5 s: the last half of the blocks runs at 200, the first at
    // 100, over a mean of 1500 / 10 = 150, so the relative drift is 100 / 150.
    DischargeLog log;
    for (int k = 1; k <= 500; ++k) log.exits.push_back({k / 100.0, 1.0});
    for (int k = 1; k <= 1000; ++k) log.exits.push_back({5.0 + k / 200.0, 1.0});
    log.end_time = 10.0;
    const FlowRateResult r = measure_flow_rate(log, whole_log());
    EXPECT_NEAR(r.relative_drift, 2.0 / 3.0, 0.01);
    EXPECT_NE(r.note.find("drift"), std::string::npos);

    const FlowRateResult steady = measure_flow_rate(poisson_log(200.0, 100.0, 99));
    EXPECT_TRUE(steady.note.empty()) << steady.note;
}

TEST(FlowRate, ExitOrderDoesNotMatter) {
    DischargeLog log = poisson_log(100.0, 50.0, 3);
    const FlowRateResult sorted = measure_flow_rate(log);
    std::shuffle(log.exits.begin(), log.exits.end(), std::mt19937_64(5));
    const FlowRateResult shuffled = measure_flow_rate(log);
    EXPECT_EQ(shuffled.exits_in_window, sorted.exits_in_window);
    EXPECT_DOUBLE_EQ(shuffled.q_kg_per_s, sorted.q_kg_per_s);
    EXPECT_DOUBLE_EQ(shuffled.q_kg_per_s_stderr, sorted.q_kg_per_s_stderr);
}

TEST(FlowRate, InconsistentInputIsRejected) {
    DischargeLog late = regular_log(100);
    late.end_time = 0.5;  // exits up to 1 s
    EXPECT_THROW(measure_flow_rate(late), std::invalid_argument);
    DischargeLog negative = regular_log(100);
    negative.exits[3].mass = -1.0;
    EXPECT_THROW(measure_flow_rate(negative), std::invalid_argument);
    FlowRateOptions reversed;
    reversed.start_mass_fraction = 0.7;
    reversed.end_mass_fraction = 0.2;
    EXPECT_THROW(measure_flow_rate(regular_log(100), reversed), std::invalid_argument);
    FlowRateOptions one_block;
    one_block.blocks = 1;
    EXPECT_THROW(measure_flow_rate(regular_log(100), one_block), std::invalid_argument);
}

FlowRateResult flowing(double q_kg, double q_particles) {
    FlowRateResult r;
    r.has_flow_rate = true;
    r.q_kg_per_s = q_kg;
    r.q_particles_per_s = q_particles;
    return r;
}

TEST(SeedAverage, MeanAndStandardErrorOfHandExample) {
    // Q = 1, 2, 4: mean 7/3, sample variance ((4/3)^2 + (1/3)^2 + (5/3)^2) / 2 = 7/3,
    // standard error sqrt(7/3) / sqrt(3) = sqrt(7) / 3. The run without flow is skipped.
    const SeedAverage a =
        average_over_seeds({flowing(1.0, 10.0), flowing(2.0, 20.0), FlowRateResult{}, flowing(4.0, 40.0)});
    EXPECT_EQ(a.seeds_used, 3u);
    EXPECT_EQ(a.seeds_skipped, 1u);
    EXPECT_DOUBLE_EQ(a.mean_q_kg_per_s, 7.0 / 3.0);
    EXPECT_DOUBLE_EQ(a.stderr_q_kg_per_s, std::sqrt(7.0) / 3.0);
    EXPECT_DOUBLE_EQ(a.mean_q_particles_per_s, 70.0 / 3.0);
    EXPECT_DOUBLE_EQ(a.stderr_q_particles_per_s, 10.0 * std::sqrt(7.0) / 3.0);
}

TEST(SeedAverage, TooFewSeedsGiveNaN) {
    SeedAverage a = average_over_seeds({flowing(2.0, 20.0), FlowRateResult{}});
    EXPECT_EQ(a.seeds_used, 1u);
    EXPECT_DOUBLE_EQ(a.mean_q_kg_per_s, 2.0);
    EXPECT_TRUE(std::isnan(a.stderr_q_kg_per_s));
    a = average_over_seeds({});
    EXPECT_EQ(a.seeds_used, 0u);
    EXPECT_TRUE(std::isnan(a.mean_q_kg_per_s));
    EXPECT_EQ(nlohmann::json::parse(to_json(a))["mean_q_kg_per_s"], nullptr);
}

TEST(FlowRateJson, CarriesEveryField) {
    DischargeLog log = regular_log(1000, kRodMass);
    insert_gap(log, 5.0, 1.5);
    const FlowRateResult r = measure_flow_rate(log, whole_log());
    const nlohmann::json j = nlohmann::json::parse(to_json(r));
    EXPECT_EQ(j["classification"], "intermittent");
    EXPECT_EQ(j["has_flow_rate"], true);
    EXPECT_DOUBLE_EQ(j["q_kg_per_s"].get<double>(), r.q_kg_per_s);
    EXPECT_DOUBLE_EQ(j["q_kg_per_s_stderr"].get<double>(), r.q_kg_per_s_stderr);
    EXPECT_DOUBLE_EQ(j["q_particles_per_s"].get<double>(), r.q_particles_per_s);
    EXPECT_DOUBLE_EQ(j["flowing_time_s"].get<double>(), r.flowing_time);
    EXPECT_DOUBLE_EQ(j["excluded_time_s"].get<double>(), r.excluded_time);
    EXPECT_EQ(j["excluded_gaps"].get<std::size_t>(), 1u);
    EXPECT_EQ(j["exits_in_window"].get<std::size_t>(), 1000u);
    EXPECT_DOUBLE_EQ(j["t_begin_s"].get<double>(), r.t_begin);
    EXPECT_DOUBLE_EQ(j["t_end_s"].get<double>(), r.t_end);
    EXPECT_TRUE(j.contains("note"));
    EXPECT_TRUE(j.contains("relative_drift"));
    EXPECT_TRUE(j.contains("flowing_fraction"));
    EXPECT_TRUE(j.contains("mass_in_window_kg"));
}

}  // namespace
}  // namespace silo::analysis
