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
#include <optional>

#include "app/commands.hpp"
#include "app/progress_line.hpp"
#include "campaign/batch_joins.hpp"
#include "engine/core/backend.hpp"
#include "engine/core/config.hpp"
#include "engine/core/json_input.hpp"
#include "engine/core/memory_estimate.hpp"
#include "engine/core/names.hpp"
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
    std::string join_dir;  // with --batch: where runs to join it are asked for (campaign/batch_joins.hpp)
    int batch_size = 16;   // with --join-dir: the most runs going at once
    std::string out;
    int threads = 0;
    std::string backend = "cpu";
    int device = 0;
    bool resume = false;
    bool quiet = false;
    long long checkpoint_every_steps = 0;
    long long halt_after_steps = 0;
    long long memory_limit_mib = 0;  // 0: MemAvailable
    bool skip_memory_check = false;
};

// More threads than this is a typo (OpenMP would try to start them all, and fail hard).
constexpr int kMaxThreads = 1024;

// Printed to the terminal: the text may quote names and values from input files.
void say(const std::string& message) { std::cerr << "silo: " << printable(message) << "\n"; }

// What a run writes into its directory (engine/run/run_driver.hpp), with their temporary files;
// a directory holding anything else is not a run directory.
bool written_by_runs(const std::string& name) {
    static const char* const kOwn[] = {"config.json", "run.h5", "run.xdmf", "progress.json", "result.json",
                                       "final_state.ckpt", "checkpoints"};
    for (const char* own : kOwn) {
        const std::string o = own;
        if (name == o || name.rfind(o + ".tmp", 0) == 0) return true;
    }
    return name.rfind("cg_fields", 0) == 0;  // `silo cg RUN_DIR` and the campaign's analysis
}

// An existing --out must be a run directory (or empty): `--out .` or `--out ~/project` would
// otherwise overwrite a config.json and a run.h5 that are not the run's.
std::string out_dir_problem(const std::filesystem::path& dir, const std::vector<std::string>& inputs) {
    namespace fs = std::filesystem;
    std::error_code ec;
    const fs::file_status st = fs::symlink_status(dir, ec);
    if (ec || !fs::exists(st)) return "";
    if (!fs::is_directory(fs::status(dir, ec)))
        return "--out '" + dir.string() + "' exists and is not a directory";
    for (const std::string& input : inputs)
        if (fs::equivalent(input, dir / "config.json", ec))
            return "--out '" + dir.string() + "' holds the input config '" + input +
                   "' as its config.json, which the run would overwrite: choose another --out";
    for (const auto& entry : fs::directory_iterator(dir, ec)) {
        const std::string name = entry.path().filename().string();
        if (!written_by_runs(name))
            return "--out '" + dir.string() + "' exists and is not a run directory (it holds '" + name +
                   "'): give a new or empty directory, or the directory of an earlier run";
    }
    if (ec) return "--out '" + dir.string() + "': " + ec.message();
    // A run writes its config.json and run.h5 together; one moved by `campaign pack` keeps its
    // checkpoints (with their copy of run.h5) or its result: a config.json alone is someone else's.
    bool run_files = false;
    for (const char* name : {"run.h5", "checkpoints", "result.json", "final_state.ckpt", "progress.json"})
        run_files = run_files || fs::exists(dir / name, ec);
    if (fs::exists(dir / "config.json", ec) && !run_files)
        return "--out '" + dir.string() +
               "' holds a config.json and nothing else a run writes, so it is not a run's: give a new or empty directory";
    return "";
}

// One {"config": path, "out": dir} entry of a batch file, its paths relative to the batch file's
// directory `base`, handed on relative to the working directory: a run resolves its own paths
// (discharge.initial_state) to the same text in a batch as alone, so its checkpoints resume
// either way. None: not such an entry.
std::optional<std::pair<std::string, std::string>> batch_entry(const nlohmann::json& entry,
                                                               const std::filesystem::path& base) {
    if (!entry.is_object() || !entry.contains("config") || !entry.contains("out") || !entry["config"].is_string() ||
        !entry["out"].is_string())
        return std::nullopt;
    auto rel = [&](const std::string& path) {
        return std::filesystem::path(path).is_relative() ? std::filesystem::proximate(base / path).string() : path;
    };
    return std::make_pair(rel(entry["config"].get<std::string>()), rel(entry["out"].get<std::string>()));
}

