// Subcommands contributed by later modules are registered here.
#include "app/commands.hpp"

namespace silo::cli {

// app/campaign_command.cpp
void register_campaign(CLI::App& app);

void register_extra_commands(CLI::App& app) {
    register_campaign(app);
}

}  // namespace silo::cli
