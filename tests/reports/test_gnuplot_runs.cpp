// render_figures' handling of the gnuplot processes (reports/gnuplot.hpp): each figure's own
// log, started afresh; a program that cannot be run, one that fails and one that hangs, each
// named in the figure's entry instead of failing the report. The "gnuplot" here is a shell
// script that writes the three files' magic bytes, so no real gnuplot is needed.
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>

#include "reports/gnuplot.hpp"
#include "tests/common/read_file.hpp"
#include "tests/common/temp_dir.hpp"

namespace silo::reports {
namespace {

namespace fs = std::filesystem;
using test::read_file;
using test::TempDir;

fs::path write_program(const fs::path& path, const std::string& body) {
    std::ofstream(path) << "#!/bin/sh\nname=${1%.gp}\n" << body;
    fs::permissions(path, fs::perms::owner_all);
    return path;
}

const char* kDraws =
    "printf '%%PDF-1.4' > $name.pdf\n"
    "printf '\\211PNG\\r\\n\\032\\n' > $name.png\n"
    "printf '<?xml version=\"1.0\"?>\\n<svg></svg>\\n' > $name.svg\n"
    "echo drew $name\n";

std::vector<Figure> one_figure() { return {Figure{"flow", "Flow", "", kSingleColumnCm, 6.5, "1 2\n", "plot data"}}; }

TEST(GnuplotRuns, AFigureDrawnIsCheckedAndItsLogStartsAfresh) {
    TempDir tmp;
    GnuplotOptions options;
    options.program = write_program(tmp / "fake-gnuplot", kDraws).string();
    fs::create_directories(tmp / "figures");
    std::ofstream(tmp / "figures" / "flow.log") << "a log of an earlier report\n";
    const auto results = render_figures(one_figure(), tmp / "figures", options);
    ASSERT_EQ(results.size(), 1u);
    EXPECT_TRUE(results[0].ok) << results[0].message;
    EXPECT_EQ(read_file(tmp / "figures" / "flow.log"), "drew flow\n");
}

TEST(GnuplotRuns, AFailingProgramIsNamedWithItsStatusAndLog) {
    TempDir tmp;
    GnuplotOptions options;
    options.program = write_program(tmp / "fake-gnuplot", "echo 'line 3: undefined variable' >&2\nexit 1\n").string();
    const auto results = render_figures(one_figure(), tmp / "figures", options);
    ASSERT_EQ(results.size(), 1u);
    EXPECT_FALSE(results[0].ok);
    EXPECT_NE(results[0].message.find("gnuplot exit status 1"), std::string::npos) << results[0].message;
    EXPECT_NE(results[0].message.find("line 3: undefined variable"), std::string::npos) << results[0].message;
}

TEST(GnuplotRuns, AProgramThatCannotBeRunIsNamed) {
    TempDir tmp;
    GnuplotOptions options;
    options.program = "silo-no-such-gnuplot";
    const auto results = render_figures(one_figure(), tmp / "figures", options);
    ASSERT_EQ(results.size(), 1u);
    EXPECT_FALSE(results[0].ok);
    EXPECT_EQ(results[0].message, "cannot run silo-no-such-gnuplot: No such file or directory");
}

TEST(GnuplotRuns, AHangingProgramIsKilledAtTheTimeout) {
    TempDir tmp;
    GnuplotOptions options;
    options.program = write_program(tmp / "fake-gnuplot", "exec sleep 60\n").string();
    options.timeout_s = 0.5;
    const auto start = std::chrono::steady_clock::now();
    const auto results = render_figures(one_figure(), tmp / "figures", options);
    EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(20)) << "not killed";
    ASSERT_EQ(results.size(), 1u);
    EXPECT_FALSE(results[0].ok);
    EXPECT_EQ(results[0].message, "gnuplot timed out");
}

}  // namespace
}  // namespace silo::reports
