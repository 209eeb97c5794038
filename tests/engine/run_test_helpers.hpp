// Helpers of the run-level engine tests (test_runs.cpp, test_gpu_scheme.cpp): small CPU-sized
// configs, running a protocol on a backend, loading states, and bitwise comparisons of states
// and run files.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/core/backend.hpp"
#include "engine/core/config.hpp"
#include "engine/core/sim_state.hpp"
#include "engine/io/checkpoint.hpp"
#include "engine/io/run_file.hpp"
#include "engine/physics/segment_geometry.hpp"
#include "engine/run/run_driver.hpp"
#include "tests/common/temp_dir.hpp"

namespace silo::run_test {

namespace fs = std::filesystem;
using nlohmann::json;
using namespace silo;

// ---------------------------------------------------------------------------------------------
// Helpers

using silo::test::TempDir;

// Small CPU-sized systems. The fill gas is a lattice of spacing 1.05 L, so the silo diameter
// sets how many particles share a layer (and so how tall the gas starts): 9 per layer here.
inline json sphere_fill(int count = 100, std::uint64_t seed = 3) {
    return {{"name", "test-fill-spheres"},
            {"protocol", "fill"},
            {"seed", seed},
            {"particles", {{"shape", "sphere"}, {"diameter", 0.0099}, {"count", count}}},
            {"silo", {{"diameter", 0.05}}},
            {"time", {{"dt", 1e-5}, {"max_time", 3.0}, {"snapshot_interval", 0.0}}}};
}

inline json rod_fill(int count = 120, std::uint64_t seed = 5) {
    return {{"name", "test-fill-rods"},
            {"protocol", "fill"},
            {"seed", seed},
            {"particles", {{"shape", "spherocylinder"}, {"aspect_ratio", 3.3}, {"count", count}}},
            {"silo", {{"diameter", 0.08}}},
            {"time", {{"dt", 1e-5}, {"max_time", 3.0}, {"snapshot_interval", 0.0}}}};
}

// A discharge of the given fill through an orifice of the given diameter.
inline json discharge_of(const json& fill, const std::string& initial_state, double orifice,
                  double rotation_hz, double max_time) {
    json j = fill;
    j["name"] = "test-discharge";
    j["protocol"] = "discharge";
    j["silo"]["orifice_diameter"] = orifice;
    j["silo"]["rotation_hz"] = rotation_hz;
    j["time"]["max_time"] = max_time;
    j["discharge"] = {{"initial_state", initial_state}, {"clog_time", 0.5}};
    return j;
}

inline RunSummary run(const RunConfig& cfg, const std::string& dir, int threads = 1, bool resume = false,
               std::int64_t halt_after = 0, std::int64_t checkpoint_every = 0,
               const std::string& backend_name = "cpu") {
    std::unique_ptr<Backend> backend;
    if (backend_name == "cpu") {
        backend = make_cpu_backend(threads);
    } else {
        std::string why;
        backend = make_cuda_backend(0, why);
        if (!backend) throw std::runtime_error("no CUDA backend: " + why);
    }
    RunOptions opt;
    opt.backend_label = backend_name;
    opt.out_dir = dir;
    opt.threads = threads;
    opt.resume = resume;
    opt.halt_after_steps = halt_after;
    opt.checkpoint_every_steps = checkpoint_every;
    return run_protocol(cfg, *backend, opt);
}

inline SimState load_state(const std::string& path) { return read_checkpoint_state(path); }

// The final state of a settled 100-rod fill (neighbour lists and histories included).
inline SimState load_state_of_a_small_fill(const TempDir& tmp) {
    const RunSummary r = run(parse_run_config(rod_fill(100, 31)), tmp.sub("small-fill"));
    EXPECT_EQ(r.status, "completed");
    return load_state(tmp.sub("small-fill/final_state.ckpt"));
}

inline json read_json(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw std::runtime_error("cannot open " + path);
    return json::parse(in);
}

inline std::string slurp(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

// Everything in a directory tree: path -> (content, modification time).
inline std::map<std::string, std::pair<std::string, fs::file_time_type>> tree(const std::string& dir) {
    std::map<std::string, std::pair<std::string, fs::file_time_type>> out;
    for (const auto& e : fs::recursive_directory_iterator(dir))
        if (e.is_regular_file()) out[e.path().string()] = {slurp(e.path().string()), e.last_write_time()};
    return out;
}

template <class T>
inline bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
    return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

#define EXPECT_SAME_BITS(a, b, field) \
    EXPECT_TRUE(same_bits((a).field, (b).field)) << #field " differs"

// The physical state: what the particles are doing, not how the neighbour lists are kept.
inline void expect_identical_physics(const SimState& a, const SimState& b) {
    ASSERT_EQ(a.size(), b.size());
    EXPECT_EQ(a.step, b.step);
    EXPECT_SAME_BITS(a, b, x);
    EXPECT_SAME_BITS(a, b, v);
    EXPECT_SAME_BITS(a, b, q);
    EXPECT_SAME_BITS(a, b, L);
    EXPECT_SAME_BITS(a, b, F);
    EXPECT_SAME_BITS(a, b, T);
    EXPECT_SAME_BITS(a, b, status);
    EXPECT_SAME_BITS(a, b, exit_step);
    EXPECT_SAME_BITS(a, b, exit_velocity);
    EXPECT_SAME_BITS(a, b, wall_history);
}

// Everything, the neighbour lists and counters too (same backend, same runs).
inline void expect_identical_states(const SimState& a, const SimState& b) {
    expect_identical_physics(a, b);
    EXPECT_EQ(a.rebuilds, b.rebuilds);
    EXPECT_EQ(a.capacity, b.capacity);
    EXPECT_SAME_BITS(a, b, omega);
    EXPECT_SAME_BITS(a, b, axis);
    EXPECT_SAME_BITS(a, b, count);
    EXPECT_SAME_BITS(a, b, partner);
    EXPECT_SAME_BITS(a, b, history);
}

inline bool same_exit(const ExitRecord& a, const ExitRecord& b) {
    return a.particle == b.particle && std::memcmp(&a.time, &b.time, sizeof a.time) == 0 &&
           std::memcmp(&a.mass, &b.mass, sizeof a.mass) == 0 &&
           std::memcmp(&a.velocity, &b.velocity, sizeof a.velocity) == 0;
}

// run.h5 of two runs: same exits, same time series (every column, every bit), same snapshots.
inline void expect_identical_run_files(const std::string& h5a, const std::string& h5b) {
    RunFileReader a(h5a), b(h5b);
    const auto ea = a.exits(), eb = b.exits();
    ASSERT_EQ(ea.size(), eb.size()) << "exit logs differ in length";
    for (std::size_t k = 0; k < ea.size(); ++k) EXPECT_TRUE(same_exit(ea[k], eb[k])) << "exit " << k;
    const auto cols = a.timeseries_columns();
    ASSERT_EQ(cols, b.timeseries_columns());
    for (const auto& c : cols) {
        const auto ta = a.timeseries(c), tb = b.timeseries(c);
        EXPECT_GT(ta.size(), 0u) << c;
        EXPECT_TRUE(same_bits(ta, tb)) << "time series '" << c << "' differs (" << ta.size() << " vs "
                                       << tb.size() << " rows)";
    }
    ASSERT_EQ(a.snapshot_count(), b.snapshot_count());
    for (std::int64_t k = 0; k < a.snapshot_count(); ++k) {
        const Snapshot sa = a.snapshot(k), sb = b.snapshot(k);
        EXPECT_EQ(sa.step, sb.step) << "snapshot " << k;
        EXPECT_TRUE(same_bits(sa.id, sb.id)) << "snapshot " << k;
        EXPECT_TRUE(same_bits(sa.position, sb.position)) << "snapshot " << k;
        EXPECT_TRUE(same_bits(sa.velocity, sb.velocity)) << "snapshot " << k;
        EXPECT_TRUE(same_bits(sa.angular_velocity, sb.angular_velocity)) << "snapshot " << k;
        ASSERT_EQ(sa.contacts.size(), sb.contacts.size()) << "snapshot " << k;
        for (std::size_t c = 0; c < sa.contacts.size(); ++c) {
            EXPECT_EQ(sa.contacts[c].i, sb.contacts[c].i);
            EXPECT_EQ(sa.contacts[c].j, sb.contacts[c].j);
            EXPECT_EQ(0, std::memcmp(&sa.contacts[c].force, &sb.contacts[c].force, sizeof(Vec3)));
        }
    }
}

// result.json of two runs agree on everything but the wall clock.
inline void expect_same_result(const json& a, const json& b) {
    for (const char* key : {"status", "stop_reason", "exits", "remaining", "steps", "simulated_time",
                            "column_height", "packing_fraction", "protocol", "name"}) {
        EXPECT_EQ(a.contains(key), b.contains(key)) << key;
        if (a.contains(key) && b.contains(key)) EXPECT_EQ(a[key], b[key]) << key;
    }
}

// ---- Geometry of a state, computed here from the segment functions (not from Diagnostics).

struct Geometry {
    double max_pair_overlap = 0.0;  // m
    double max_wall_overlap = 0.0;  // m, side wall and bottom, every end sphere
    int outside = 0;                // particles beyond the walls by more than 1 % of d
    int pairs_touching = 0;
};

inline Geometry measure_geometry(const SimState& s) {
    const RunParams& rp = s.runs[0];
    const double r = rp.shape.radius, h = rp.shape.half_axis, d = 2.0 * r;
    const double R = rp.silo.silo_radius;
    Geometry g;
    const int n = s.size();
    for (int i = 0; i < n; ++i) {
        if (!(s.status[i] & kActive)) continue;
        const Vec3 e = s.axis[i];
        bool out = false;
        for (double sgn : {-1.0, 1.0}) {
            const Vec3 p = s.x[i] + (sgn * h) * e;
            const double rho = std::hypot(p.x, p.y);
            g.max_wall_overlap = std::max({g.max_wall_overlap, rho + r - R, r - p.z});
            if (rho + r > R + 0.01 * d || p.z < r - 0.01 * d) out = true;
        }
        g.outside += out;
        for (int j = i + 1; j < n; ++j) {
            if (!(s.status[j] & kActive)) continue;
            const ClosestPoints cp = closest_points_segments(s.x[i], s.axis[i], h, s.x[j], s.axis[j], h);
            const double ov = d - norm(cp.p1 - cp.p2);
            if (ov > 0.0) ++g.pairs_touching;
            g.max_pair_overlap = std::max(g.max_pair_overlap, ov);
        }
    }
    return g;
}

// Packing fraction by Monte Carlo: the share of random points of a region that lie inside some
// particle (distance to its core segment below r). The region is the cylinder of the bed that
// leaves out one sphero-diameter along the side wall, the bottom and below the surface (the
// surface taken as the level that 90 % of particle tops stay under), where the packing is
// disturbed by the boundaries.
struct MonteCarloPacking {
    double fraction;
    double bed_height;
    double region_volume;
};

inline MonteCarloPacking monte_carlo_packing(const SimState& s, int samples = 400000) {
    const RunParams& rp = s.runs[0];
    const double r = rp.shape.radius, h = rp.shape.half_axis, d = 2.0 * r;
    std::vector<double> tops;
    for (int i = 0; i < s.size(); ++i)
        if (s.status[i] & kActive) tops.push_back(s.x[i].z + std::abs(s.axis[i].z) * h + r);
    std::sort(tops.begin(), tops.end());
    const double height = tops[static_cast<std::size_t>(0.9 * (tops.size() - 1))];
    const double R_in = rp.silo.silo_radius - d;
    const double z0 = d, z1 = height - d;
    if (z1 <= z0 || R_in <= 0) return {0.0, height, 0.0};
    std::mt19937_64 gen(12345);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    int inside = 0;
    for (int k = 0; k < samples; ++k) {
        const double rho = R_in * std::sqrt(u(gen)), phi = 2.0 * kPi * u(gen);
        const Vec3 p{rho * std::cos(phi), rho * std::sin(phi), z0 + (z1 - z0) * u(gen)};
        for (int i = 0; i < s.size(); ++i) {
            if (!(s.status[i] & kActive)) continue;
            // A point is a degenerate segment: closest point on i's core.
            const ClosestPoints cp = closest_points_segments(s.x[i], s.axis[i], h, p, Vec3{0, 0, 1}, 0.0);
            if (norm2(cp.p1 - p) < r * r) {
                ++inside;
                break;
            }
        }
    }
    return {static_cast<double>(inside) / samples, height, kPi * R_in * R_in * (z1 - z0)};
}

inline double kinetic_energy_per_particle(const SimState& s) {
    const RunParams& rp = s.runs[0];
    double e = 0.0;
    int n = 0;
    for (int i = 0; i < s.size(); ++i) {
        if (!(s.status[i] & kActive)) continue;
        e += 0.5 * rp.shape.mass * norm2(s.v[i]) + rotational_energy(s.axis[i], s.L[i], inertia_of(rp));
        ++n;
    }
    return e / std::max(1, n);
}


}  // namespace silo::run_test
