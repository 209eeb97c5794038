// Run-level behaviour of the engine with small systems (a few seconds of CPU each), every check
// against an expectation computed here, independently of the engine's own Diagnostics:
//  - a settled fill has no overlap above 1 % of d, every particle inside the silo, and a
//    packing fraction in the range of random packings;
//  - the same run with 1 and 2 threads gives the same bits (final state and run.h5);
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
#include "engine/core/step_kernels.hpp"
#include "engine/io/checkpoint.hpp"
#include "engine/io/run_file.hpp"
#include "engine/lists/host_list_build.hpp"
#include "engine/physics/segment_geometry.hpp"
#include "engine/protocols/initial_state.hpp"
#include "engine/run/run_driver.hpp"
#include "tests/engine/backend_param.hpp"

#include "tests/common/temp_dir.hpp"

namespace fs = std::filesystem;
using nlohmann::json;
using namespace silo;

#include "tests/engine/run_test_helpers.hpp"

namespace {

using namespace silo::run_test;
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

// Bounds: random loose to random close packing of frictional spheres (about 0.55 to 0.64), widened
// for a sample of 100 spheres: the interior region holds about 45 sphere volumes, so one sphere
// more or less in it moves its fraction by 0.02.
INSTANTIATE_TEST_SUITE_P(Shapes, SettledFill,
                         ::testing::Values(FillCase{"spheres", sphere_fill(), 0.50, 0.66},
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
    // A start state with one velocity that no step can carry, 1e308 m/s along x and y (as a
    // broken upstream step would leave it): finite, so its checkpoint loads, and its sums are not.
    // A NaN in the state itself is refused at load, naming the file (test_checkpoint_hostile.cpp).
    SimState s;
    DriverProgress prog;
    std::string text;
    read_checkpoint(tmp.sub("fill/final_state.ckpt"), s, prog, text);
    s.v[42] = Vec3{std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0};
    write_checkpoint(tmp.sub("nan.ckpt"), s, prog, text);
    try {
        run(parse_run_config(discharge_of(fill, tmp.sub("nan.ckpt"), 0.03, 0.0, 0.2)), tmp.sub("refused"));
        ADD_FAILURE() << "a start state holding a NaN was run";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("nan.ckpt' holds a non-finite velocity of particle 42"), std::string::npos)
            << e.what();
    }
    s.v[42] = Vec3{1e308, 1e308, 0.0};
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
