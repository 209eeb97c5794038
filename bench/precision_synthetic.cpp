// The stop rules weighed for discharge.precision (bench/precision_rules.hpp) on ensembles of
// synthetic exit sequences whose true error is known: for a stationary flow the relative error
// of Q over n exits is sqrt(g / n), with g the statistical inefficiency of the process:
//   poisson: exponential gaps, g = 1;
//   gamma4:  gamma-distributed gaps of shape 4, more regular than Poisson, g = 1 / 4;
//   mmpp:    Poisson exits at a rate switching between (1 +- a) lambda, with a = 0.4, at a rate
//            s = 10 / s each way (correlation time 1 / (2 s) = 0.05 s), like a flow that arches and
//            releases; g = 1 + a^2 lambda / s (5 at lambda = 250 / s).
// A rule does well when the true error at its stop is at most the target on average, with few
// exits past n* = g / target^2, where the true error meets the target.
//
//   precision_synthetic [--process poisson|gamma4|mmpp] [--runs N] [--target E] [--rate LAMBDA]
//                       [--min-exits N] [--check-interval S] [--length L]
//
// Each sequence: 1000 exits before the window opens, then L n* more (default 3). Prints JSON, per
// rule: stops, mean true error / target, its spread, the fraction of stops above 1.1 x target,
// and mean exits / n*.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "bench/precision_rules.hpp"

using nlohmann::json;

namespace {

struct Options {
    std::string process = "poisson";
    int runs = 200;
    double target = 0.03;
    double rate = 250.0;
    std::int64_t min_exits = 200;
    double check_interval = 0.1;
    double length = 3.0;
};

constexpr int kBeforeWindow = 1000;
constexpr double kMmppAmplitude = 0.4, kMmppSwitchRate = 10.0;

double inefficiency_of(const Options& o) {
    if (o.process == "gamma4") return 0.25;
    if (o.process == "mmpp") return 1.0 + kMmppAmplitude * kMmppAmplitude * o.rate / kMmppSwitchRate;
    return 1.0;
}

// `count` exit times of the process, seeded.
std::vector<double> exits_of(const Options& o, std::size_t count, std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::vector<double> t;
    double now = 0.0;
    if (o.process == "mmpp") {
        std::exponential_distribution<double> stay(kMmppSwitchRate);
        double sign = 1.0, switch_at = stay(rng);
        while (t.size() < count) {
            std::exponential_distribution<double> gap(o.rate * (1.0 + sign * kMmppAmplitude));
            const double next = now + gap(rng);
            if (next > switch_at) {  // memoryless: restart the gap at the switch
                now = switch_at;
                sign = -sign;
                switch_at += stay(rng);
                continue;
            }
            t.push_back(now = next);
        }
        return t;
    }
    std::gamma_distribution<double> gamma(4.0, 1.0 / (4.0 * o.rate));
    std::exponential_distribution<double> exponential(o.rate);
    while (t.size() < count) t.push_back(now += o.process == "gamma4" ? gamma(rng) : exponential(rng));
    return t;
}

struct Tally {
    int stopped = 0, above = 0;
    double ratio = 0.0, ratio2 = 0.0, exits = 0.0;
};

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"The stop rules on synthetic exit sequences of known error"};
    Options o;
    app.add_option("--process", o.process, "poisson, gamma4 or mmpp")
        ->check(CLI::IsMember({"poisson", "gamma4", "mmpp"}));
    app.add_option("--runs", o.runs, "sequences")->check(CLI::Range(1, 100000));
    app.add_option("--target", o.target, "relative error target")->check(CLI::Range(1e-3, 0.5));
    app.add_option("--rate", o.rate, "mean exits per s")->check(CLI::Range(1.0, 1e5));
    app.add_option("--min-exits", o.min_exits, "exits the window must hold")->check(CLI::Range(2, 100000000));
    app.add_option("--check-interval", o.check_interval, "s between checks")->check(CLI::Range(1e-4, 100.0));
    app.add_option("--length", o.length, "window exits generated, in n*")->check(CLI::Range(1.0, 100.0));
    CLI11_PARSE(app, argc, argv);

    const double g = inefficiency_of(o), needed = g / (o.target * o.target);
    const auto count = static_cast<std::size_t>(kBeforeWindow + o.length * needed);
    const auto grains = static_cast<std::int64_t>(count) + 1;
    silo::PrecisionStop rule;
    rule.relative_error = 1.0;  // the target is applied by first_stop
    rule.min_exits = o.min_exits;
    rule.start_mass_fraction = static_cast<double>(kBeforeWindow) / static_cast<double>(grains);
    rule.check_interval = o.check_interval;
    std::map<std::string, Tally> tallies;
    for (int k = 0; k < o.runs; ++k) {
        const std::vector<double> t = exits_of(o, count, 1000 + static_cast<std::uint64_t>(k));
        const std::vector<silo::bench::Check> checks = silo::bench::checks_of(rule, t, 1e-3, grains, t.back());
        for (const auto& [name, bound] : silo::bench::stop_rules()) {
            const silo::bench::Check* stop = silo::bench::first_stop(checks, bound, o.target, rule);
            if (stop == nullptr) continue;
            const double n = static_cast<double>(stop->rule.exits_in_window);
            const double ratio = std::sqrt(g / n) / o.target;
            Tally& s = tallies[name];
            ++s.stopped;
            s.above += ratio > 1.1;
            s.ratio += ratio;
            s.ratio2 += ratio * ratio;
            s.exits += n / needed;
        }
    }
    json out = {{"process", o.process},
                {"inefficiency", g},
                {"needed_exits", needed},
                {"target", o.target},
                {"runs", o.runs},
                {"min_exits", o.min_exits},
                {"check_interval", o.check_interval}};
    for (const auto& [name, s] : tallies) {
        const double mean = s.ratio / s.stopped;
        out["rules"][name] = {{"stopped", s.stopped},
                              {"mean_true_error_over_target", mean},
                              {"spread", std::sqrt(std::max(0.0, s.ratio2 / s.stopped - mean * mean))},
                              {"fraction_above_1.1", static_cast<double>(s.above) / s.stopped},
                              {"mean_exits_over_needed", s.exits / s.stopped}};
    }
    std::cout << out.dump(2) << "\n";
    return 0;
}
