// GPU benchmark and CPU/GPU cross-checks for the CUDA backend (issue 3). One invocation does
// everything a `device` call needs and prints one JSON object:
//   bench_gpu --out DIR [--n 10000] [--aspect 3.3] [--fill-state FILE] [--batch 32] [--steps 10000]
//             [--no-floor] [--batch-only]
// 1. floor: the cost of one step of the kernel sequence on a 2-particle system (launch floor);
// 2. a settled packing at paper parameters (a GPU fill, or --fill-state from an earlier one);
// 3. steps/s of one run, static silo and discharging (D = 60 mm, f = 0.32 Hz);
// 4. determinism (two GPU runs, same bits) and CPU agreement (positions after 2000 steps);
// 5. a batch of --batch copies: particle-steps/s, GPU memory per run, batch == alone.
#include <cuda_runtime.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "engine/core/backend.hpp"
#include "engine/core/batch.hpp"
#include "engine/core/config.hpp"
#include "engine/io/checkpoint.hpp"
#include "engine/run/run_driver.hpp"

using namespace silo;
using nlohmann::json;

namespace {

double seconds_of(const std::function<void()>& f) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::unique_ptr<Backend> gpu() { return make_backend("cuda", 0, 0); }

SimState advance_copy(const SimState& state, Backend& b, std::int64_t steps) {
    b.upload(state);
    b.advance(steps);
    SimState out;
    b.download(out);
    return out;
}

template <class T>
bool same_array(const std::vector<T>& u, const std::vector<T>& v) {
    return u.size() == v.size() && std::memcmp(u.data(), v.data(), u.size() * sizeof(T)) == 0;
}

// The particles' motion: positions, velocities, orientations, angular momenta.
bool same_motion(const SimState& a, const SimState& b) {
    return same_array(a.x, b.x) && same_array(a.v, b.v) && same_array(a.q, b.q) && same_array(a.L, b.L);
}

bool same_bits(const SimState& a, const SimState& b) { return same_motion(a, b) && same_array(a.history, b.history); }

double max_position_difference(const SimState& a, const SimState& b) {
    double m = 0.0;
    for (int i = 0; i < a.size(); ++i) m = std::max(m, norm(a.x[i] - b.x[i]));
    return m;
}

struct Options {
    std::string out = "bench-gpu-out", fill_state;
    int n = 10000, batch = 32;
    double aspect = 3.3;
    long long steps = 10000;
    bool no_floor = false, discharge_only = false, batch_only = false;
};

// 1. Floor: two particles far apart: the step is pure launch / graph overhead (us per step).
double floor_step_us() {
    RunConfig config;
    config.particles.count = 2;
    SimState state;
    state.runs = {make_run_params(config)};
    state.dt = 1e-6;
    state.skin = 1e-3;
    state.resize(2);
    state.x[0] = {0.0, 0.0, 0.5};
    state.x[1] = {0.05, 0.0, 0.5};
    state.runs[0].gravity = zero3();
    for (int i = 0; i < 2; ++i) state.axis[i] = body_axis(state.q[i]);
    auto b = gpu();
    b->upload(state);
    b->advance(1000);
    const double t = seconds_of([&] { b->advance(20000); });
    return 1e6 * t / 20000;
}

// 2. Settled packing: a GPU fill at paper parameters into OUT/fill; its final state's path.
std::string fill_on_gpu(const Options& opt, json& result) {
    RunConfig config;
    config.name = "bench-fill";
    config.particles.aspect_ratio = opt.aspect;
    config.particles.count = opt.n;
    config.time.max_time = 6.0;
    config.time.snapshot_interval = 0.0;
    auto b = gpu();
    RunOptions o;
    o.out_dir = opt.out + "/fill";
    o.backend_label = "cuda";
    RunSummary s;
    const double t = seconds_of([&] { s = run_protocol(config, *b, o); });
    result["fill"] = s.to_json();
    result["fill"]["wall_seconds_measured"] = t;
    return o.out_dir + "/final_state.ckpt";
}

// 3. One run of `state` for `steps` steps after 1000 of warm-up.
json time_single(const SimState& state, long long steps) {
    auto b = gpu();
    b->upload(state);
    b->advance(1000);
    const std::int64_t rebuilds_before = b->diagnostics().rebuilds;
    const double t = seconds_of([&] { b->advance(steps); });
    const Diagnostics diagnostics = b->diagnostics();
    return {{"steps_per_s", steps / t},
            {"particle_steps_per_s", steps * double(state.size()) / t},
            {"us_per_step", 1e6 * t / steps},
            {"rebuilds", diagnostics.rebuilds - rebuilds_before},
            {"contacts", diagnostics.pair_contacts},
            {"exited", diagnostics.exited}};
}

// 4. Determinism and CPU agreement over 2000 steps of the discharging state.
void check_agreement(const SimState& discharging, json& result) {
    auto b1 = gpu();
    auto b2 = gpu();
    const SimState g1 = advance_copy(discharging, *b1, 2000);
    const SimState g2 = advance_copy(discharging, *b2, 2000);
    result["gpu_deterministic"] = same_bits(g1, g2);
    auto cpu = make_cpu_backend(0);
    SimState c1;
    const double tc = seconds_of([&] { c1 = advance_copy(discharging, *cpu, 2000); });
    result["cpu_gpu_max_position_difference_m"] = max_position_difference(g1, c1);
    result["cpu_seconds_2000_steps"] = tc;
}

// 5. Batch of copies at the paper's rotation rates (a batch of equal runs would rebuild in step
// and could hide a dependence on the batch's rebuilds).
json time_batch(const SimState& discharging, int batch, long long steps) {
    std::vector<SimState> copies(batch, discharging);
    const double rates[] = {0.32, 0.0, 0.16, 1.28};
    for (int k = 0; k < batch; ++k) copies[k].runs[0].silo.bottom_omega = 2 * 3.14159265358979 * rates[k % 4];
    SimState bs = make_batch(copies);
    size_t free0 = 0, total = 0;
    cudaMemGetInfo(&free0, &total);
    auto b = gpu();
    b->upload(bs);
    b->advance(200);
    size_t free1 = 0;
    cudaMemGetInfo(&free1, &total);
    const long long bsteps = std::max(200LL, steps / 5);
    const double t = seconds_of([&] { b->advance(bsteps); });
    json result = {{"runs", batch},
                   {"particle_steps_per_s", bsteps * double(bs.size()) / t},
                   {"steps_per_s", bsteps / t},
                   {"gpu_mb_per_run", (double(free0) - double(free1)) / batch / 1e6}};
    SimState after;
    b->download(after);
    // Run 1 (bottom at rest) against the same run alone after 200 + bsteps steps (lists differ:
    // the batch rebuilds when any of its runs needs it).
    auto solo = gpu();
    const int k = std::min(1, batch - 1);
    const SimState alone = advance_copy(copies[k], *solo, 200 + bsteps);
    const SimState mine = extract_run(after, k);
    result["run1_equals_alone"] = same_motion(mine, alone);
    result["run1_max_position_difference_m"] = max_position_difference(mine, alone);
    return result;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"silo GPU benchmark"};
    Options opt;
    app.add_option("--out", opt.out);
    app.add_option("--n", opt.n);
    app.add_option("--aspect", opt.aspect);
    app.add_option("--fill-state", opt.fill_state);
    app.add_option("--batch", opt.batch);
    app.add_option("--steps", opt.steps);
    app.add_flag("--no-floor", opt.no_floor,
                 "Skip the 2-particle floor (profilers: the first kernels are then the 10k run's)");
    app.add_flag("--discharge-only", opt.discharge_only,
                 "Only the discharging run (profilers: its kernels, not the static packing's)");
    app.add_flag("--batch-only", opt.batch_only,
                 "Only the batch of copies (profilers: the first kernels are then the batch's)");
    CLI11_PARSE(app, argc, argv);
    json result;
    cudaDeviceProp prop{};
    cudaGetDeviceProperties(&prop, 0);
    result["device"] = prop.name;

    if (!opt.no_floor && !opt.batch_only && !opt.discharge_only) result["floor_step_us"] = floor_step_us();
    std::string fill_state = opt.fill_state;
    if (fill_state.empty() || !std::filesystem::exists(fill_state)) fill_state = fill_on_gpu(opt, result);
    SimState settled;
    DriverProgress dp;
    std::string cfg;
    read_checkpoint(fill_state, settled, dp, cfg);
    settled.step = 0;
    result["n"] = settled.size();

    SimState discharging = settled;
    discharging.runs[0].silo.orifice_radius = 0.03;
    discharging.runs[0].silo.bottom_omega = 2 * 3.14159265358979 * 0.32;
    discharging.forces_valid = false;
    if (!opt.batch_only) {
        if (!opt.discharge_only) result["single_static"] = time_single(settled, opt.steps);
        result["single_discharge"] = time_single(discharging, opt.steps);
    }
    if (opt.discharge_only) {
        std::cout << result.dump(2) << "\n";
        return 0;
    }
    if (!opt.batch_only) check_agreement(discharging, result);
    result["batch"] = time_batch(discharging, opt.batch, opt.steps);
    std::cout << result.dump(2) << std::endl;
    return 0;
}
