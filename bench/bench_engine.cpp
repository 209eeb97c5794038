// bench_engine: CPU speed of the engine in a settled packing at paper parameters (issue 2,
// "Speed"). Not a test: it prints numbers, as one JSON object on stdout (progress on stderr).
//
// How to run (Release build, the default of the project):
//   cmake --build build -j2 --target bench_engine
//   build/bench/bench_engine --state-dir bench/states > bench/results.json
//       spheres and L/d = 3.3 rods, N = 2000 each, in the paper's silo (D_c = 190 mm); the
//       settled packings are cached in bench/states/ (written on the first run, a few minutes
//       of CPU each; later runs start from them at once).
//   build/bench/bench_engine --shape rod --aspect 3.3 --n 2000 --state /tmp/rods.ckpt --steps 5000
//   build/bench/bench_engine --help
// Options: --shape sphere|rod|both, --aspect L/d, --n N, --steps timed steps, --warmup steps,
// --repeat (best of), --threads 1,2, --dt (timed runs; paper 1e-6), --settle-dt (the fill, up
// to a tenth of the contact time), --settle-threads, --state FILE (one shape) or
// --state-dir DIR (cache), --no-profile, --no-reference, --vectors best|baseline (the sphere
// contacts with AVX2 where the CPU has it, or the SSE baseline: the same bits, timed side by side),
// --order discharge|fill (the packing numbered as a discharge starts from it, by slab_order, or in
// the fill's order).
// The machine is shared: the JSON records the load average before and after, and each timing
// is the best of --repeat runs (the median is given too). With more runnable threads than
// cores, the spinning barrier between steps makes 2-thread numbers collapse; read them with the
// load in mind. particle_steps_per_cpu_second divides by the
// process CPU time instead of the wall time: the single-thread figure is then close to what an
// idle core gives.
//
// What it does, per shape:
//  1. a settled packing: the `fill` protocol (run_protocol) at paper parameters with N particles
//     in the paper silo, or the cached final state of an earlier fill;
//  2. `Backend::advance` of --steps steps of the closed silo (no orifice, bottom at rest) at
//     dt = 1e-6 for each thread count: particle-steps/s, per core, steps/s, neighbour rebuilds;
//     each repetition followed by the same steps of the reference stepper
//     (engine/cpu/reference_stepper.hpp: the shared kernels in one loop each, the backend's loops
//     before its one-pass step), so that the baseline is timed alternately in the same process
//     under the same load (speedup_over_reference), and the two final states compared bit for bit
//     (same_bits_as_reference);
//  3. a profile: the same steps run by calling the step kernels of engine/core/step_kernels.hpp
//     and engine/core/neighbor_kernels.hpp directly, in the reference stepper's loops,
//     with a clock around each phase (begin_step, the rebuild's binning / half lists / reverse
//     lists, contact_forces' pair slots and walls, finish_step). Its final state is compared bit
//     for bit with the backend's: the breakdown is of the same arithmetic, in the former loops.
// Targets (issue 2): spheres >= 1e7 particle-steps/s per core, L/d = 3.3 rods >= 2e6.
#include <omp.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "engine/core/backend.hpp"
#include "engine/core/config.hpp"
#include "engine/core/host_views.hpp"
#include "engine/core/neighbor_kernels.hpp"
#include "engine/core/step_kernels.hpp"
#include "engine/cpu/reference_stepper.hpp"
#include "engine/io/checkpoint.hpp"
#include "engine/lists/host_list_build.hpp"
#include "engine/protocols/initial_state.hpp"
#include "engine/protocols/particle_order.hpp"
#include "engine/run/run_driver.hpp"
#include "validation/state_compare.hpp"

namespace fs = std::filesystem;
using nlohmann::json;
using namespace silo;
using Clock = std::chrono::steady_clock;

