// Helpers of the campaign tests: temporary directories, files, and `silo` child processes
// (tests/common/child_runs.hpp).
#pragma once

#include <signal.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "db/sqlite.hpp"
#include "tests/common/child_runs.hpp"
#include "tests/common/read_file.hpp"
#include "tests/common/temp_dir.hpp"

namespace silo::campaign::test {

namespace fs = std::filesystem;

using silo::test::Process;
using silo::test::Ran;
using silo::test::read_file;
using silo::test::TempDir;

inline void write_file(const fs::path& path, const std::string& text) {
    std::ofstream out(path);
    out << text;
}

inline std::string silo_binary() { return SILO_BINARY; }

// Runs `silo ARGS...` to its end; returns the exit code, with stdout and stderr.
inline Ran run_silo(const std::vector<std::string>& args, const fs::path& output_prefix,
                    const std::vector<std::string>& env = {}) {
    std::vector<std::string> argv = {silo_binary()};
    argv.insert(argv.end(), args.begin(), args.end());
    Process p(argv, output_prefix, env);
    const int code = p.exit_code();
    return {code, p.out(), p.err()};
}

// The tiny campaign of the end-to-end tests: 60 spheres in a 5 cm silo, one fill and two
// discharges of well under a second of simulated time each (seconds of CPU in all). The orifice
// is 4 grain diameters: at 3 a discharge at rest clogs after a few grains or not, depending on
// round-off, and these tests need a flow rate. dt = 1e-5
// is allowed for these spheres (a tenth of the contact time is 1.6e-5). Checkpoints are
// frequent so that kills land in and between checkpoint writes.
inline nlohmann::json tiny_campaign(const std::vector<double>& rotation_hz = {0.0, 0.5},
                                    double checkpoint_interval_s = 0.2) {
    return nlohmann::json::parse(R"({
      "name": "tiny",
      "base": {
        "particles": {"count": 60},
        "silo": {"diameter": 0.05},
        "time": {"dt": 1e-5, "snapshot_interval": 0.05}
      },
      "fill_runs": {"time": {"max_time": 2.0}},
      "discharge_runs": {"time": {"max_time": 0.6}},
      "shapes": [{"label": "sphere", "particles": {"shape": "sphere", "diameter": 0.0099}}],
      "matrix": {"orifice_mm": [40], "rotation_hz": [0], "seeds": [1]},
      "analysis": {"flow_rate": {"min_exits": 5, "blocks": 4}}
    })")
        .patch(nlohmann::json::array(
            {{{"op", "replace"}, {"path", "/matrix/rotation_hz"}, {"value", rotation_hz}},
             {{"op", "add"}, {"path", "/base/time/checkpoint_wall_interval"}, {"value", checkpoint_interval_s}}}));
}

// A campaign directory initialised from a campaign file written into `tmp`.
inline fs::path init_dir(const TempDir& tmp, const std::string& name, const nlohmann::json& campaign) {
    const fs::path file = tmp / (name + ".json");
    write_file(file, campaign.dump(2));
    const fs::path dir = tmp / name;
    const auto r = run_silo({"campaign", "init", file.string(), "--dir", dir.string()}, tmp / (name + "-init"));
    EXPECT_EQ(r.code, 0) << r.err;
    return dir;
}

// Everything a task's result says about the physics (not wall times), as text with every
// double written exactly: equal text means bit-for-bit equal numbers.
inline std::map<std::string, std::string> physics_results(db::Connection& c) {
    std::map<std::string, std::string> by_task;
    db::Statement r = c.prepare(
        "SELECT r.task_id, quote(r.q_kg_s), quote(r.q_err_kg_s), quote(r.q_particles_s), "
        "quote(r.window_begin), quote(r.window_end), quote(r.excluded_time), quote(r.clog_count), "
        "quote(r.exits), quote(r.classification), "
        "json_extract(r.json, '$.run.simulated_time'), json_extract(r.json, '$.run.packing_fraction'), "
        "(SELECT group_concat(quantity || '=' || quote(value), ';') FROM "
        "   (SELECT quantity, value FROM orifice_averages o WHERE o.task_id = r.task_id ORDER BY quantity)), "
        "(SELECT group_concat(quote(z_over_d) || ':' || quote(a_eff_over_g), ';') FROM "
        "   (SELECT z_over_d, a_eff_over_g FROM aeff_profiles a WHERE a.task_id = r.task_id ORDER BY z_over_d)) "
        "FROM results r ORDER BY r.task_id");
    while (r.step()) {
        std::string row;
        for (int k = 1; k < r.column_count(); ++k)
            row += (k > 1 ? " | " : "") + (r.is_null(k) ? std::string("NULL") : r.get<std::string>(k));
        by_task[r.get<std::string>(0)] = row;
    }
    return by_task;
}

}  // namespace silo::campaign::test
