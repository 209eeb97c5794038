// The campaign point's comparison and order (db/campaign_point.hpp), on hand-made points.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <vector>

#include "db/campaign_point.hpp"

using silo::CampaignPoint;

TEST(CampaignPoint, SortsByAspectRatioThenLabelThenOrificeRotationAndSeed) {
    const CampaignPoint long_rod{"a-rod", 3.3, 60, 0.0, 1}, short_rod{"z-rod", 2.5, 60, 0.0, 1};
    const CampaignPoint sphere_wide{"sphere", 1.0, 70, 0.0, 1}, sphere_slow{"sphere", 1.0, 60, 0.16, 1};
    const CampaignPoint sphere_rest{"sphere", 1.0, 60, 0.0, 2}, sphere_first{"sphere", 1.0, 60, 0.0, 1};
    const CampaignPoint twin{"b-sphere", 1.0, 90, 1.28, 9};
    std::vector<CampaignPoint> points = {long_rod, sphere_wide, short_rod, twin, sphere_slow, sphere_rest, sphere_first};
    std::sort(points.begin(), points.end());
    // L/d 1 before 2.5 before 3.3 whatever the labels say; among L/d 1 "b-sphere" before
    // "sphere"; then D 60 before 70, f 0 before 0.16, seed 1 before 2.
    const std::vector<CampaignPoint> expected = {twin, sphere_first, sphere_rest, sphere_slow, sphere_wide, short_rod, long_rod};
    EXPECT_EQ(points, expected);
}

TEST(CampaignPoint, OverSeedsGroupsTheSeedsOfOnePoint) {
    std::map<CampaignPoint, int> runs;
    for (int64_t seed : {3, 1, 2}) ++runs[CampaignPoint{"rod", 3.3, 60, 0.32, seed}.over_seeds()];
    ++runs[CampaignPoint{"rod", 3.3, 60, 1.28, 1}.over_seeds()];
    ASSERT_EQ(runs.size(), 2u);
    EXPECT_EQ(runs.begin()->first, (CampaignPoint{"rod", 3.3, 60, 0.32, 0}));
    EXPECT_EQ(runs.begin()->second, 3);
}

TEST(CampaignPoint, IsAtComparesDAndFWithinOneMillionth) {
    const CampaignPoint p{"rod", 3.3, 60, 0.32, 4};
    EXPECT_TRUE(p.is_at("rod", 60.0000004, 0.3199996));
    EXPECT_FALSE(p.is_at("rod", 60.000002, 0.32));
    EXPECT_FALSE(p.is_at("rod", 60, 0.320002));
    EXPECT_FALSE(p.is_at("rods", 60, 0.32));
    EXPECT_TRUE(silo::same_value(1.28, 1.28 + 9e-7));
    EXPECT_FALSE(silo::same_value(1.28, 1.28 + 1.1e-6));
}