namespace {

double seconds_since(Clock::time_point t0) {
    return std::chrono::duration<double>(Clock::now() - t0).count();
}

// CPU time of the whole process (all threads): on a shared machine the wall clock also counts
// the time other processes held the cores; the CPU time does not (but counts barrier spinning).
double process_cpu_seconds() {
    timespec ts{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

std::vector<double> loadavg() {
    std::ifstream in("/proc/loadavg");
    double a = -1, b = -1, c = -1;
    in >> a >> b >> c;
    return {a, b, c};
}

struct Options {
    std::string shape = "both";
    double aspect = 3.3;
    int n = 2000;
    long long steps = 2000;
    long long warmup = 200;
    int repeat = 3;
    std::vector<int> threads = {1, 2};
    double dt = 1e-6;
    double settle_dt = 1e-5;
    int settle_threads = 1;
    std::uint64_t seed = 1;
    std::string state;
    std::string state_dir;
    std::string order = "discharge";
    bool profile = true;
    bool reference = true;
    CpuVectors vectors = best_cpu_vectors();
};

// ---- 1. The settled packing

json fill_config_json(bool sphere, double aspect, int n, std::uint64_t seed, double dt) {
    json p = sphere ? json{{"shape", "sphere"}, {"count", n}}
                    : json{{"shape", "spherocylinder"}, {"aspect_ratio", aspect}, {"count", n}};
    return {{"name", sphere ? "bench-fill-spheres" : "bench-fill-rods"},
            {"protocol", "fill"},
            {"seed", seed},
            {"particles", p},
            {"silo", {{"diameter", 0.19}}},
            {"time", {{"dt", dt}, {"max_time", 20.0}, {"snapshot_interval", 0.0},
                      {"checkpoint_wall_interval", 1e9}}}};
}

struct Settled {
    SimState state;
    json info;
};

Settled settled_packing(bool sphere, const Options& options, const std::string& cache) {
    const RunConfig cfg =
        parse_run_config(fill_config_json(sphere, options.aspect, options.n, options.seed, options.settle_dt));
    const RunParams want = make_run_params(cfg);
    Settled out;
    if (!cache.empty() && fs::exists(cache)) {
        DriverProgress prog;
        std::string text;
        read_checkpoint(cache, out.state, prog, text);
        const ShapeProperties& have = out.state.runs.at(0).shape;
        if (out.state.size() != options.n || std::abs(have.radius - want.shape.radius) > 1e-12 ||
            std::abs(have.half_axis - want.shape.half_axis) > 1e-12 ||
            std::abs(out.state.runs[0].silo.silo_radius - want.silo.silo_radius) > 1e-12)
            throw std::runtime_error("state file '" + cache + "' holds another system (N = " +
                                     std::to_string(out.state.size()) +
                                     "); delete it or pass another --state");
        const PackingReport pr = measure_packing(out.state);
        out.info = {{"source", "cached"}, {"file", cache}, {"steps", out.state.step},
                    {"packing_fraction", pr.packing_fraction}, {"column_height", pr.column_height}};
        return out;
    }
    const fs::path tmp = fs::temp_directory_path() /
                         ("silo_bench_settle_" + std::to_string(::getpid()) + (sphere ? "_s" : "_r"));
    fs::remove_all(tmp);
    auto backend = make_cpu_backend(options.settle_threads);
    RunOptions opt;
    opt.out_dir = (tmp / "fill").string();
    opt.threads = options.settle_threads;
    auto last = Clock::now();
    opt.on_progress = [&](const Progress& progress) {
        if (seconds_since(last) < 10.0) return;
        last = Clock::now();
        std::fprintf(stderr, "  settling: t = %.3f s simulated, KE = %.3e J, %.0f s wall\n", progress.simulated_time,
                     progress.kinetic_energy, progress.wall_seconds);
    };
    std::fprintf(stderr, "settling %d %s in the paper silo (dt = %g s)...\n", options.n, sphere ? "spheres" : "rods",
                 options.settle_dt);
    const auto t0 = Clock::now();
    const RunSummary sum = run_protocol(cfg, *backend, opt);
    const double wall = seconds_since(t0);
    if (sum.status != "completed")
        throw std::runtime_error("the fill did not settle: " + sum.status + " (" + sum.stop_reason + ")");
    const fs::path final_state = tmp / "fill" / "final_state.ckpt";
    DriverProgress prog;
    std::string text;
    read_checkpoint(final_state.string(), out.state, prog, text);
    if (!cache.empty()) {
        const fs::path dst(cache);
        if (dst.has_parent_path()) fs::create_directories(dst.parent_path());
        const fs::path part = dst.string() + ".part";
        fs::copy_file(final_state, part, fs::copy_options::overwrite_existing);
        fs::rename(part, dst);
    }
    fs::remove_all(tmp);
    out.info = {{"source", "settled now"},
                {"file", cache},
                {"settle_dt", options.settle_dt},
                {"simulated_time", sum.simulated_time},
                {"wall_seconds", wall},
                {"particle_steps_per_second", sum.particle_steps_per_second},
                {"packing_fraction", sum.packing_fraction},
                {"column_height", sum.column_height}};
    return out;
}

// The same state to the bit: motion, forces, contact histories, statuses, lists and counters.
bool same_state(const SimState& a, const SimState& b) { return validation::compare_states(a, b, true).values == 0; }

// ---- 2. Backend::advance, alternating with the reference stepper (engine/cpu/reference_stepper.hpp:
// the shared kernels in one loop each, the backend's loops before its one-pass step; the baseline
// of docs/decisions/cpu-backend-speed.md)

struct Timing {
    double best = 0.0, median = 0.0, cpu_best = 0.0;
    double reference_best = 0.0, reference_median = 0.0;
    std::int64_t rebuilds = 0;
    SimState end, reference_end;
};

double median_of(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

Timing time_backend(const SimState& start, int threads, const Options& options) {
    std::vector<double> walls, cpus, reference_walls;
    Timing timing;
    for (int r = 0; r < options.repeat; ++r) {
        auto backend = make_cpu_backend(threads, options.vectors);
        backend->upload(start);
        backend->advance(options.warmup);
        const std::int64_t r0 = backend->diagnostics().rebuilds;
        auto t0 = Clock::now();
        const double c0 = process_cpu_seconds();
        backend->advance(options.steps);
        walls.push_back(seconds_since(t0));
        cpus.push_back(process_cpu_seconds() - c0);
        timing.rebuilds = backend->diagnostics().rebuilds - r0;
        if (r == 0) backend->download(timing.end);
        if (!options.reference) continue;
        ReferenceStepper ref(start, threads);
        ref.advance(options.warmup);
        t0 = Clock::now();
        ref.advance(options.steps);
        reference_walls.push_back(seconds_since(t0));
        if (r == 0) timing.reference_end = ref.state();
    }
    timing.best = *std::min_element(walls.begin(), walls.end());
    timing.median = median_of(walls);
    timing.cpu_best = *std::min_element(cpus.begin(), cpus.end());
    if (!reference_walls.empty()) {
        timing.reference_best = *std::min_element(reference_walls.begin(), reference_walls.end());
        timing.reference_median = median_of(reference_walls);
    }
    return timing;
}

// ---- 3. The profile: the reference stepper's loops (engine/cpu/reference_stepper.hpp), kernel by
// kernel, with a clock around each phase.

double mean_list_length(const SimState& state) {
    double c = 0;
    for (int v : state.count) c += v;
    return c / std::max(1, state.size());
}

json profile(const SimState& start, int threads, const Options& options, const SimState& backend_end) {
    // Warm up exactly as the timed backend run did, then time the same steps.
    ReferenceStepper ps(start, threads);
    ReferencePhaseTimes warm;
    ps.advance(options.warmup, &warm);
    ReferencePhaseTimes t;
    const auto t0 = Clock::now();
    ps.advance(options.steps, &t);
    const double wall = seconds_since(t0);
    const SimState& state = ps.state();
    const bool same = same_state(state, backend_end);
    const double ps_count = static_cast<double>(options.steps) * start.size();
    auto phase = [&](double sec) {
        return json{{"seconds", sec}, {"fraction", sec / wall}, {"ns_per_particle_step", 1e9 * sec / ps_count}};
    };
    return {{"threads", threads},
            {"wall_seconds", wall},
            {"particle_steps_per_second", ps_count / wall},
            {"matches_backend_bit_for_bit", same},
            {"rebuilds", t.rebuilds},
            {"mean_half_list_length", mean_list_length(state)},
            {"touching_pairs_per_particle", static_cast<double>(ps.touching_pairs()) / start.size()},
            {"phases",
             {{"begin_step (kick, drift, exits, displacement check)", phase(t.begin_step)},
              {"rebuild: binning (serial)", phase(t.rebuild_bin)},
              {"rebuild: half lists + history carry-over", phase(t.rebuild_half)},
              {"rebuild: reverse lists", phase(t.rebuild_reverse)},
              {"rebuild: allocation", phase(t.rebuild_other)},
              {"contact_forces: pair slots (segment distance, contact law)", phase(t.pair_forces)},
              {"contact_forces: walls", phase(t.wall_forces)},
              {"finish_step (gather, gravity, kick)", phase(t.finish_step)},
              {"outside the phases (loop, clocks)", phase(std::max(0.0, wall - t.total()))}}}};
}

// Where the settled packing of this shape is kept between runs (--state, or a name in --state-dir).
std::string state_cache_path(bool sphere, const Options& options) {
    std::string cache = options.state;
    if (cache.empty() && !options.state_dir.empty()) {
        char name[128];
        if (sphere)
            std::snprintf(name, sizeof name, "spheres_n%d_seed%llu.ckpt", options.n,
                          static_cast<unsigned long long>(options.seed));
        else
            std::snprintf(name, sizeof name, "rods%g_n%d_seed%llu.ckpt", options.aspect, options.n,
                          static_cast<unsigned long long>(options.seed));
        cache = (fs::path(options.state_dir) / name).string();
    }
    return cache;
}

// One thread count's timing as JSON, and its line on stderr.
json timing_json(const Timing& timing, int threads, const SimState& start, const Options& options, double target) {
    const double pss = static_cast<double>(options.steps) * start.size() / timing.best;
    json j = {
        {"threads", threads},
        {"steps", options.steps},
        {"wall_seconds_best", timing.best},
        {"wall_seconds_median", timing.median},
        {"steps_per_second", options.steps / timing.best},
        {"particle_steps_per_second", pss},
        {"particle_steps_per_second_per_core", pss / threads},
        {"particle_steps_per_second_per_core_median",
         static_cast<double>(options.steps) * start.size() / timing.median / threads},
        {"cpu_seconds_best", timing.cpu_best},
        {"particle_steps_per_cpu_second", static_cast<double>(options.steps) * start.size() / timing.cpu_best},
        {"neighbor_rebuilds", timing.rebuilds},
        {"reference_particle_steps_per_second_per_core",
         timing.reference_best > 0 ? static_cast<double>(options.steps) * start.size() / timing.reference_best / threads
                                   : -1.0},
        {"reference_particle_steps_per_second_per_core_median",
         timing.reference_median > 0
             ? static_cast<double>(options.steps) * start.size() / timing.reference_median / threads
             : -1.0},
        {"speedup_over_reference", timing.reference_best > 0 ? timing.reference_best / timing.best : -1.0},
        {"same_bits_as_reference",
         options.reference ? json(same_state(timing.end, timing.reference_end)) : json(nullptr)},
        {"steps_per_rebuild", timing.rebuilds > 0 ? static_cast<double>(options.steps) / timing.rebuilds : -1.0},
        {"meets_target_per_core", pss / threads >= target}};
    std::fprintf(stderr, "  %.3e particle-steps/s (%.3e per core), %lld rebuilds; reference %.3e per core\n", pss,
                 pss / threads, static_cast<long long>(timing.rebuilds),
                 timing.reference_best > 0
                     ? static_cast<double>(options.steps) * start.size() / timing.reference_best / threads
                     : -1.0);
    return j;
}

double best_per_core(const json& timings) {
    double b = 0;
    for (const auto& t : timings) b = std::max(b, t["particle_steps_per_second_per_core"].get<double>());
    return b;
}

json bench_shape(bool sphere, const Options& options) {
    Settled st = settled_packing(sphere, options, state_cache_path(sphere, options));
    SimState start = st.state;
    start.dt = options.dt;  // the timed runs use the paper's step
    // A discharge numbers its fill's state by slab_order (make_discharge_start); --order fill times
    // the fill's own order (the particles as they were stacked in the gas).
    if (options.order == "discharge") renumber_particles(start, slab_order(start));
    const RunParams& params = start.runs[0];
    const double target = sphere ? 1e7 : 2e6;

    json timings = json::array();
    double per_core_1 = 0, total_1 = 0, total_2 = 0;
    std::vector<SimState> ends;
    for (int th : options.threads) {
        std::fprintf(stderr, "timing %s, %d thread(s): %lld steps (best of %d)...\n", sphere ? "spheres" : "rods", th,
                     options.steps, options.repeat);
        const Timing timing = time_backend(start, th, options);
        const double pss = static_cast<double>(options.steps) * start.size() / timing.best;
        if (th == 1) per_core_1 = pss, total_1 = pss;
        if (th == 2) total_2 = pss;
        timings.push_back(timing_json(timing, th, start, options, target));
        ends.push_back(timing.end);
    }
    // Same bits for every thread count (a by-product worth checking here too).
    bool same_threads = true;
    for (std::size_t k = 1; k < ends.size(); ++k)
        same_threads = same_threads && same_state(ends[k], ends[0]);

    json profiles = json::array();
    if (options.profile)
        for (std::size_t k = 0; k < options.threads.size(); ++k) {
            std::fprintf(stderr, "profiling %s, %d thread(s)...\n", sphere ? "spheres" : "rods", options.threads[k]);
            profiles.push_back(profile(start, options.threads[k], options, ends[k]));
        }

    return {{"shape", sphere ? "sphere" : "spherocylinder"},
            {"aspect_ratio", sphere ? 1.0 : options.aspect},
            {"n", start.size()},
            {"sphero_diameter", 2 * params.shape.radius},
            {"length", 2 * (params.shape.radius + params.shape.half_axis)},
            {"silo_diameter", 2 * params.silo.silo_radius},
            {"dt", start.dt},
            {"skin", start.skin},
            {"particle_order", options.order},
            {"settled_packing", st.info},
            {"timings", timings},
            {"same_bits_all_thread_counts", same_threads},
            {"scaling_1_to_2", total_1 > 0 && total_2 > 0 ? total_2 / total_1 : -1.0},
            {"target_particle_steps_per_second_per_core", target},
            {"best_per_core", best_per_core(timings)},
            {"single_thread_per_core", per_core_1},
            {"profiles", profiles}};
}

}  // namespace

int main(int argc, char** argv) {
    Options options;
    CLI::App app{"bench_engine: CPU speed of the silo engine in a settled packing at paper parameters"};
    app.add_option("--shape", options.shape, "sphere, rod or both")->check(CLI::IsMember({"sphere", "rod", "both"}));
    app.add_option("--aspect", options.aspect, "L/d of the rods");
    app.add_option("--n", options.n, "particles")->check(CLI::PositiveNumber);
    app.add_option("--steps", options.steps, "timed steps")->check(CLI::PositiveNumber);
    app.add_option("--warmup", options.warmup, "untimed steps first")->check(CLI::NonNegativeNumber);
    app.add_option("--repeat", options.repeat, "timed repetitions (best and median reported)")
        ->check(CLI::PositiveNumber);
    app.add_option("--threads", options.threads, "thread counts")->delimiter(',');
    app.add_option("--dt", options.dt, "time step of the timed runs (s)");
    app.add_option("--settle-dt", options.settle_dt, "time step of the fill that makes the packing (s)");
    app.add_option("--settle-threads", options.settle_threads,
                   "threads of the fill (0 = all; 1 is faster on a loaded machine)")
        ->check(CLI::NonNegativeNumber);
    app.add_option("--seed", options.seed, "seed of the fill");
    app.add_option("--state", options.state, "settled state file of one shape: read if present, written if not");
    app.add_option("--state-dir", options.state_dir, "directory caching the settled states");
    app.add_flag("--no-profile{false}", options.profile, "skip the phase breakdown");
    app.add_flag("--no-reference{false}", options.reference,
                 "skip the reference stepper timed alternately with the backend (the shared kernels in the "
                 "backend's former loops)");
    app.add_option("--order", options.order,
                   "the particles' order in the timed runs: discharge (as a discharge numbers them: slab_order) or "
                   "fill (the fill's)")
        ->check(CLI::IsMember({"discharge", "fill"}));
    std::string vectors = "best";
    app.add_option("--vectors", vectors,
                   "the sphere contacts' instructions: best (AVX2 where the CPU has it) or baseline (SSE)")
        ->check(CLI::IsMember({"best", "baseline"}));
    CLI11_PARSE(app, argc, argv);
    if (vectors == "baseline") options.vectors = CpuVectors::kBaseline;
    if (!options.state.empty() && options.shape == "both") {
        std::cerr << "bench_engine: --state holds one shape; pass --shape sphere|rod, or --state-dir\n";
        return 2;
    }
    try {
        json out;
        out["machine"] = {{"hardware_threads", std::thread::hardware_concurrency()},
                          {"omp_max_threads", omp_get_max_threads()},
                          {"loadavg_at_start", loadavg()}};
        out["options"] = {{"n", options.n},
                          {"steps", options.steps},
                          {"warmup", options.warmup},
                          {"repeat", options.repeat},
                          {"settle_threads", options.settle_threads},
                          {"threads", options.threads},
                          {"dt", options.dt},
                          {"settle_dt", options.settle_dt},
                          {"cpu_vectors", cpu_vectors_name(options.vectors)}};
        json cases = json::array();
        if (options.shape != "rod") cases.push_back(bench_shape(true, options));
        if (options.shape != "sphere") cases.push_back(bench_shape(false, options));
        out["cases"] = cases;
        out["machine"]["loadavg_at_end"] = loadavg();
        json summary = json::array();
        for (const auto& c : cases) {
            json s = {{"shape", c["shape"]}, {"aspect_ratio", c["aspect_ratio"]}, {"n", c["n"]},
                      {"target_per_core", c["target_particle_steps_per_second_per_core"]},
                      {"scaling_1_to_2", c["scaling_1_to_2"]}};
            for (const auto& t : c["timings"]) {
                const std::string k = std::to_string(t["threads"].get<int>()) + "_threads";
                s[k] = {{"particle_steps_per_second", t["particle_steps_per_second"]},
                        {"per_core", t["particle_steps_per_second_per_core"]},
                        {"steps_per_second", t["steps_per_second"]},
                        {"per_cpu_second", t["particle_steps_per_cpu_second"]},
                        {"reference_per_core", t["reference_particle_steps_per_second_per_core"]},
                        {"speedup_over_reference", t["speedup_over_reference"]},
                        {"same_bits_as_reference", t["same_bits_as_reference"]},
                        {"rebuilds", t["neighbor_rebuilds"]},
                        {"meets_target", t["meets_target_per_core"]}};
            }
            summary.push_back(s);
        }
        out["summary"] = summary;
        std::cout << out.dump(2) << std::endl;
    } catch (const std::exception& e) {
        std::cerr << "bench_engine: " << e.what() << "\n";
        return 1;
    }
    return 0;
}