// A run asked to join the batch (a request of --join-dir): the same entry as one of the batch
// file, which may name only files under the working directory (the campaign's DIR/tasks). Throws
// with what is wrong.
std::pair<RunConfig, std::string> join_request_run(const campaign::batch_joins::TakenRequest& request,
                                                   const std::filesystem::path& base) {
    if (!request.entry) throw std::runtime_error(request.problem);
    const auto run = batch_entry(*request.entry, base);
    if (!run) throw std::runtime_error("a join request must be {\"config\": path, \"out\": dir}");
    for (const std::string& path : {run->first, run->second}) {
        const std::filesystem::path p = std::filesystem::path(path).lexically_normal();
        if (p.is_absolute() || p.empty() || *p.begin() == "..")
            throw std::runtime_error("join request: '" + path + "' lies outside the working directory of the batch");
    }
    if (const std::string problem = out_dir_problem(run->second, {run->first}); !problem.empty())
        throw std::runtime_error(problem);
    try {
        return {load_run_config(run->first), run->second};
    } catch (const ConfigError& e) {
        throw std::runtime_error(run->first + ": " + e.what());
    }
}

// The runs to do: CONFIG... with --out DIR (one config: DIR is the run directory; several:
// DIR/<name>), or --batch FILE listing {"config": path, "out": dir} objects.
bool collect_runs(const SimulateArgs& args, std::vector<RunConfig>& configs, std::vector<std::string>& dirs) {
    std::vector<std::pair<std::string, std::string>> runs;
    if (!args.batch_file.empty()) {
        nlohmann::json j;
        try {
            j = read_json_strictly(args.batch_file);
        } catch (const std::exception& e) {
            say("batch file '" + args.batch_file + "' is not valid JSON: " + e.what());
            return false;
        }
        if (!j.is_array()) {
            say("batch file '" + args.batch_file + "' must be an array of {\"config\", \"out\"}");
            return false;
        }
        const auto base = std::filesystem::path(args.batch_file).parent_path();
        for (std::size_t k = 0; k < j.size(); ++k) {
            auto run = batch_entry(j[k], base);
            if (!run) {
                say("batch file '" + args.batch_file + "' entry [" + std::to_string(k) +
                    "] must be {\"config\": path, \"out\": dir}");
                return false;
            }
            runs.push_back(*run);
        }
    } else {
        for (const std::string& c : args.configs) runs.push_back({c, ""});
    }
    if (runs.empty()) {
        say("give a CONFIG.json or --batch FILE");
        return false;
    }
    std::vector<std::string> inputs;
    for (const auto& run : runs) inputs.push_back(run.first);
    for (auto& [path, dir] : runs) {
        try {
            configs.push_back(load_run_config(path));
        } catch (const ConfigError& e) {
            say(path + ": " + e.what());
            return false;
        }
        if (dir.empty() && runs.size() > 1) {
            // The name becomes a directory under --out: one safe component, never "../x" or "/x".
            const std::string& name = configs.back().name;
            if (auto problem = name_problem(name, NameRule::component)) {
                say(path + ": config: 'name' = \"" + name + "\": several configs run in --out/<name>, so the name " +
                    *problem);
                return false;
            }
            dir = (std::filesystem::path(args.out) / name).string();
        }
        if (dir.empty()) dir = args.out;
        if (dir.empty()) {
            say("--out is required");
            return false;
        }
        if (std::find(dirs.begin(), dirs.end(), dir) != dirs.end()) {
            say("two runs would share the directory '" + dir + "' (give the configs distinct names)");
            return false;
        }
        if (const std::string problem = out_dir_problem(dir, inputs); !problem.empty()) {
            say(problem);
            return false;
        }
        dirs.push_back(dir);
    }
    return true;
}

// Refuses runs that would not fit in memory, before anything is allocated or written.
bool memory_fits(const SimulateArgs& args, const std::vector<RunConfig>& configs) {
    if (args.skip_memory_check) return true;
    const std::uint64_t need = estimate_run_bytes(configs);
    std::optional<std::uint64_t> have = available_memory_bytes();
    std::string source = "available (MemAvailable of /proc/meminfo)";
    if (args.memory_limit_mib > 0) {
        have = static_cast<std::uint64_t>(args.memory_limit_mib) << 20;
        source = "allowed by --memory-limit";
    }
    if (!have || need <= *have) return true;
    std::uint64_t particles = 0;
    for (const RunConfig& config : configs) particles += static_cast<std::uint64_t>(config.particles.count);
    say("'particles.count' = " + std::to_string(particles) + (configs.size() > 1 ? " (all runs)" : "") +
        ": the run needs about " + format_bytes(need) + ", more than the " + format_bytes(*have) + " " + source +
        " (--skip-memory-check runs it anyway)");
    return false;
}

