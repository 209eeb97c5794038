// Subcommands contributed by later modules are registered here.
#include "app/commands.hpp"
#ifdef SILO_HAVE_REPORT_COMMAND
#include "app/report_command.hpp"
#endif

namespace silo::cli {

// app/campaign_command.cpp
void register_campaign(CLI::App& app);
// app/cg_command.cpp
void register_cg(CLI::App& app);
// app/selftest_command.cpp
void register_selftest(CLI::App& app);

void register_extra_commands(CLI::App& app) {
    register_campaign(app);
    register_cg(app);
    register_selftest(app);
#ifdef SILO_HAVE_REPORT_COMMAND
    register_report(app);
#endif
}

}  // namespace silo::cli
