// The shared sample statistics against values worked out by hand.
#include "analysis/sample_statistics.hpp"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

using namespace silo::analysis;

TEST(LeastSquaresLine, PointsOnALineGiveThatLine) {
    // y = 1.5 - 0.25 x at x = 0, 1, 2, 4: every sum is exact in binary.
    const StraightLine line = least_squares_line({0.0, 1.0, 2.0, 4.0}, {1.5, 1.25, 1.0, 0.5});
    EXPECT_TRUE(line.determined);
    EXPECT_EQ(line.slope, -0.25);
    EXPECT_EQ(line.intercept, 1.5);
}

TEST(LeastSquaresLine, ScatteredPointsGiveTheNormalEquationsSolution) {
    // x = 0, 1, 2; y = 0, 2, 1: slope (3*4 - 3*3) / (3*5 - 9) = 1/2, intercept (3 - 3/2) / 3 = 1/2.
    const StraightLine line = least_squares_line({0.0, 1.0, 2.0}, {0.0, 2.0, 1.0});
    EXPECT_TRUE(line.determined);
    EXPECT_DOUBLE_EQ(line.slope, 0.5);
    EXPECT_DOUBLE_EQ(line.intercept, 0.5);
}

TEST(LeastSquaresLine, EqualAbscissaeDetermineNoSlope) {
    const StraightLine line = least_squares_line({2.0, 2.0, 2.0}, {1.0, 2.0, 6.0});
    EXPECT_FALSE(line.determined);
    EXPECT_TRUE(std::isnan(line.slope));
    EXPECT_EQ(line.intercept, 3.0);  // the mean of y
}

TEST(MeanAndStandardError, HandExample) {
    // 1, 2, 4: mean 7/3, sample variance ((4/3)^2 + (1/3)^2 + (5/3)^2) / 2 = 7/3, standard
    // error sqrt(7/3 / 3) = sqrt(7) / 3.
    const std::vector<double> q{1.0, 2.0, 4.0};
    const MeanAndError m = mean_and_standard_error(q);
    EXPECT_EQ(m.n, 3u);
    EXPECT_DOUBLE_EQ(m.mean, 7.0 / 3.0);
    EXPECT_DOUBLE_EQ(m.standard_error, std::sqrt(7.0) / 3.0);
}

TEST(MeanAndStandardError, OneValueHasNoErrorAndNoneHasNoMean) {
    const std::vector<double> one{2.5};
    const MeanAndError m = mean_and_standard_error(one);
    EXPECT_EQ(m.mean, 2.5);
    EXPECT_TRUE(std::isnan(m.standard_error));
    const MeanAndError none = mean_and_standard_error({});
    EXPECT_EQ(none.n, 0u);
    EXPECT_TRUE(std::isnan(none.mean));
}
