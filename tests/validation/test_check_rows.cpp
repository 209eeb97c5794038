// The row logic every check relies on: each comparison passes exactly inside its tolerance, NaN
// fails all of them, a skipped row neither passes nor fails the table, and the table shows
// the result of every row.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "validation/check_row.hpp"

using namespace silo::validation;

TEST(CheckRow, EachComparisonPassesInsideItsToleranceAndFailsOutside) {
    EXPECT_TRUE(relative("r", 2.0, 2.019, 0.01).pass());
    EXPECT_FALSE(relative("r", 2.0, 2.021, 0.01).pass());
    EXPECT_FALSE(relative("r", 2.0, 1.979, 0.01).pass());
    EXPECT_TRUE(absolute("a", 1.0, 1.0 + 1e-10, 1e-9).pass());
    EXPECT_FALSE(absolute("a", 1.0, 1.0 + 2e-9, 1e-9).pass());
    EXPECT_TRUE(absolute("exact", 3.0, 3.0, 0.0).pass());
    EXPECT_FALSE(absolute("exact", 3.0, std::nextafter(3.0, 4.0), 0.0).pass());
    EXPECT_TRUE(at_most("m", 0.0, 1e-12, 1e-12).pass());
    EXPECT_FALSE(at_most("m", 0.0, 1.1e-12, 1e-12).pass());
    EXPECT_TRUE(at_most("zero", 0.0, 0.0, 0.0).pass());
    EXPECT_FALSE(at_most("zero", 0.0, 1.0, 0.0).pass());
    EXPECT_FALSE(below("b", 0.0, 1e-6, 1e-6).pass());
    EXPECT_TRUE(below("b", 0.0, 0.9e-6, 1e-6).pass());
    EXPECT_TRUE(above("c", 0.0, 1.5, 1.0).pass());
    EXPECT_FALSE(above("c", 0.0, 1.0, 1.0).pass());
}

TEST(CheckRow, NotANumberFailsEveryComparison) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    EXPECT_FALSE(relative("r", 1.0, nan, 0.5).pass());
    EXPECT_FALSE(absolute("a", 1.0, nan, 0.5).pass());
    EXPECT_FALSE(at_most("m", 0.0, nan, 1.0).pass());
    EXPECT_FALSE(below("b", 0.0, nan, 1.0).pass());
    EXPECT_FALSE(above("c", 0.0, nan, 1.0).pass());
    EXPECT_EQ(relative("r", 1.0, nan, 0.5).status(), "FAIL");
}

TEST(CheckRow, SkippedRowsNeitherPassNorFailTheTable) {
    const CheckRow s = skipped("gpu", "no GPU here");
    EXPECT_TRUE(s.pass());
    EXPECT_TRUE(s.skipped());
    EXPECT_EQ(s.status(), "skip");
    EXPECT_TRUE(all_pass({s, relative("r", 1.0, 1.0, 0.0)}));
    EXPECT_FALSE(all_pass({s, relative("r", 1.0, 2.0, 0.1)}));
}

TEST(CheckRow, TheTableShowsEveryRowWithItsResult) {
    const std::string t = format_table({relative("the restitution", 0.9, 0.9018, 0.01),
                                        at_most("momentum", 0.0, 1.0, 1e-12), skipped("gpu", "no GPU here")});
    EXPECT_NE(t.find("check"), std::string::npos);
    EXPECT_NE(t.find("tolerance"), std::string::npos);
    EXPECT_NE(t.find("the restitution"), std::string::npos);
    EXPECT_NE(t.find("0.9018"), std::string::npos);
    EXPECT_NE(t.find("+-1 %"), std::string::npos);
    EXPECT_NE(t.find("pass"), std::string::npos);
    EXPECT_NE(t.find("<= 1e-12"), std::string::npos);
    EXPECT_NE(t.find("FAIL"), std::string::npos);
    EXPECT_NE(t.find("skip (no GPU here)"), std::string::npos);
}
