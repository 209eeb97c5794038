// `silo simulate CONFIG.json --out DIR`: one fill or discharge run.
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>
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

// SIGTERM / SIGINT: finish the current chunk, checkpoint, end "interrupted" (exit code 3), so that
// a Slurm time limit, a stopped campaign runner or Ctrl-C loses no simulated time.
std::atomic<bool> g_stop_request{false};
void on_stop_signal(int) { g_stop_request.store(true); }

void install_stop_handlers() {
    struct sigaction action {};
    action.sa_handler = on_stop_signal;
    sigemptyset(&action.sa_mask);
    sigaction(SIGTERM, &action, nullptr);
    sigaction(SIGINT, &action, nullptr);
}

struct SimulateArgs {
    std::vector<std::string> configs;
    std::string batch_file;
    std::string out;
    int threads = 0;
    std::string backend = "cpu";
    int device = 0;
    bool resume = false;
    bool quiet = false;
    long long checkpoint_every_steps = 0;
    long long halt_after_steps = 0;
};

// The runs to do: CONFIG... with --out DIR (one config: DIR is the run directory; several:
// DIR/<name>), or --batch FILE listing {"config": path, "out": dir} objects.
bool collect_runs(const SimulateArgs& a, std::vector<RunConfig>& configs, std::vector<std::string>& dirs) {
    std::vector<std::pair<std::string, std::string>> runs;
    if (!a.batch_file.empty()) {
        std::ifstream in(a.batch_file);
        nlohmann::json j;
        try {
            in >> j;
        } catch (const std::exception& e) {
            std::cerr << "silo: batch file '" << a.batch_file << "' is not valid JSON: " << e.what() << "\n";
            return false;
        }
        if (!j.is_array()) {
            std::cerr << "silo: batch file '" << a.batch_file << "' must be an array of {\"config\", \"out\"}\n";
            return false;
        }
        const auto base = std::filesystem::path(a.batch_file).parent_path();
        for (std::size_t k = 0; k < j.size(); ++k) {
            if (!j[k].is_object() || !j[k].contains("config") || !j[k].contains("out") ||
                !j[k]["config"].is_string() || !j[k]["out"].is_string()) {
                std::cerr << "silo: batch file '" << a.batch_file << "' entry [" << k
                          << "] must be {\"config\": path, \"out\": dir}\n";
                return false;
            }
            // Relative to the batch file, handed on relative to the working directory: a run
            // resolves its own paths (discharge.initial_state) to the same text in a batch as
            // alone, so its checkpoints resume either way.
            auto rel = [&](const std::string& p) {
                return std::filesystem::path(p).is_relative() ? std::filesystem::proximate(base / p).string() : p;
            };
            runs.push_back({rel(j[k]["config"]), rel(j[k]["out"])});
        }
    } else {
        for (const std::string& c : a.configs) runs.push_back({c, ""});
    }
    if (runs.empty()) {
        std::cerr << "silo: give a CONFIG.json or --batch FILE\n";
        return false;
    }
    for (auto& [path, dir] : runs) {
        try {
            configs.push_back(load_run_config(path));
        } catch (const ConfigError& e) {
            std::cerr << "silo: " << path << ": " << e.what() << "\n";
            return false;
        }
        if (dir.empty()) dir = runs.size() == 1 ? a.out : (std::filesystem::path(a.out) / configs.back().name).string();
        if (dir.empty()) {
            std::cerr << "silo: --out is required\n";
            return false;
        }
        if (std::find(dirs.begin(), dirs.end(), dir) != dirs.end()) {
            std::cerr << "silo: two runs would share the directory '" << dir << "' (give the configs distinct names)\n";
            return false;
        }
        dirs.push_back(dir);
    }
    return true;
}

int run_simulate(const SimulateArgs& a) {
    std::vector<RunConfig> configs;
    std::vector<std::string> dirs;
    if (!collect_runs(a, configs, dirs)) return 2;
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
    opt.out_dir = dirs[0];
    opt.resume = a.resume;
    opt.threads = a.threads;
    opt.backend_label = backend->name();
    opt.checkpoint_every_steps = a.checkpoint_every_steps;
    opt.halt_after_steps = a.halt_after_steps;
    opt.stop_request = &g_stop_request;
    install_stop_handlers();
    std::vector<std::unique_ptr<ProgressLine>> lines;
    for (const RunConfig& c : configs) lines.push_back(std::make_unique<ProgressLine>(c.name, !a.quiet));
    opt.on_progress = [&](const Progress& p) { lines[p.run_index]->update(p); };
    std::vector<RunSummary> summaries;
    try {
        summaries = configs.size() == 1 ? std::vector<RunSummary>{run_protocol(configs[0], *backend, opt)}
                                        : run_batch(configs, dirs, *backend, opt);
    } catch (const ConfigError& e) {
        std::cerr << "silo: " << e.what() << "\n";
        return 2;
    } catch (const std::exception& e) {
        std::cerr << "silo: " << e.what() << "\n";
        return 2;
    }
    for (auto& l : lines) l->done();
    bool failed = false;
    for (const RunSummary& s : summaries) {
        std::cout << s.to_json().dump() << "\n";
        failed = failed || s.status == "failed";
    }
    if (failed) return 1;
    return g_stop_request.load() ? 3 : 0;
}

}  // namespace

int exit_code() { return g_exit_code; }
void set_exit_code(int code) { g_exit_code = code; }

void register_simulate(CLI::App& app) {
    auto args = std::make_shared<SimulateArgs>();
    CLI::App* sub = app.add_subcommand("simulate", "Run one fill or discharge from a config file");
    sub->add_option("config", args->configs, "Run config(s) (JSON); several run together as one batch")
        ->check(CLI::ExistingFile);
    sub->add_option("--out", args->out, "Run directory (several configs: DIR/<name>)");
    sub->add_option("--batch", args->batch_file, "JSON list of {\"config\", \"out\"}: one batched ensemble")
        ->check(CLI::ExistingFile);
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
