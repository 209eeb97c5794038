// Run-level behaviour of the engine with small systems (a few seconds of CPU each), every check
// against an expectation computed here, independently of the engine's own Diagnostics:
//  - a settled fill has no overlap above 1 % of d, every particle inside the silo, and a
//    packing fraction in the range of random packings;
//  - the same run with 1 and 2 threads gives the same bits (final state and run.h5);
//  - the GPU's scheme (wall slots listed at each list build, the end of a step and the begin of
//    the next in one call), stepped on the host, gives the CPU backend's bits (a rotating
//    discharge);
//  - a run halted (as if killed) and resumed from its checkpoints equals an uninterrupted run
//    bit for bit, for a fill and for a discharge with a rotating bottom;
//  - a discharge logs every exit once, at the downward crossing of z = 0, in time order, with
//    the particle's mass, and result.json agrees with the exit log;
//  - a run that blows up ends as status "failed" with a reason, without throwing;
//  - a finished run directory is never overwritten, an unfinished one only resumed.
#include <gtest/gtest.h>
#include <stdlib.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <new>
#include <random>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/core/backend.hpp"
#include "engine/core/config.hpp"
#include "engine/core/sim_state.hpp"
#include "engine/core/one_pass_step.hpp"
#include "engine/core/step_kernels.hpp"
#include "engine/cpu/host_list_build.hpp"
#include "engine/io/checkpoint.hpp"
#include "engine/io/run_file.hpp"
#include "engine/physics/segment_geometry.hpp"
#include "engine/protocols/initial_state.hpp"
#include "engine/run/run_driver.hpp"
#include "tests/engine/backend_param.hpp"

#include "tests/common/temp_dir.hpp"

namespace fs = std::filesystem;
using nlohmann::json;
using namespace silo;

