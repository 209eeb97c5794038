// Registration of the CLI subcommands; each lives in its own source file.
#pragma once

#include <CLI/CLI.hpp>

namespace silo::cli {

void register_simulate(CLI::App& app);
void register_export(CLI::App& app);  // app/export_command.cpp
// Subcommands of later modules (campaign, report, cg), registered where they are built.
void register_extra_commands(CLI::App& app);
// Exit code chosen by the subcommand that ran: 0 ok, 1 run failed, 2 bad input.
int exit_code();
void set_exit_code(int code);

}  // namespace silo::cli
