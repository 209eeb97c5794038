// How the stop on precision (discharge.precision, docs/campaign.md) does on a campaign's finished
// discharges, and what it would have saved them: each run's recorded exits are replayed through
// the rule the driver applies (engine/run/precision_stop.hpp, the flow-rate analysis itself) and
// through the alternatives weighed in docs/decisions/precision-stop-estimate.md, at the rule's
// check instants (bench/precision_rules.hpp); the first instant a rule holds is where that run would have stopped.
//
//   precision_replay CAMPAIGN_DIR [--target E]... [--needed-fraction F]... [--min-exits N]
//                    [--check-interval S] [--shifts K] [--rate PARTICLE_STEPS_PER_S]
//
// Targets: the run's own full-protocol relative error (the stop at equal Q error: what the same
// answer costs) and each E (default 0.03, 0.05, 0.1); and for the tallies, per run, the targets
// whose n* (below) is each --needed-fraction F of the window's exits (default 0.5, 0.7), so that
// every run weighs the same whatever its error. Besides the recorded order, each run is
// replayed K - 1 more times (default K = 20) with the gaps between the exits of its stationary
// window rotated by multiples of n / K: sequences with the run's own rate, correlations and clogs
// that reach each exit count at different exits. The reference ("true") error of a stop after n
// window exits is the full window's error times sqrt(n_full / n), the 1 / sqrt(n) of a stationary
// flow; a rule does well when that is at most the target, on average, with few exits past
// n* = n_full (error_full / target)^2, where the reference error meets the target.
//
// Reads the database read-only and each finished discharge's run.h5; runs without a run.h5 are
// listed as skipped. Prints JSON: per run the full protocol's Q and window and, in the recorded
// order, where the driver's rule stops for each target and the particle-steps (N x steps) saved,
// with GPU seconds at --rate (default the paper campaign's H100 figure of docs/performance.md);
// per rule and F over all replays, the stops' mean reference error / target, mean exits / n*
// and the rms of (Q at the stop - Q full) in units of its expected spread.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "analysis/flow_rate.hpp"
#include "bench/precision_rules.hpp"
#include "campaign/campaign_file.hpp"
#include "campaign/run_analysis.hpp"
#include "db/campaign_db.hpp"
#include "engine/run/precision_stop.hpp"

namespace fs = std::filesystem;
using nlohmann::json;
using silo::bench::Check;

