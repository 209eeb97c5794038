// The one format of durations of the progress lines, `campaign status` and the runner's display:
// seconds below 2 min, minutes below 2 h, hours below 2 days, then days; unknown as "?".
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "campaign/format.hpp"

namespace silo::campaign {
namespace {

TEST(FormatDuration, EachUnitUpToTwiceTheNext) {
    EXPECT_EQ(format_duration(0), "0s");
    EXPECT_EQ(format_duration(119), "119s");
    EXPECT_EQ(format_duration(120), "2m");
    EXPECT_EQ(format_duration(7199), "120m");
    EXPECT_EQ(format_duration(7200), "2.0h");
    EXPECT_EQ(format_duration(47.5 * 3600), "47.5h");
    EXPECT_EQ(format_duration(3 * 86400), "3.0d");
}

TEST(FormatDuration, NegativeNanAndInfiniteAreUnknown) {
    EXPECT_EQ(format_duration(-1), "?");
    EXPECT_EQ(format_duration(std::numeric_limits<double>::quiet_NaN()), "?");
    EXPECT_EQ(format_duration(std::numeric_limits<double>::infinity()), "?");
}

}  // namespace
}  // namespace silo::campaign
