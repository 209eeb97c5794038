// The `silo` subcommands, one source file each, all registered by main.cpp in this order (the
// order of `silo --help`).
#pragma once

#include <CLI/CLI.hpp>

namespace silo::cli {

void register_simulate(CLI::App& app);  // app/simulate_command.cpp
void register_export(CLI::App& app);    // app/export_command.cpp
void register_campaign(CLI::App& app);  // app/campaign_command.cpp, all `campaign` subcommands
void register_cg(CLI::App& app);        // app/cg_command.cpp
void register_selftest(CLI::App& app);  // app/selftest_command.cpp
void register_report(CLI::App& app);    // app/report_command.cpp

// Exit code chosen by the subcommand that ran: 0 ok, 1 run failed, 2 bad input.
int exit_code();
void set_exit_code(int code);

}  // namespace silo::cli