namespace {

struct ReplayOptions {
    std::vector<double> targets = {0.03, 0.05, 0.1};
    std::vector<double> needed_fractions = {0.5, 0.7};
    std::int64_t min_exits = 1000;
    double check_interval = 0.1;
    int shifts = 20;
    double rate = 8.2e8;
};

struct RecordedRun {
    silo::analysis::DischargeLog log;  // what the full protocol measures
    std::vector<double> exit_times;    // the log's, sorted: the replay's order of arrival
    double grain_mass = 0.0;
    std::int64_t grains = 0;
    double end_time = 0.0;
    double dt = 0.0;
};

// The recorded order with the gaps between the window's exits rotated by `by` places: the exits
// before the window and after it stay where they were (a rotation keeps the window's length).
std::vector<double> rotated(const std::vector<double>& times, double t_begin, double t_end, std::size_t by) {
    const auto first = std::upper_bound(times.begin(), times.end(), t_begin);
    const auto last = std::upper_bound(first, times.end(), t_end);
    std::vector<double> gaps;
    double previous = t_begin;
    for (auto it = first; it != last; ++it) gaps.push_back(*it - std::exchange(previous, *it));
    if (gaps.empty()) return times;
    std::rotate(gaps.begin(), gaps.begin() + static_cast<std::ptrdiff_t>(by % gaps.size()), gaps.end());
    std::vector<double> out(times.begin(), first);
    double t = t_begin;
    for (double gap : gaps) out.push_back(std::min(t += gap, t_end));
    out.insert(out.end(), last, times.end());
    return out;
}

RecordedRun read_run(const fs::path& run_dir, const silo::db::Task& task, const json& result) {
    RecordedRun run;
    run.log = silo::campaign::discharge_log(task, silo::RunFileReader((run_dir / "run.h5").string()), result);
    for (const silo::analysis::ExitEvent& e : run.log.exits) run.exit_times.push_back(e.time);
    std::sort(run.exit_times.begin(), run.exit_times.end());
    const json& params = task.params.at("run");
    run.grains = params.at("particles").at("count").get<std::int64_t>();
    run.grain_mass = run.log.initial_mass / static_cast<double>(run.grains);
    run.dt = params.at("time").at("dt").get<double>();
    run.end_time = run.log.end_time;
    return run;
}

silo::PrecisionStop rule_for(const silo::analysis::FlowRateOptions& flow, const ReplayOptions& replay) {
    silo::PrecisionStop rule;
    rule.relative_error = 1.0;  // each target is applied to the checks by first_stop
    rule.min_exits = replay.min_exits;
    rule.start_mass_fraction = flow.start_mass_fraction;
    rule.blocks = flow.blocks;
    rule.clog_gap_threshold = flow.clog_gap_threshold;
    rule.check_interval = replay.check_interval;
    return rule;
}

// Sums over the replays of one rule at one target.
struct Tally {
    int replays = 0, stopped = 0;
    double reference_over_target = 0.0, exits_over_needed = 0.0, q_deviation2 = 0.0, q_spread2 = 0.0;
    void add(const Check* stop, double target, const silo::analysis::FlowRateResult& full) {
        const double n_full = static_cast<double>(full.exits_in_window);
        const double e_full = full.q_kg_per_s_stderr / full.q_kg_per_s;
        const double needed = n_full * std::pow(e_full / target, 2);
        ++replays;
        if (stop == nullptr) return;
        ++stopped;
        const double n = static_cast<double>(stop->rule.exits_in_window);
        const double reference = e_full * std::sqrt(n_full / n);
        reference_over_target += reference / target;
        exits_over_needed += n / needed;
        if (n < n_full) {  // a window inside the full one: Q's differ by sqrt(e^2 - e_full^2)
            q_deviation2 += std::pow(stop->rule.q_kg_per_s / full.q_kg_per_s - 1.0, 2);
            q_spread2 += reference * reference - e_full * e_full;
        }
    }
    json to_json() const {
        return {{"replays", replays},
                {"stopped", stopped},
                {"mean_reference_error_over_target", stopped ? reference_over_target / stopped : -1.0},
                {"mean_exits_over_needed", stopped ? exits_over_needed / stopped : -1.0},
                {"q_deviation_in_expected_spreads", q_spread2 > 0 ? std::sqrt(q_deviation2 / q_spread2) : -1.0}};
    }
};
using Tallies = std::map<std::string, std::map<std::string, Tally>>;  // rule -> n* / n_full -> tally

json stop_json(const Check* stop, const RecordedRun& run, const ReplayOptions& replay) {
    if (stop == nullptr) return {{"met", false}};
    const double saved = std::round((run.end_time - stop->now) / run.dt) * static_cast<double>(run.grains);
    return {{"met", true},
            {"time_s", stop->now},
            {"relative_error", stop->rule.relative_error},
            {"bound", stop->rule.bound},
            {"exits_in_window", stop->rule.exits_in_window},
            {"q_kg_s", stop->rule.q_kg_per_s},
            {"saved_fraction", (run.end_time - stop->now) / run.end_time},
            {"saved_particle_steps", saved},
            {"saved_gpu_s", saved / replay.rate}};
}

// Replays one run K times; tallies every rule at every target, and returns the driver's stops in
// the recorded order.
json replay_run(const RecordedRun& run, const silo::analysis::FlowRateOptions& flow, const ReplayOptions& replay,
                Tallies& tallies) {
    const silo::analysis::FlowRateResult full = silo::analysis::measure_flow_rate(run.log, flow);
    const silo::PrecisionStop rule = rule_for(flow, replay);
    const double own = full.q_kg_per_s_stderr / full.q_kg_per_s;
    std::vector<std::pair<std::string, double>> targets = {{"own", own}};
    for (double t : replay.targets) targets.push_back({json(t).dump(), t});
    json recorded = json::object();
    for (int k = 0; k < replay.shifts; ++k) {
        const std::size_t by = full.exits_in_window * static_cast<std::size_t>(k) / replay.shifts;
        const std::vector<Check> checks = silo::bench::checks_of(
            rule, rotated(run.exit_times, full.t_begin, full.t_end, by), run.grain_mass, run.grains, run.end_time);
        for (const auto& [name, bound] : silo::bench::stop_rules()) {
            for (double f : replay.needed_fractions)  // the target whose n* is f n_full
                tallies[name][json(f).dump()].add(silo::bench::first_stop(checks, bound, own / std::sqrt(f), rule),
                                                  own / std::sqrt(f), full);
            if (k > 0 || name != "driver") continue;
            for (const auto& [label, target] : targets)
                recorded[label] = stop_json(silo::bench::first_stop(checks, bound, target, rule), run, replay);
        }
    }
    return {{"q_kg_s", full.q_kg_per_s},
            {"relative_error", full.q_kg_per_s_stderr / full.q_kg_per_s},
            {"window_begin", full.t_begin},
            {"window_end", full.t_end},
            {"exits_in_window", full.exits_in_window},
            {"driver_stops_recorded_order", recorded}};
}

json replay_task(const fs::path& campaign, const silo::db::Task& task, const ReplayOptions& replay, Tallies& tallies) {
    const fs::path run_dir = campaign / task.run_dir.value_or("tasks/" + task.id) / "run";
    json out = {{"task", task.id}, {"name", task.params.at("run").value("name", task.id)}};
    if (!fs::exists(run_dir / "run.h5") || !fs::exists(run_dir / "result.json")) {
        out["skipped"] = "no run.h5 or result.json";
        return out;
    }
    const json result = json::parse(std::ifstream(run_dir / "result.json"));
    const RecordedRun run = read_run(run_dir, task, result);
    const silo::analysis::FlowRateOptions flow =
        silo::campaign::analysis_options_from_json(task.params.at("analysis")).flow_rate;
    out["simulated_s"] = run.end_time;
    out["particle_steps"] = std::round(run.end_time / run.dt) * static_cast<double>(run.grains);
    out["full"] = replay_run(run, flow, replay, tallies);
    return out;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"Replays finished discharges through the stop on precision"};
    std::string campaign;
    ReplayOptions replay;
    app.add_option("campaign", campaign, "campaign directory")->required()->check(CLI::ExistingDirectory);
    app.add_option("--target", replay.targets, "relative error targets")->check(CLI::Range(1e-4, 1.0));
    app.add_option("--min-exits", replay.min_exits, "exits the window must hold")->check(CLI::Range(1, 100000000));
    app.add_option("--check-interval", replay.check_interval, "s between checks")->check(CLI::Range(1e-4, 100.0));
    app.add_option("--needed-fraction", replay.needed_fractions, "tallied targets, by n* / n_full")
        ->check(CLI::Range(0.01, 1.0));
    app.add_option("--shifts", replay.shifts, "replays of each run")->check(CLI::Range(1, 1000));
    app.add_option("--rate", replay.rate, "particle-steps per GPU second")->check(CLI::Range(1.0, 1e13));
    CLI11_PARSE(app, argc, argv);

    silo::db::CampaignDbOptions options;
    options.connection.read_only = true;
    silo::db::CampaignDb db = silo::db::CampaignDb::open(fs::path(campaign) / "campaign.db", options);
    json runs = json::array();
    Tallies tallies;
    for (const silo::db::Task& task : db.tasks(silo::db::TaskState::done))
        if (task.kind == silo::db::TaskKind::discharge) runs.push_back(replay_task(campaign, task, replay, tallies));
    json summary = {{"min_exits", replay.min_exits}, {"shifts", replay.shifts}, {"rate", replay.rate}};
    for (const auto& [name, by_target] : tallies)
        for (const auto& [label, tally] : by_target) summary["rules"][name][label] = tally.to_json();
    std::cout << json{{"runs", runs}, {"summary", summary}}.dump(2) << "\n";
    return 0;
}
