// What the stop on precision (discharge.precision, docs/campaign.md) would have saved a campaign's
// finished discharges: each run's recorded exits are replayed through the rule the driver applies
// (engine/run/precision_stop.hpp, the flow-rate analysis itself), at the rule's check instants,
// and the first instant the rule holds is where that run would have stopped.
//
//   precision_replay CAMPAIGN_DIR [--target E] [--min-exits N] [--check-interval S]
//                    [--rate PARTICLE_STEPS_PER_S]
//
// Two targets per run: the run's own full-protocol relative error (the stop at equal Q error:
// what the same answer costs) and E (default 0.03). Reads the database read-only and each
// finished discharge's run.h5; runs without a run.h5 are listed as skipped. Prints JSON: per run
// the full protocol's Q and window, the instant each target is met, the Q there, and the
// particle-steps (N x steps) saved, with GPU seconds at --rate (default the paper campaign's
// H100 figure of docs/performance.md; pass the card's own).
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "analysis/flow_rate.hpp"
#include "campaign/campaign_file.hpp"
#include "campaign/run_analysis.hpp"
#include "db/campaign_db.hpp"
#include "engine/run/precision_stop.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

struct ReplayOptions {
    double target = 0.03;
    std::int64_t min_exits = 1000;
    double check_interval = 0.1;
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

// The first check instant at which `rule` holds, replaying the exits as the driver sees them
// (every exit up to the instant); NaN when it never holds before the run's end.
json first_stop(const silo::PrecisionStop& rule, const RecordedRun& run, const ReplayOptions& replay) {
    std::vector<double> so_far;
    std::size_t next = 0;
    const auto checks = static_cast<std::int64_t>(std::floor(run.end_time / rule.check_interval));
    for (std::int64_t k = 1; k <= checks; ++k) {
        const double now = static_cast<double>(k) * rule.check_interval;
        while (next < run.exit_times.size() && run.exit_times[next] <= now) so_far.push_back(run.exit_times[next++]);
        const silo::PrecisionEstimate e = silo::estimate_precision(rule, so_far, run.grain_mass, run.grains, now);
        if (!e.met) continue;
        const double saved_steps = std::round((run.end_time - now) / run.dt);
        const double saved = saved_steps * static_cast<double>(run.grains);
        return {{"met", true},
                {"time_s", now},
                {"relative_error", e.relative_error},
                {"exits_in_window", e.exits_in_window},
                {"saved_simulated_s", run.end_time - now},
                {"saved_fraction", (run.end_time - now) / run.end_time},
                {"saved_particle_steps", saved},
                {"saved_gpu_s", saved / replay.rate}};
    }
    return {{"met", false}};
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

json full_protocol(const RecordedRun& run, const silo::analysis::FlowRateOptions& options) {
    const silo::analysis::FlowRateResult q = silo::analysis::measure_flow_rate(run.log, options);
    return {{"q_kg_s", q.q_kg_per_s},
            {"relative_error", q.has_flow_rate ? q.q_kg_per_s_stderr / q.q_kg_per_s : -1.0},
            {"window_begin", q.t_begin},
            {"window_end", q.t_end},
            {"exits_in_window", q.exits_in_window},
            {"has_flow_rate", q.has_flow_rate}};
}

silo::PrecisionStop rule_for(const silo::analysis::FlowRateOptions& flow, double target, const ReplayOptions& replay) {
    silo::PrecisionStop rule;
    rule.relative_error = target;
    rule.min_exits = replay.min_exits;
    rule.start_mass_fraction = flow.start_mass_fraction;
    rule.blocks = flow.blocks;
    rule.clog_gap_threshold = flow.clog_gap_threshold;
    rule.check_interval = replay.check_interval;
    return rule;
}

json replay_task(const fs::path& campaign, const silo::db::Task& task, const ReplayOptions& replay) {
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
    out["full"] = full_protocol(run, flow);
    const double own = out["full"]["relative_error"].get<double>();
    if (own > 0) out["equal_error"] = first_stop(rule_for(flow, own, replay), run, replay);
    out["target"] = first_stop(rule_for(flow, replay.target, replay), run, replay);
    return out;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"Replays finished discharges through the stop on precision"};
    std::string campaign;
    ReplayOptions replay;
    app.add_option("campaign", campaign, "campaign directory")->required()->check(CLI::ExistingDirectory);
    app.add_option("--target", replay.target, "relative error target")->check(CLI::Range(1e-4, 1.0));
    app.add_option("--min-exits", replay.min_exits, "exits the window must hold")->check(CLI::Range(1, 100000000));
    app.add_option("--check-interval", replay.check_interval, "s between checks")->check(CLI::Range(1e-4, 100.0));
    app.add_option("--rate", replay.rate, "particle-steps per GPU second")->check(CLI::Range(1.0, 1e13));
    CLI11_PARSE(app, argc, argv);

    silo::db::CampaignDbOptions options;
    options.connection.read_only = true;
    silo::db::CampaignDb db = silo::db::CampaignDb::open(fs::path(campaign) / "campaign.db", options);
    json runs = json::array();
    double total = 0.0, saved_equal = 0.0, saved_target = 0.0;
    for (const silo::db::Task& task : db.tasks(silo::db::TaskState::done)) {
        if (task.kind != silo::db::TaskKind::discharge) continue;
        json r = replay_task(campaign, task, replay);
        if (!r.contains("skipped")) {
            total += r["particle_steps"].get<double>();
            if (r.contains("equal_error") && r["equal_error"]["met"].get<bool>())
                saved_equal += r["equal_error"]["saved_particle_steps"].get<double>();
            if (r["target"]["met"].get<bool>()) saved_target += r["target"]["saved_particle_steps"].get<double>();
        }
        runs.push_back(std::move(r));
    }
    const json summary = {{"target", replay.target},
                          {"min_exits", replay.min_exits},
                          {"rate", replay.rate},
                          {"particle_steps", total},
                          {"saved_at_equal_error", saved_equal},
                          {"saved_at_target", saved_target},
                          {"saved_gpu_s_at_equal_error", saved_equal / replay.rate},
                          {"saved_gpu_s_at_target", saved_target / replay.rate}};
    std::cout << json{{"runs", runs}, {"summary", summary}}.dump(2) << "\n";
    return 0;
}
