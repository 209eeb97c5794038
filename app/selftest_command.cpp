// `silo selftest [--backend cpu|cuda] [--device K]`: the analytic and bitwise checks of
// validation/ on this machine's build, as a table; exit 0 when every check passed, 1 when one
// failed, 2 on bad input (an unavailable backend included).
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <stdlib.h>
#include <string>

#include "app/commands.hpp"
#include "engine/core/backend.hpp"
#include "validation/selftest.hpp"

namespace silo::cli {
namespace {

struct SelftestArgs {
    std::string backend = "cpu";
    int device = 0;
};

int run_selftest_command(const SelftestArgs& args) {
    std::string dir = (std::filesystem::temp_directory_path() / "silo_selftest.XXXXXX").string();
    if (!::mkdtemp(dir.data())) {
        std::cerr << "silo selftest: cannot create a temporary directory from " << dir << "\n";
        return 1;
    }
    validation::SelftestOptions opt;
    opt.backend = args.backend;
    opt.device = args.device;
    opt.work_dir = dir;
    std::fprintf(stderr, "silo selftest: backend %s%s\n", args.backend.c_str(),
                 args.backend == "cuda" ? (", device " + std::to_string(args.device)).c_str() : "");
    std::vector<validation::SelftestGroup> groups;
    double seconds = 0.0;
    try {
        groups = validation::run_selftest(opt, [&](const validation::SelftestGroup& group) {
            std::fprintf(stderr, "  %-28s %3zu checks  %6.1f s\n", group.name.c_str(), group.rows.size(),
                         group.seconds);
        });
    } catch (const std::exception& e) {
        std::error_code ignored;
        std::filesystem::remove_all(dir, ignored);
        const std::string what = e.what();
        std::cerr << "silo: " << what << "\n";
        // An unavailable backend is bad input (as for `silo simulate`); anything else a failure.
        return what.find("is not available") != std::string::npos ? 2 : 1;
    }
    validation::Rows rows;
    for (const auto& g : groups) {
        validation::append(rows, g.rows);
        seconds += g.seconds;
    }
    std::cout << validation::format_table(rows);
    int failed = 0, skipped = 0;
    for (const auto& r : rows) {
        failed += !r.pass();
        skipped += r.skipped();
    }
    std::printf("%zu checks: %zu passed, %d failed, %d skipped (%.1f s)\n", rows.size(),
                rows.size() - failed - skipped, failed, skipped, seconds);
    std::error_code ignored;
    if (failed == 0) {
        std::filesystem::remove_all(dir, ignored);
    } else {
        std::printf("the discharge runs are kept in %s\n", dir.c_str());
    }
    return failed == 0 ? 0 : 1;
}

}  // namespace

void register_selftest(CLI::App& app) {
    auto args = std::make_shared<SelftestArgs>();
    CLI::App* sub = app.add_subcommand(
        "selftest", "Check this build against analytic results (collisions, friction, turntable, free top) "
                    "and for bitwise reproducibility (threads, CPU vs GPU, resume); under a minute");
    sub->add_option("--backend", args->backend, "cpu or cuda")->check(CLI::IsMember(backend_names()));
    sub->add_option("--device", args->device, "CUDA device index")->check(CLI::NonNegativeNumber);
    sub->callback([args] { set_exit_code(run_selftest_command(*args)); });
}

}  // namespace silo::cli
