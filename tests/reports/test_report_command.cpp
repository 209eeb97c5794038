// The `silo report` subcommand, parsed and run as the silo executable does (app/main.cpp), in a
// test that links the report command alone.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "app/commands.hpp"
#include "synthetic_campaign.hpp"

// The executable defines these in simulate_command.cpp; this test links only the report command.
namespace silo::cli {
namespace {
int g_code = 0;
}
int exit_code() { return g_code; }
void set_exit_code(int code) { g_code = code; }
}  // namespace silo::cli

namespace silo::reports {
namespace {

namespace fs = std::filesystem;

int run_cli(std::vector<std::string> args) {
    CLI::App app{"silo"};
    app.require_subcommand(1);
    cli::register_report(app);
    args.insert(args.begin(), "silo");
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    cli::set_exit_code(0);
    try {
        app.parse(static_cast<int>(argv.size()), argv.data());
    } catch (const CLI::ParseError& e) {
        return app.exit(e) == 0 ? 0 : 2;
    }
    return cli::exit_code();
}

TEST(ReportCommand, WritesTheReportAndRejectsBadInput) {
    const fs::path dir = fs::temp_directory_path() / ("silo_report_cli_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    testing::SyntheticCampaign spec;
    spec.shapes = {{"spheres", 1.0}, {"rods", 3.3}};
    spec.orifices_mm = {50, 60, 70};
    spec.frequencies_hz = {0, 0.32};
    spec.seeds = 2;
    testing::build_synthetic_campaign(dir / "campaign", spec);

    EXPECT_EQ(run_cli({"report", (dir / "campaign").string(), "--out", (dir / "out").string(), "--jobs", "2"}), 0);
    EXPECT_TRUE(fs::is_regular_file(dir / "out" / "index.html"));
    EXPECT_TRUE(fs::is_regular_file(dir / "out" / "figures" / "fig02_q_vs_f.pdf"));

    std::ofstream(dir / "bad.csv") << "shape,D,f,Q\nrods,60,0,100\n";  // no error column
    EXPECT_EQ(run_cli({"report", (dir / "campaign").string(), "--out", (dir / "out2").string(), "--experiment",
                       (dir / "bad.csv").string()}),
              2);
    EXPECT_EQ(run_cli({"report", (dir / "nowhere").string(), "--out", (dir / "out3").string()}), 2);
    EXPECT_EQ(run_cli({"report", (dir / "campaign").string()}), 2);  // --out is required

    // Written again over the earlier report: moved into place whole, so a file the earlier
    // report had and the new one does not write is gone, and no staging is left beside it.
    std::ofstream(dir / "out" / "figures" / "fig99_stale.png") << "old";
    EXPECT_EQ(run_cli({"report", (dir / "campaign").string(), "--out", (dir / "out").string() + "/", "--jobs", "2"}), 0);
    EXPECT_TRUE(fs::is_regular_file(dir / "out" / "index.html"));
    EXPECT_FALSE(fs::exists(dir / "out" / "figures" / "fig99_stale.png"));
    // A report that fails (claims that are not a claims file) leaves the earlier one as it was.
    std::ofstream(dir / "claims.json") << "[1, 2]";
    const auto before = fs::last_write_time(dir / "out" / "index.html");
    EXPECT_EQ(run_cli({"report", (dir / "campaign").string(), "--out", (dir / "out").string(), "--claims",
                       (dir / "claims.json").string()}),
              2);
    EXPECT_TRUE(fs::is_regular_file(dir / "out" / "figures" / "fig02_q_vs_f.pdf"));
    EXPECT_EQ(fs::last_write_time(dir / "out" / "index.html"), before);
    for (const auto& entry : fs::directory_iterator(dir))
        EXPECT_EQ(entry.path().filename().string().find(".out."), std::string::npos) << entry.path();
    fs::remove_all(dir);
}

}  // namespace
}  // namespace silo::reports