int run_simulate(const SimulateArgs& args) {
    std::vector<RunConfig> configs;
    std::vector<std::string> dirs;
    if (!args.join_dir.empty() && args.batch_file.empty()) {
        say("--join-dir is for a batch: give --batch FILE too");
        return 2;
    }
    try {
        if (!collect_runs(args, configs, dirs)) return 2;
    } catch (const std::exception& e) {
        say(e.what());
        return 2;
    }
    if (!memory_fits(args, configs)) return 2;
    std::unique_ptr<Backend> backend;
    try {
        backend = make_backend(args.backend, args.threads, args.device);
    } catch (const std::exception& e) {
        say(e.what());
        return 2;
    }
    RunOptions opt;
    opt.out_dir = dirs[0];
    opt.resume = args.resume;
    opt.threads = args.threads;
    opt.backend_label = backend->name();
    opt.checkpoint_every_steps = args.checkpoint_every_steps;
    opt.halt_after_steps = args.halt_after_steps;
    opt.stop_request = &g_stop_request;
    install_stop_handlers();
    std::vector<std::unique_ptr<ProgressLine>> lines;
    for (const RunConfig& c : configs) lines.push_back(std::make_unique<ProgressLine>(c.name, !args.quiet));
    opt.on_progress = [&](const Progress& progress) { lines[progress.run_index]->update(progress); };
    if (!args.join_dir.empty()) {
        namespace joins = campaign::batch_joins;
        const std::filesystem::path base = std::filesystem::path(args.batch_file).parent_path();
        opt.join_offers = [&, base](int running) {
            std::vector<JoinOffer> offers;
            if (running >= args.batch_size) return offers;
            for (const joins::TakenRequest& request : joins::take_requests(args.join_dir, args.batch_size - running)) {
                const int n = request.n;
                auto answer = [&, n](const std::string& name, bool joined, const std::string& why) {
                    // Run k of the batch is reported as progress line k: the runs join in the
                    // order of their answers.
                    if (joined) lines.push_back(std::make_unique<ProgressLine>(name, !args.quiet));
                    joins::write_answer(args.join_dir, n, joined, why);
                    if (!joined) say("a run asked to join the batch (request " + std::to_string(n) + ") was refused: " + why);
                };
                try {
                    auto [config, dir] = join_request_run(request, base);
                    const std::string name = config.name;
                    offers.push_back({std::move(config), dir,
                                      [answer, name](bool joined, const std::string& why) { answer(name, joined, why); }});
                } catch (const std::exception& e) {
                    answer("", false, e.what());
                }
            }
            return offers;
        };
    }
    std::vector<RunSummary> summaries;
    try {
        summaries = configs.size() == 1 && args.join_dir.empty()
                        ? std::vector<RunSummary>{run_protocol(configs[0], *backend, opt)}
                        : run_batch(configs, dirs, *backend, opt);
    } catch (const std::exception& e) {
        // Bad input found late (a fill that does not match) or an I/O error (disk full): the
        // message names the file.
        for (auto& l : lines) l->done();
        say(e.what());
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
    sub->add_option("--join-dir", args->join_dir,
                    "With --batch: a directory where runs to join the running batch are asked for (the campaign runner's)")
        ->group("");
    sub->add_option("--batch-size", args->batch_size, "With --join-dir: the most runs the batch holds at once")
        ->check(CLI::Range(1, 4096))
        ->group("");
    sub->add_option("--threads", args->threads, "OpenMP threads (cpu backend; 0 = all)")
        ->check(CLI::Range(0, kMaxThreads));
    sub->add_option("--memory-limit", args->memory_limit_mib,
                    "Refuse runs estimated to need more than this many MiB (default: the available memory)")
        ->check(CLI::Range(1LL, 1LL << 40));
    sub->add_flag("--skip-memory-check", args->skip_memory_check, "Run even if the memory estimate exceeds the limit");
    sub->add_option("--backend", args->backend, "cpu or cuda")->check(CLI::IsMember(backend_names()));
    sub->add_option("--device", args->device, "CUDA device index")->check(CLI::Range(0, 1023));
    sub->add_flag("--resume", args->resume, "Continue from the newest checkpoint in --out");
    sub->add_flag("--quiet", args->quiet, "No progress line");
    sub->add_option("--checkpoint-every-steps", args->checkpoint_every_steps,
                    "Also checkpoint every N steps (testing resume)")->group("");
    sub->add_option("--halt-after-steps", args->halt_after_steps,
                    "Stop after N steps as if interrupted (testing resume)")->group("");
    sub->callback([args] { set_exit_code(run_simulate(*args)); });
}

}  // namespace silo::cli
