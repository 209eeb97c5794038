// Subcommands contributed by later modules are registered here.
#include "app/commands.hpp"

namespace silo::cli {
void register_extra_commands(CLI::App&) {}
}  // namespace silo::cli
