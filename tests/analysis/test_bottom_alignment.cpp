// The in-plane angle of rods on the bottom against the azimuth, on placements whose answer is
// known by construction.
#include "analysis/bottom_alignment.hpp"

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace silo::analysis {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kR = 0.003, kHalf = 0.007;  // L/d = 3.3-like rod

BottomLayerOptions options() {
    BottomLayerOptions o;
    o.radius = kR;
    o.half_axis = kHalf;
    o.orifice_diameter = 0.03;
    return o;
}

// A rod lying flat on the bottom at azimuth phi, distance rho, its axis turned by theta from
// e_theta towards e_r.
CgParticle lying(double rho, double phi, double theta_deg, double lift = 0.0) {
    const double t = theta_deg * kPi / 180;
    const Eigen::Vector3d e_r(std::cos(phi), std::sin(phi), 0), e_t(-std::sin(phi), std::cos(phi), 0);
    CgParticle p{};
    p.x = rho * e_r + Eigen::Vector3d(0, 0, kR + lift);
    p.axis = std::cos(t) * e_t + std::sin(t) * e_r;
    return p;
}

TEST(BottomAlignment, FixedAngleIsRecoveredWhateverTheAzimuthAndAxisSign) {
    std::vector<CgParticle> rods;
    for (int k = 0; k < 12; ++k) {
        rods.push_back(lying(0.05, k * kPi / 6, 15.0));
        CgParticle flipped = lying(0.06, k * kPi / 6 + 0.1, 15.0);
        flipped.axis = -flipped.axis;  // an axis has no sign
        rods.push_back(flipped);
        rods.push_back(lying(0.07, k * kPi / 6 + 0.2, -15.0));  // mirror: also 15 degrees
    }
    BottomAlignmentSums sums(options());
    sums.add(rods);
    const BottomAlignment b = sums.finish();
    EXPECT_EQ(b.rods, 36);
    EXPECT_NEAR(b.mean_angle_deg, 15.0, 1e-9);
    EXPECT_NEAR(b.angle_stderr_deg, 0.0, 1e-6);
}

TEST(BottomAlignment, OnlyRodsTouchingTheBottomOutsideTheOrificeCount) {
    std::vector<CgParticle> rods{lying(0.05, 0.0, 30.0),
                                 lying(0.05, 1.0, 80.0, 0.5 * kR),   // lifted by half a radius: not touching
                                 lying(0.01, 2.0, 80.0)};             // above the orifice (radius 15 mm)
    CgParticle steep = lying(0.05, 3.0, 80.0);
    steep.axis = Eigen::Vector3d(0, 0.5, 1).normalized();  // 63 degrees from the horizontal
    steep.x.z() = kR + kHalf * steep.axis.z();              // its lower end on the bottom
    rods.push_back(steep);
    BottomAlignmentSums sums(options());
    sums.add(rods);
    const BottomAlignment b = sums.finish();
    EXPECT_EQ(b.rods, 1);
    EXPECT_NEAR(b.mean_angle_deg, 30.0, 1e-9);
}

TEST(BottomAlignment, RandomOrientationsAverageFortyFiveDegrees) {
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> u(0, 1);
    BottomAlignmentSums sums(options());
    std::vector<CgParticle> rods;
    for (int k = 0; k < 20000; ++k) rods.push_back(lying(0.02 + 0.07 * u(rng), 2 * kPi * u(rng), 180 * u(rng)));
    sums.add(rods);
    const BottomAlignment b = sums.finish();
    // theta uniform on [0, 90]: mean 45, std 90 / sqrt(12) = 26 degrees.
    EXPECT_NEAR(b.mean_angle_deg, 45.0, 4 * 26.0 / std::sqrt(20000.0));
    EXPECT_NEAR(b.angle_stderr_deg, 26.0 / std::sqrt(20000.0), 0.02);
}

TEST(BottomAlignment, SpheresCountNothing) {
    BottomLayerOptions o = options();
    o.half_axis = 0;
    BottomAlignmentSums sums(o);
    sums.add(std::vector<CgParticle>{lying(0.05, 0.0, 10.0)});
    EXPECT_EQ(sums.finish().rods, 0);
}

}  // namespace
}  // namespace silo::analysis
