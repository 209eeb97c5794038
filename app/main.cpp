// The `silo` command line: one executable, one subcommand per job.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <iostream>

#include "app/commands.hpp"
#include "engine/core/names.hpp"
#include "engine/version.hpp"

int main(int argc, char** argv) {
    CLI::App app{"silo: DEM campaigns of granular silo discharge with a rotating bottom"};
    app.set_version_flag("--version", std::string("silo ") + silo::kSiloVersion);
    app.require_subcommand(1);
    silo::cli::register_simulate(app);
    silo::cli::register_extra_commands(app);
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
        // One line, like every other bad input (CLI11's own adds a second: "Run with --help").
        std::cerr << "silo: " << silo::printable(e.what()) << " (see --help)\n";
        return 2;
    }
    return silo::cli::exit_code();
}