namespace {

// ---------------------------------------------------------------------------------------------
// Helpers

using silo::test::TempDir;

// Small CPU-sized systems. The fill gas is a lattice of spacing 1.05 L, so the silo diameter
// sets how many particles share a layer (and so how tall the gas starts): 9 per layer here.
json sphere_fill(int count = 100, std::uint64_t seed = 3) {
    return {{"name", "test-fill-spheres"},
            {"protocol", "fill"},
            {"seed", seed},
            {"particles", {{"shape", "sphere"}, {"diameter", 0.0099}, {"count", count}}},
            {"silo", {{"diameter", 0.05}}},
            {"time", {{"dt", 1e-5}, {"max_time", 3.0}, {"snapshot_interval", 0.0}}}};
}

json rod_fill(int count = 120, std::uint64_t seed = 5) {
    return {{"name", "test-fill-rods"},
            {"protocol", "fill"},
            {"seed", seed},
            {"particles", {{"shape", "spherocylinder"}, {"aspect_ratio", 3.3}, {"count", count}}},
            {"silo", {{"diameter", 0.08}}},
            {"time", {{"dt", 1e-5}, {"max_time", 3.0}, {"snapshot_interval", 0.0}}}};
}

// A discharge of the given fill through an orifice of the given diameter.
json discharge_of(const json& fill, const std::string& initial_state, double orifice,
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

RunSummary run(const RunConfig& cfg, const std::string& dir, int threads = 1, bool resume = false,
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

SimState load_state(const std::string& path) {
    SimState s;
    DriverProgress d;
    std::string cfg;
    read_checkpoint(path, s, d, cfg);
    return s;
}

// The final state of a settled 100-rod fill (neighbour lists and histories included).
SimState load_state_of_a_small_fill(const TempDir& tmp) {
    const RunSummary r = run(parse_run_config(rod_fill(100, 31)), tmp.sub("small-fill"));
    EXPECT_EQ(r.status, "completed");
    return load_state(tmp.sub("small-fill/final_state.ckpt"));
}

json read_json(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw std::runtime_error("cannot open " + path);
    return json::parse(in);
}

std::string slurp(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

// Everything in a directory tree: path -> (content, modification time).
std::map<std::string, std::pair<std::string, fs::file_time_type>> tree(const std::string& dir) {
    std::map<std::string, std::pair<std::string, fs::file_time_type>> out;
    for (const auto& e : fs::recursive_directory_iterator(dir))
        if (e.is_regular_file()) out[e.path().string()] = {slurp(e.path().string()), e.last_write_time()};
    return out;
}

template <class T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
    return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

#define EXPECT_SAME_BITS(a, b, field) \
    EXPECT_TRUE(same_bits((a).field, (b).field)) << #field " differs"

// The physical state: what the particles are doing, not how the neighbour lists are kept.
void expect_identical_physics(const SimState& a, const SimState& b) {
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
void expect_identical_states(const SimState& a, const SimState& b) {
    expect_identical_physics(a, b);
    EXPECT_EQ(a.rebuilds, b.rebuilds);
    EXPECT_EQ(a.capacity, b.capacity);
    EXPECT_SAME_BITS(a, b, omega);
    EXPECT_SAME_BITS(a, b, axis);
    EXPECT_SAME_BITS(a, b, count);
    EXPECT_SAME_BITS(a, b, partner);
    EXPECT_SAME_BITS(a, b, history);
}

bool same_exit(const ExitRecord& a, const ExitRecord& b) {
    return a.particle == b.particle && std::memcmp(&a.time, &b.time, sizeof a.time) == 0 &&
           std::memcmp(&a.mass, &b.mass, sizeof a.mass) == 0 &&
           std::memcmp(&a.velocity, &b.velocity, sizeof a.velocity) == 0;
}

// run.h5 of two runs: same exits, same time series (every column, every bit), same snapshots.
void expect_identical_run_files(const std::string& h5a, const std::string& h5b) {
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
void expect_same_result(const json& a, const json& b) {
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

Geometry measure_geometry(const SimState& s) {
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

MonteCarloPacking monte_carlo_packing(const SimState& s, int samples = 400000) {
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

double kinetic_energy_per_particle(const SimState& s) {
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

// ---------------------------------------------------------------------------------------------
// Settled fill

struct FillCase {
    const char* name;
    json config;
    double phi_lo, phi_hi;
};

void PrintTo(const FillCase& c, std::ostream* os) { *os << c.name; }

class SettledFill : public ::testing::TestWithParam<FillCase> {};

TEST_P(SettledFill, NoOverlapEveryParticleInsidePlausiblePacking) {
    const FillCase& fc = GetParam();
    TempDir tmp;
    const RunConfig cfg = parse_run_config(fc.config);
    const RunSummary sum = run(cfg, tmp.sub("fill"));
    ASSERT_EQ(sum.status, "completed") << sum.stop_reason;
    EXPECT_EQ(sum.stop_reason, "settled");

    const SimState s = load_state(tmp.sub("fill/final_state.ckpt"));
    ASSERT_EQ(s.size(), cfg.particles.count);
    const RunParams& rp = s.runs[0];
    const double d = 2.0 * rp.shape.radius;
    for (int i = 0; i < s.size(); ++i) ASSERT_TRUE(s.status[i] & kActive) << "particle " << i << " lost";

    const Geometry g = measure_geometry(s);
    const MonteCarloPacking mc = monte_carlo_packing(s);
    const double ke = kinetic_energy_per_particle(s);
    const double mgd = rp.shape.mass * 9.8 * d;
    std::printf("[%s] N = %d, settled at t = %.3f s: max pair overlap %.5f d, max wall overlap %.5f d, "
                "%d touching pairs, KE/particle %.2e m g d\n",
                fc.name, s.size(), sum.simulated_time, g.max_pair_overlap / d, g.max_wall_overlap / d,
                g.pairs_touching, ke / mgd);
    std::printf("[%s] packing fraction: Monte Carlo interior %.4f (region %.1f cm^3, bed height %.2f cm); "
                "engine measure_packing %.4f (column height %.2f cm)\n",
                fc.name, mc.fraction, mc.region_volume * 1e6, mc.bed_height * 100, sum.packing_fraction,
                sum.column_height * 100);

    EXPECT_LE(g.max_pair_overlap, 0.01 * d);
    EXPECT_LE(g.max_wall_overlap, 0.01 * d);
    EXPECT_EQ(g.outside, 0);
    EXPECT_GT(g.pairs_touching, s.size());  // a packing, not a gas: more contacts than particles
    EXPECT_LT(ke, 1e-4 * mgd * 1.0001);     // at rest by the settle criterion
    EXPECT_GT(mc.region_volume, 20 * rp.shape.volume);  // the region holds a fair sample
    EXPECT_GE(mc.fraction, fc.phi_lo);
    EXPECT_LE(mc.fraction, fc.phi_hi);
    EXPECT_GE(sum.packing_fraction, fc.phi_lo);
    EXPECT_LE(sum.packing_fraction, fc.phi_hi);

    // result.json says the same as the summary.
    const json r = read_json(tmp.sub("fill/result.json"));
    EXPECT_EQ(r["status"], "completed");
    EXPECT_EQ(r["packing_fraction"].get<double>(), sum.packing_fraction);
}

INSTANTIATE_TEST_SUITE_P(Shapes, SettledFill,
                         ::testing::Values(FillCase{"spheres", sphere_fill(), 0.52, 0.66},
                                           FillCase{"rods L/d=3.3", rod_fill(), 0.40, 0.62}),
                         [](const auto& info) { return std::string(info.index == 0 ? "Spheres" : "Rods33"); });

// ---------------------------------------------------------------------------------------------
// Determinism across thread counts

TEST(Determinism, FillAndDischargeSameBitsWithOneAndTwoThreads) {
    TempDir tmp;
    const json fill = rod_fill(100, 11);
    const RunConfig cfg = parse_run_config(fill);
    const RunSummary s1 = run(cfg, tmp.sub("t1"), 1);
    const RunSummary s2 = run(cfg, tmp.sub("t2"), 2);
    ASSERT_EQ(s1.status, "completed") << s1.stop_reason;
    EXPECT_EQ(s1.steps, s2.steps);
    expect_identical_states(load_state(tmp.sub("t1/final_state.ckpt")), load_state(tmp.sub("t2/final_state.ckpt")));
    expect_identical_run_files(tmp.sub("t1/run.h5"), tmp.sub("t2/run.h5"));
    expect_same_result(read_json(tmp.sub("t1/result.json")), read_json(tmp.sub("t2/result.json")));

    // A short discharge with a rotating bottom, started from the 1-thread fill.
    json dj = discharge_of(fill, tmp.sub("t1/final_state.ckpt"), 0.04, 1.0, 0.15);
    dj["time"]["snapshot_interval"] = 0.05;
    const RunConfig dc = parse_run_config(dj);
    const RunSummary d1 = run(dc, tmp.sub("d1"), 1);
    const RunSummary d2 = run(dc, tmp.sub("d2"), 2);
    EXPECT_GT(d1.exits, 0);
    EXPECT_EQ(d1.exits, d2.exits);
    expect_identical_states(load_state(tmp.sub("d1/final_state.ckpt")), load_state(tmp.sub("d2/final_state.ckpt")));
    expect_identical_run_files(tmp.sub("d1/run.h5"), tmp.sub("d2/run.h5"));
    expect_same_result(read_json(tmp.sub("d1/result.json")), read_json(tmp.sub("d2/result.json")));
}

// ---------------------------------------------------------------------------------------------
// Resume

// Runs `cfg` uninterrupted into `straight`, and into `halted` in three sessions: halted after
// `halt` steps (checkpoints every `every` steps), resumed and halted again, then -- as if the
// process had been killed after writing more of run.h5 than the newest checkpoint covers --
// the newest checkpoint is deleted and the run resumed to its end. Both must agree bit for bit.
void expect_resume_equals_straight(const RunConfig& cfg, const TempDir& tmp, std::int64_t halt,
                                   std::int64_t every, int threads, const std::string& backend = "cpu") {
    const std::string straight = tmp.sub("straight"), halted = tmp.sub("halted");
    const RunSummary ref = run(cfg, straight, threads, false, 0, 0, backend);
    ASSERT_GT(ref.steps, 2 * halt) << "the run ends before the second halt; choose a smaller halt";

    RunSummary s = run(cfg, halted, threads, false, halt, every, backend);
    EXPECT_EQ(s.status, "interrupted");
    EXPECT_EQ(s.steps, halt);
    EXPECT_FALSE(fs::exists(halted + "/result.json"));
    EXPECT_FALSE(fs::exists(halted + "/final_state.ckpt"));
    EXPECT_TRUE(fs::exists(halted + "/run.h5"));

    s = run(cfg, halted, threads, true, halt, every, backend);
    EXPECT_EQ(s.status, "interrupted");
    EXPECT_EQ(s.steps, 2 * halt);
    EXPECT_FALSE(fs::exists(halted + "/result.json"));

    // Kill simulation: drop the newest checkpoint (written at the halt).
    std::vector<fs::path> ckpts;
    for (const auto& e : fs::directory_iterator(halted + "/checkpoints"))
        if (e.path().extension() == ".ckpt") ckpts.push_back(e.path());
    std::sort(ckpts.begin(), ckpts.end());
    ASSERT_EQ(ckpts.size(), 2u) << "the driver keeps the two newest checkpoints";
    fs::remove(ckpts.back());
    SimState older;
    DriverProgress older_progress;
    std::string older_config;
    read_checkpoint(ckpts.front().string(), older, older_progress, older_config);
    EXPECT_LT(older.step, 2 * halt);
    {
        // run.h5 holds rows beyond what the remaining checkpoint covers: the resume must cut them.
        RunFileReader f(halted + "/run.h5");
        EXPECT_GT(static_cast<std::int64_t>(f.timeseries("time").size()),
                  older_progress.file_extent.timeseries_rows);
    }

    const RunSummary fin = run(cfg, halted, threads, true, 0, 0, backend);
    EXPECT_EQ(fin.status, ref.status);
    EXPECT_EQ(fin.stop_reason, ref.stop_reason);
    EXPECT_EQ(fin.steps, ref.steps);
    EXPECT_EQ(fin.exits, ref.exits);
    expect_identical_states(load_state(straight + "/final_state.ckpt"), load_state(halted + "/final_state.ckpt"));
    expect_identical_run_files(straight + "/run.h5", halted + "/run.h5");
    expect_same_result(read_json(straight + "/result.json"), read_json(halted + "/result.json"));
}

// On every backend: the GPU's resume must be exact too.
class Resume : public ::testing::TestWithParam<std::string> {};

TEST_P(Resume, FillHaltedTwiceAndResumedIsBitIdentical) {
    SILO_BACKEND_OR_SKIP(probe, GetParam());
    TempDir tmp;
    json fill = sphere_fill(100, 7);
    fill["time"]["snapshot_interval"] = 0.05;
    expect_resume_equals_straight(parse_run_config(fill), tmp, 10000, 3000, 1, GetParam());
}

TEST_P(Resume, RotatingDischargeHaltedTwiceAndResumedIsBitIdentical) {
    SILO_BACKEND_OR_SKIP(probe, GetParam());
    TempDir tmp;
    const json fill = rod_fill(100, 13);
    ASSERT_EQ(run(parse_run_config(fill), tmp.sub("fill")).status, "completed");
    json dj = discharge_of(fill, tmp.sub("fill/final_state.ckpt"), 0.04, 1.0, 0.25);
    dj["time"]["snapshot_interval"] = 0.05;
    TempDir runs;
    expect_resume_equals_straight(parse_run_config(dj), runs, 7000, 2000, 1, GetParam());
    RunFileReader f(runs.sub("halted/run.h5"));
    EXPECT_GT(f.exits().size(), 0u) << "the discharge should have let particles out";
}

INSTANTIATE_TEST_SUITE_P(Backends, Resume, ::testing::ValuesIn(silo::test::all_backends()), silo::test::backend_name);

// ---------------------------------------------------------------------------------------------
// Checkpoint format (the compact version itself: test_checkpoint.cpp)

// ---------------------------------------------------------------------------------------------
// The GPU's step, stepped on the host

// The GPU's contact pass computes only the wall slots that wall_slot_listed names at each list
// build (within reach + twice the skin) and sets the others to no contact once (drop_wall_slot),
// and its particle pass ends one step and begins the next in one call (finish_and_begin); the
// CPU backend computes every wall slot of every particle near a wall at every step, and runs
// begin_step and finish_step apart. This stepper runs the GPU's scheme in the GPU's order (one
// begin, then per step: rebuild if due, contacts, finish_and_begin; the last step's finish
// alone) with the shared step functions on the host, so that the scheme itself is checked on
// every machine: a slot left out that would have touched, or a fused step that is not the two
// halves, changes the bits.
//
// With Step::one_pass it runs the GPU's one-pass step instead (one_pass_step.hpp: every particle
// computes all of its contacts, the body state double-buffered, a history copy per reverse
// entry), in the order of its kernel: one begin, then per step the rebuild if due (the current
// buffer copied back first), one pass from one buffer into the other; the current buffer copied
// back at the end.
class HostGpuSchemeStepper {
public:
    enum class Step { two_pass, one_pass };

    explicit HostGpuSchemeStepper(const SimState& s, Step mode = Step::two_pass) : s_(s), mode_(mode) {
        d2_.assign(s_.size(), 0.0);
        max_overlap_.assign(s_.size(), 0.0);
        walls_.assign(s_.size());
        listed_.assign(static_cast<std::size_t>(s_.size()) * kWallSlots, 0);
        other_ = {s_.x, s_.axis, s_.v, s_.omega, s_.status};  // the GPU copies the state into both at upload
        size_scratch();
    }

    void advance(std::int64_t steps) {
        if (!s_.forces_valid) {
            if (s_.capacity == 0) {
                rebuild();
            } else {
                lists_changed();
            }
            forces(false);
            s_.forces_valid = true;
        } else {
            lists_changed();  // the GPU builds its work list at upload
        }
        if (steps == 0) return;
        const RunParams* runs = s_.runs.data();
        for (int i = 0; i < s_.size(); ++i) begin_step(pview(), runs, i, s_.dt, s_.step + 1);
        for (std::int64_t k = 0; k < steps; ++k) {
            const ParticleView p = pview();
            double worst = 0.0;
            for (int i = 0; i < s_.size(); ++i) worst = std::max(worst, p.displacement2[i]);
            if (worst > rebuild_limit2(s_.skin)) {
                copy_back();
                rebuild();
            }
            const bool last = k + 1 == steps;
            if (mode_ == Step::one_pass) {
                const ParticleView now = buffer_view(current_), next = buffer_view(1 - current_);
                const NeighborView nb = nview();
                for (int i = 0; i < s_.size(); ++i)
                    one_pass_step(now, next, nb, runs, listed_.data(), i, s_.dt, s_.step + 2, last);
                current_ = 1 - current_;
                ++s_.step;
                continue;
            }
            contacts();
            const NeighborView nb = nview();
            if (!last) {
                for (int i = 0; i < s_.size(); ++i) finish_and_begin(p, nb, runs, i, s_.dt, s_.step + 2);
            } else {
                for (int i = 0; i < s_.size(); ++i) finish_step(p, nb, runs, i, s_.dt, true);
            }
            ++s_.step;
        }
        copy_back();
    }

    const SimState& state() const { return s_; }
    std::int64_t listed_slot_steps = 0, dropped_slots = 0;

private:
    // The second buffer of the body state that neighbours read (one_pass_step.hpp).
    struct BodyBuffer {
        std::vector<Vec3> x, axis, v, omega;
        std::vector<std::uint8_t> status;
    };

    ParticleView pview() { return host_particle_view(s_, d2_.data(), max_overlap_.data(), walls_); }
    ParticleView buffer_view(int b) {
        ParticleView p = pview();
        if (b == 1) {
            p.x = other_.x.data();
            p.axis = other_.axis.data();
            p.v = other_.v.data();
            p.omega = other_.omega.data();
            p.status = other_.status.data();
        }
        return p;
    }
    NeighborView nview() {
        NeighborView nb = host_neighbor_view(s_, {force_.data(), point_.data(), overlap_.data(), &overflow_});
        nb.reverse_history = reverse_history_.data();
        return nb;
    }
    // The state back in the SimState's arrays, where the lists are built and the test reads it.
    void copy_back() {
        if (current_ == 0) return;
        const ParticleView from = buffer_view(1), to = buffer_view(0);
        for (int i = 0; i < s_.size(); ++i) copy_body(from, to, i);
        current_ = 0;
    }

    void size_scratch() {
        const std::size_t slots = s_.partner.size();
        force_.assign(slots, zero3());
        point_.assign(slots, zero3());
        overlap_.assign(slots, 0.0);
        reverse_history_.assign(slots, zero3());
    }

    // After every list build or upload: the wall slots listed, and the reverse entries' history.
    void lists_changed() {
        build_wall_list();
        if (mode_ != Step::one_pass) return;
        const NeighborView nb = nview();
        for (int j = 0; j < s_.size(); ++j) copy_reverse_history(nb, j);
    }

    void build_wall_list() {
        const ParticleView p = pview();
        for (int i = 0; i < s_.size(); ++i)
            for (int k = 0; k < kWallSlots; ++k) {
                const bool on = wall_slot_listed(p, s_.runs.data(), i, k, wall_list_margin(s_.skin));
                listed_[static_cast<std::size_t>(i) * kWallSlots + k] = on;
                if (!on) {
                    drop_wall_slot(p, i, k);
                    ++dropped_slots;
                }
            }
    }

    void rebuild() {
        lists_.rebuild(s_, pview(), 1, overflow_, [this] { return nview(); }, [](ListPhase) {});
        size_scratch();
        lists_changed();
    }

    void contacts() {
        const ParticleView p = pview();
        const NeighborView nb = nview();
        const RunParams* runs = s_.runs.data();
        for (int i = 0; i < s_.size(); ++i)
            for (int k = 0; k < nb.count[i]; ++k) pair_force_slot(p, nb, runs, i, k, s_.dt);
        for (int i = 0; i < s_.size(); ++i)
            for (int k = 0; k < kWallSlots; ++k)
                if (listed_[static_cast<std::size_t>(i) * kWallSlots + k]) {
                    wall_slot_force(p, runs, i, k, p.run[i], s_.dt);
                    ++listed_slot_steps;
                }
    }

    void forces(bool kick) {
        contacts();
        const NeighborView nb = nview();
        for (int i = 0; i < s_.size(); ++i) finish_step(pview(), nb, s_.runs.data(), i, s_.dt, kick);
    }

    SimState s_;
    Step mode_;
    HostListBuilder lists_;
    HostWallResults walls_;
    std::vector<double> d2_, max_overlap_, overlap_;
    std::vector<Vec3> force_, point_, reverse_history_;
    std::vector<std::uint8_t> listed_;
    BodyBuffer other_;
    int current_ = 0;  // which buffer holds the current body state (0: the SimState's)
    int overflow_ = 0;
};

TEST(GpuScheme, ListedWallSlotsAndFusedStepsGiveTheCpuBackendsBits) {
    TempDir tmp;
    const json fill = rod_fill(100, 11);
    ASSERT_EQ(run(parse_run_config(fill), tmp.sub("fill")).status, "completed");
    // A rotating discharge through a wide orifice, stopped early: rods on the turning bottom,
    // across the rim and falling through it, the state the two steppers start from.
    const json dj = discharge_of(fill, tmp.sub("fill/final_state.ckpt"), 0.04, 1.0, 0.1);
    ASSERT_EQ(run(parse_run_config(dj), tmp.sub("discharge")).status, "completed");
    const SimState start = load_state(tmp.sub("discharge/final_state.ckpt"));

    const std::int64_t steps = 30000;  // 0.3 s at dt = 1e-5
    std::unique_ptr<Backend> cpu = make_cpu_backend(1);
    cpu->upload(start);
    cpu->advance(steps);
    SimState every_slot;
    cpu->download(every_slot);
    HostGpuSchemeStepper listed(start);
    listed.advance(steps);

    int exits = 0;
    for (std::size_t i = 0; i < every_slot.exit_step.size(); ++i)
        exits += every_slot.exit_step[i] > start.step;
    std::printf("gpu scheme: %d exits and %lld rebuilds in %lld steps; %.2f listed wall slots per particle-step, "
                "%lld slots dropped at the builds\n",
                exits, static_cast<long long>(every_slot.rebuilds - start.rebuilds), static_cast<long long>(steps),
                static_cast<double>(listed.listed_slot_steps) / (static_cast<double>(steps) * start.size()),
                static_cast<long long>(listed.dropped_slots));
    EXPECT_GT(exits, 5);
    EXPECT_GT(every_slot.rebuilds - start.rebuilds, 10);
    expect_identical_states(every_slot, listed.state());

    // The one-pass step, in stretches of uneven lengths (odd and even: each ends in either buffer).
    HostGpuSchemeStepper one_pass(start, HostGpuSchemeStepper::Step::one_pass);
    one_pass.advance(7001);
    one_pass.advance(12000);
    one_pass.advance(steps - 19001);
    expect_identical_states(every_slot, one_pass.state());
}

// Two equal states make equal files: nothing of the writer's memory (a struct's padding) gets in.
TEST(Checkpoint, EqualStatesWriteEqualBytes) {
    TempDir tmp;
    const SimState s = load_state_of_a_small_fill(tmp);
    // The same progress built over memory of different contents, as a stack would leave it.
    alignas(DriverProgress) unsigned char dirty_bytes[sizeof(DriverProgress)], clean_bytes[sizeof(DriverProgress)];
    std::memset(dirty_bytes, 0xAB, sizeof(dirty_bytes));
    std::memset(clean_bytes, 0x00, sizeof(clean_bytes));
    DriverProgress* dirty = new (dirty_bytes) DriverProgress;
    DriverProgress* clean = new (clean_bytes) DriverProgress;
    for (DriverProgress* d : {dirty, clean}) {
        d->exits_logged = 7;
        d->fill_energy_risen = true;
        d->wall_seconds = 12.5;
    }
    write_checkpoint(tmp.sub("a.ckpt"), s, *dirty, "{}");
    write_checkpoint(tmp.sub("b.ckpt"), s, *clean, "{}");
    const auto bytes = [](const std::string& path) {
        std::ifstream in(path, std::ios::binary);
        return std::vector<char>((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    };
    EXPECT_EQ(bytes(tmp.sub("a.ckpt")), bytes(tmp.sub("b.ckpt")));
}

// ---------------------------------------------------------------------------------------------
// Batches: several runs in one process equal the same runs alone, also through a resume

// Different rotation rates and orifices in one batch: each run's state, exit log and run file
// equal the run alone (run files up to the rebuild counter, which is the batch's), also when
// the batch is halted and resumed from its checkpoints.
TEST(Batch, RunsOfABatchEqualTheRunsAloneAlsoWhenResumed) {
    TempDir tmp;
    // Rods and spheres together: different shapes, hence different skins.
    const json fill = rod_fill(100, 21);
    const json spheres = sphere_fill(100, 23);
    ASSERT_EQ(run(parse_run_config(fill), tmp.sub("fill")).status, "completed");
    ASSERT_EQ(run(parse_run_config(spheres), tmp.sub("spheres")).status, "completed");
    std::vector<RunConfig> configs;
    std::vector<std::string> alone, batched;
    const double rates[] = {0.0, 0.5, 1.28, 0.32};
    const double orifices[] = {0.04, 0.045, 0.04, 0.035};
    for (int k = 0; k < 4; ++k) {
        json dj = k < 3 ? discharge_of(fill, tmp.sub("fill/final_state.ckpt"), orifices[k], rates[k], 0.12)
                        : discharge_of(spheres, tmp.sub("spheres/final_state.ckpt"), orifices[k], rates[k], 0.12);
        dj["name"] = "d" + std::to_string(k);
        dj["time"]["snapshot_interval"] = 0.04;
        configs.push_back(parse_run_config(dj));
        alone.push_back(tmp.sub("alone" + std::to_string(k)));
        batched.push_back(tmp.sub("batched" + std::to_string(k)));
        ASSERT_NE(run(configs.back(), alone.back()).status, "failed");
    }
    auto cpu = make_cpu_backend(1);
    RunOptions opt;
    opt.halt_after_steps = 5000;
    opt.checkpoint_every_steps = 2000;
    for (const RunSummary& s : run_batch(configs, batched, *cpu, opt)) EXPECT_EQ(s.status, "interrupted");
    opt.resume = true;
    opt.halt_after_steps = 0;
    run_batch(configs, batched, *cpu, opt);
    for (int k = 0; k < 4; ++k) {
        SCOPED_TRACE("run " + std::to_string(k));
        // Lists and rebuild counts are the batch's (it rebuilds when any run needs it).
        expect_identical_physics(load_state(alone[k] + "/final_state.ckpt"), load_state(batched[k] + "/final_state.ckpt"));
        RunFileReader a(alone[k] + "/run.h5"), b(batched[k] + "/run.h5");
        EXPECT_EQ(a.exits().size(), b.exits().size());
        for (const char* column : {"time", "kinetic_translational", "kinetic_rotational", "exited", "pair_contacts"})
            EXPECT_EQ(a.timeseries(column), b.timeseries(column)) << column;
    }
}

// ---------------------------------------------------------------------------------------------
// CPU and GPU

// The same discharge from the same state on both backends: particle by particle for the first
// 3000 steps (the backends share the physics source and are built without contractions, so
// positions agree far inside 1e-9 m), then the flow rate over a long run within error bars.
TEST(CpuAndGpu, SameDischargeAgreesParticleByParticleAndInFlowRate) {
    SILO_BACKEND_OR_SKIP(gpu_probe, "cuda");
    TempDir tmp;
    json fill = sphere_fill(400, 11);
    fill["silo"]["diameter"] = 0.08;
    ASSERT_EQ(run(parse_run_config(fill), tmp.sub("fill")).status, "completed");
    const SimState settled = load_state(tmp.sub("fill/final_state.ckpt"));
    const json dj = discharge_of(fill, tmp.sub("fill/final_state.ckpt"), 0.04, 0.32, 1.5);
    const RunConfig cfg = parse_run_config(dj);
    {
        SimState start = make_discharge_start(cfg);
        auto cpu = make_cpu_backend(1);
        std::string why;
        auto gpu = make_cuda_backend(0, why);
        cpu->upload(start);
        gpu->upload(start);
        double worst = 0.0;
        for (int chunk = 0; chunk < 3; ++chunk) {
            cpu->advance(1000);
            gpu->advance(1000);
            SimState a, b;
            cpu->download(a);
            gpu->download(b);
            ASSERT_EQ(a.size(), b.size());
            for (int i = 0; i < a.size(); ++i) worst = std::max(worst, norm(a.x[i] - b.x[i]));
        }
        std::printf("CPU vs GPU, 3000 steps of %d spheres: largest position difference %.3g m\n", settled.size(), worst);
        EXPECT_LT(worst, 1e-9);
    }
    const RunSummary on_cpu = run(cfg, tmp.sub("cpu"));
    const RunSummary on_gpu = run(cfg, tmp.sub("gpu"), 1, false, 0, 0, "cuda");
    // Rates from the exit logs over the same window; Poisson errors.
    auto rate = [&](const std::string& dir, double& err) {
        RunFileReader f(dir + "/run.h5");
        const auto ex = f.exits();
        const double t0 = 0.3, t1 = 1.5;
        int n = 0;
        for (const ExitRecord& e : ex) n += e.time > t0 && e.time <= t1;
        err = std::sqrt(std::max(1, n)) / (t1 - t0);
        return n / (t1 - t0);
    };
    double ec = 0, eg = 0;
    const double qc = rate(tmp.sub("cpu"), ec), qg = rate(tmp.sub("gpu"), eg);
    std::printf("flow rate: CPU %.1f +- %.1f /s, GPU %.1f +- %.1f /s (%lld / %lld exits)\n", qc, ec, qg, eg,
                static_cast<long long>(on_cpu.exits), static_cast<long long>(on_gpu.exits));
    EXPECT_GT(qc, 20.0) << "the discharge should flow";
    EXPECT_LT(std::abs(qc - qg), 3.0 * std::hypot(ec, eg));
}

// ---------------------------------------------------------------------------------------------
// Discharge: the exit log

TEST(Discharge, ExitsAreLoggedOnceAtTheDownwardCrossingInTimeOrder) {
    TempDir tmp;
    const json fill = sphere_fill(100, 3);
    ASSERT_EQ(run(parse_run_config(fill), tmp.sub("fill")).status, "completed");
    const SimState start = load_state(tmp.sub("fill/final_state.ckpt"));
    const double d = 0.0099, orifice = 3.0 * d;
    const json dj = discharge_of(fill, tmp.sub("fill/final_state.ckpt"), orifice, 0.5, 1.0);
    const RunConfig cfg = parse_run_config(dj);
    const RunSummary sum = run(cfg, tmp.sub("discharge"));
    std::printf("discharge: status %s (%s), %lld exits in %.3f s\n", sum.status.c_str(), sum.stop_reason.c_str(),
                static_cast<long long>(sum.exits), sum.simulated_time);
    EXPECT_NE(sum.status, "failed") << sum.stop_reason;

    RunFileReader f(tmp.sub("discharge/run.h5"));
    const std::vector<ExitRecord> ex = f.exits();
    const SimState end = load_state(tmp.sub("discharge/final_state.ckpt"));
    const double mass = start.runs[0].shape.mass;
    const double dt = cfg.time.dt;
    ASSERT_GT(ex.size(), 10u) << "particles should flow through an orifice of 3 d";

    std::set<std::int64_t> seen;
    for (std::size_t k = 0; k < ex.size(); ++k) {
        const ExitRecord& e = ex[k];
        ASSERT_GE(e.particle, 0);
        ASSERT_LT(e.particle, end.size());
        EXPECT_TRUE(seen.insert(e.particle).second) << "particle " << e.particle << " exits twice";
        if (k > 0) EXPECT_GE(e.time, ex[k - 1].time) << "exit " << k << " out of time order";
        EXPECT_GT(e.time, 0.0);
        EXPECT_LE(e.time, sum.simulated_time + 0.5 * dt);
        EXPECT_EQ(e.mass, mass);
        EXPECT_LT(e.velocity.z, 0.0) << "exit " << k << ": a z = 0 crossing goes downwards";
        EXPECT_TRUE(std::isfinite(norm(e.velocity)));
        // The final state agrees: this particle is marked as exited, at that step, and is below
        // the bottom (or removed).
        const int i = static_cast<int>(e.particle);
        EXPECT_TRUE(end.status[i] & kExited);
        EXPECT_EQ(end.exit_step[i] * dt, e.time);
        EXPECT_EQ(0, std::memcmp(&end.exit_velocity[i], &e.velocity, sizeof(Vec3)));
        if (end.status[i] & kActive) EXPECT_LT(end.x[i].z, 0.0);
    }
    // No particle exited without being logged.
    int exited = 0;
    for (int i = 0; i < end.size(); ++i) {
        if (end.exit_step[i] >= 0) {
            ++exited;
            EXPECT_TRUE(seen.count(i)) << "particle " << i << " exited but is not in the log";
        } else {
            EXPECT_GE(end.x[i].z, 0.0) << "particle " << i << " is below the bottom without an exit";
        }
    }
    EXPECT_EQ(exited, static_cast<int>(ex.size()));

    const json r = read_json(tmp.sub("discharge/result.json"));
    EXPECT_EQ(r["exits"].get<std::int64_t>(), static_cast<std::int64_t>(ex.size()));
    EXPECT_EQ(r["remaining"].get<std::int64_t>(), cfg.particles.count - static_cast<std::int64_t>(ex.size()));
    EXPECT_EQ(sum.exits, static_cast<std::int64_t>(ex.size()));
    EXPECT_EQ(r["protocol"], "discharge");

    // The time series' exit count ends at the same number and never decreases.
    const auto t_exited = f.timeseries("exited");
    ASSERT_FALSE(t_exited.empty());
    EXPECT_EQ(t_exited.back(), static_cast<double>(ex.size()));
    EXPECT_TRUE(std::is_sorted(t_exited.begin(), t_exited.end()));
}

// ---------------------------------------------------------------------------------------------
// Failure isolation

TEST(Failure, SoftContactsOverlapTooMuchAndTheRunEndsFailed) {
    TempDir tmp;
    json j = sphere_fill(100, 3);
    // k_n = 20 m g / d instead of 2e5 m g / d: one particle's weight alone presses d / 20 into
    // a contact, so the falling gas overlaps by far more than max_overlap_ratio = 0.2 d. The
    // contact time grows with the softness, so dt stays valid.
    j["contact"] = {{"stiffness_factor", 20.0}};
    const RunConfig cfg = parse_run_config(j);
    RunSummary sum;
    ASSERT_NO_THROW(sum = run(cfg, tmp.sub("soft")));
    EXPECT_EQ(sum.status, "failed");
    EXPECT_NE(sum.stop_reason.find("max_overlap_ratio"), std::string::npos) << sum.stop_reason;
    EXPECT_LT(sum.simulated_time, cfg.time.max_time) << "the failure should stop the run early";
    const json r = read_json(tmp.sub("soft/result.json"));
    EXPECT_EQ(r["status"], "failed");
    EXPECT_EQ(r["stop_reason"], sum.stop_reason);
    EXPECT_FALSE(r["stop_reason"].get<std::string>().empty());
    EXPECT_TRUE(fs::exists(tmp.sub("soft/final_state.ckpt")));
    std::printf("soft contacts: failed at t = %.4f s: %s\n", sum.simulated_time, sum.stop_reason.c_str());
}

TEST(Failure, NonFiniteStateEndsFailedWithoutThrowing) {
    TempDir tmp;
    const json fill = sphere_fill(100, 3);
    ASSERT_EQ(run(parse_run_config(fill), tmp.sub("fill")).status, "completed");
    // A start state with one corrupted velocity (as a broken upstream step would leave it).
    SimState s;
    DriverProgress prog;
    std::string text;
    read_checkpoint(tmp.sub("fill/final_state.ckpt"), s, prog, text);
    s.v[42] = Vec3{std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0};
    write_checkpoint(tmp.sub("corrupt.ckpt"), s, prog, text);
    const RunConfig cfg = parse_run_config(discharge_of(fill, tmp.sub("corrupt.ckpt"), 0.03, 0.0, 0.2));
    RunSummary sum;
    ASSERT_NO_THROW(sum = run(cfg, tmp.sub("nan")));
    EXPECT_EQ(sum.status, "failed");
    EXPECT_NE(sum.stop_reason.find("non-finite"), std::string::npos) << sum.stop_reason;
    const json r = read_json(tmp.sub("nan/result.json"));
    EXPECT_EQ(r["status"], "failed");
    EXPECT_EQ(r["stop_reason"], sum.stop_reason);
    EXPECT_LE(sum.simulated_time, 2 * cfg.time.sample_interval) << "detected at the first check";
}

// ---------------------------------------------------------------------------------------------
// The run directory

TEST(RunDirectory, RefusesToOverwriteAFinishedRun) {
    TempDir tmp;
    const RunConfig cfg = parse_run_config(sphere_fill(60, 3));
    const std::string dir = tmp.sub("fill");
    ASSERT_EQ(run(cfg, dir).status, "completed");
    const auto before = tree(dir);
    ASSERT_TRUE(before.count(dir + "/result.json"));
    for (bool resume : {false, true}) {
        try {
            run(cfg, dir, 1, resume);
            ADD_FAILURE() << "running into a finished directory must throw (resume = " << resume << ")";
        } catch (const std::runtime_error& e) {
            const std::string msg = e.what();
            EXPECT_NE(msg.find(dir), std::string::npos) << msg;
            EXPECT_NE(msg.find("result.json"), std::string::npos) << msg;
            EXPECT_NE(msg.find("refusing"), std::string::npos) << msg;
        }
        EXPECT_EQ(tree(dir), before) << "the finished run's files must be untouched";
    }
}

TEST(RunDirectory, RefusesAnUnfinishedRunWithoutResume) {
    TempDir tmp;
    const RunConfig cfg = parse_run_config(sphere_fill(60, 3));
    const std::string dir = tmp.sub("fill");
    EXPECT_EQ(run(cfg, dir, 1, false, 2000, 1000).status, "interrupted");
    const auto before = tree(dir);
    try {
        run(cfg, dir);
        ADD_FAILURE() << "running into an unfinished directory without resume must throw";
    } catch (const std::runtime_error& e) {
        const std::string msg = e.what();
        EXPECT_NE(msg.find(dir), std::string::npos) << msg;
        EXPECT_NE(msg.find("--resume"), std::string::npos) << msg;
    }
    EXPECT_EQ(tree(dir), before) << "the unfinished run's files must be untouched";

    // Resuming with another config is refused as well.
    json other = sphere_fill(60, 4);
    try {
        run(parse_run_config(other), dir, 1, true);
        ADD_FAILURE() << "resuming with another config must throw";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("config"), std::string::npos) << e.what();
    }
    EXPECT_EQ(tree(dir), before);

    // And the right resume finishes it.
    EXPECT_EQ(run(cfg, dir, 1, true).status, "completed");
    EXPECT_TRUE(fs::exists(dir + "/result.json"));
}

}  // namespace
