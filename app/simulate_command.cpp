// `silo simulate CONFIG.json --out DIR`: one fill or discharge run.
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>

#include "app/commands.hpp"
#include "app/progress_line.hpp"
#include "engine/core/backend.hpp"
#include "engine/core/config.hpp"
#include "engine/run/run_driver.hpp"

namespace silo::cli {
namespace {

int g_exit_code = 0;

struct SimulateArgs {
    std::string config;
    std::string out;
    int threads = 0;
    std::string backend = "cpu";
    int device = 0;
    bool resume = false;
    bool quiet = false;
    long long checkpoint_every_steps = 0;
    long long halt_after_steps = 0;
};

int run_simulate(const SimulateArgs& a) {
    RunConfig cfg;
    try {
        cfg = load_run_config(a.config);
    } catch (const ConfigError& e) {
        std::cerr << "silo: " << e.what() << "\n";
        return 2;
    }
    std::unique_ptr<Backend> backend;
    if (a.backend == "cpu") {
        backend = make_cpu_backend(a.threads);
    } else {
        std::string why;
        backend = make_cuda_backend(a.device, why);
        if (!backend) {
            std::cerr << "silo: --backend cuda is not available: " << why << "\n";
            return 2;
        }
    }
    RunOptions opt;
    opt.out_dir = a.out;
    opt.resume = a.resume;
    opt.threads = a.threads;
    opt.backend_label = backend->name();
    opt.checkpoint_every_steps = a.checkpoint_every_steps;
    opt.halt_after_steps = a.halt_after_steps;
    ProgressLine line(cfg.name, !a.quiet);
    opt.on_progress = [&](const Progress& p) { line.update(p); };
    RunSummary s;
    try {
        s = run_protocol(cfg, *backend, opt);
    } catch (const ConfigError& e) {
        std::cerr << "silo: " << e.what() << "\n";
        return 2;
    } catch (const std::exception& e) {
        std::cerr << "silo: " << e.what() << "\n";
        return 2;
    }
    line.done();
    std::cout << s.to_json().dump() << "\n";
    return s.status == "failed" ? 1 : 0;
}

}  // namespace

int exit_code() { return g_exit_code; }
void set_exit_code(int code) { g_exit_code = code; }

void register_simulate(CLI::App& app) {
    auto args = std::make_shared<SimulateArgs>();
    CLI::App* sub = app.add_subcommand("simulate", "Run one fill or discharge from a config file");
    sub->add_option("config", args->config, "Run config (JSON)")->required()->check(CLI::ExistingFile);
    sub->add_option("--out", args->out, "Run directory to create (or resume)")->required();
    sub->add_option("--threads", args->threads, "OpenMP threads (cpu backend; 0 = all)")->check(CLI::NonNegativeNumber);
    sub->add_option("--backend", args->backend, "cpu or cuda")->check(CLI::IsMember({"cpu", "cuda"}));
    sub->add_option("--device", args->device, "CUDA device index")->check(CLI::NonNegativeNumber);
    sub->add_flag("--resume", args->resume, "Continue from the newest checkpoint in --out");
    sub->add_flag("--quiet", args->quiet, "No progress line");
    sub->add_option("--checkpoint-every-steps", args->checkpoint_every_steps,
                    "Also checkpoint every N steps (testing resume)")->group("");
    sub->add_option("--halt-after-steps", args->halt_after_steps,
                    "Stop after N steps as if interrupted (testing resume)")->group("");
    sub->callback([args] { set_exit_code(run_simulate(*args)); });
}

}  // namespace silo::cli
