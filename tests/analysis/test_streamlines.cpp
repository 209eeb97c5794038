// Streamlines on fields whose lines are known in closed form.
#include "analysis/streamlines.hpp"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

namespace silo::analysis {
namespace {

// A CG-like grid: nodes at cell centres of [0, R] x [0, H].
struct Grid {
    std::vector<double> r, z, v_r, v_z, mask;
    Grid(int nr, int nz, double R, double H) {
        for (int k = 0; k < nr; ++k) r.push_back((k + 0.5) * R / nr);
        for (int k = 0; k < nz; ++k) z.push_back((k + 0.5) * H / nz);
        v_r.assign(r.size() * z.size(), 0.0);
        v_z = v_r;
        mask.assign(v_r.size(), 1.0);
    }
    template <class F>
    void fill(F velocity) {
        for (std::size_t iz = 0; iz < z.size(); ++iz)
            for (std::size_t ir = 0; ir < r.size(); ++ir) velocity(r[ir], z[iz], v_r[iz * r.size() + ir], v_z[iz * r.size() + ir]);
    }
    PlaneField field(bool use_mask = false) const { return {r, z, v_r, v_z, use_mask ? std::span<const double>(mask) : std::span<const double>(), 0.5}; }
};

TEST(Streamlines, UniformDownflowGivesVerticalLinesAcrossTheGrid) {
    Grid g(20, 40, 0.1, 0.2);
    g.fill([](double, double, double& vr, double& vz) { vr = 0, vz = -0.3; });
    const auto lines = streamlines_from_line(g.field(), {0.01, 0.1}, {0.09, 0.1}, 5);
    ASSERT_EQ(lines.size(), 5u);
    for (const Polyline& line : lines) {
        const double r0 = line.front().r;
        for (const Point2& p : line) EXPECT_NEAR(p.r, r0, 1e-12);
        // Upstream end at the top node row, downstream end at the bottom one (within a step).
        EXPECT_GT(line.front().z, g.z.back() - 0.0025);
        EXPECT_LT(line.back().z, g.z.front() + 0.0025);
        EXPECT_GT(line.front().z, line.back().z);  // ordered upstream -> downstream
    }
}

// Axisymmetric stagnation flow v = (r, -2z): divergence-free in cylindrical coordinates, its
// stream function is r^2 z, constant along every line. The field is linear, so the bilinear
// interpolation is exact and what remains is RK4's error.
TEST(Streamlines, StagnationFlowKeepsRSquaredZ) {
    Grid g(30, 60, 0.1, 0.2);
    g.fill([](double r, double z, double& vr, double& vz) { vr = r, vz = -2 * z; });
    const Polyline line = trace_streamline(g.field(), {0.02, 0.15}, {0.25, 0.0, 3.0});
    ASSERT_GT(line.size(), 50u);
    const double psi = 0.02 * 0.02 * 0.15;
    for (const Point2& p : line) EXPECT_NEAR(p.r * p.r * p.z / psi, 1.0, 1e-6);
    // It runs out of the grid at the side (r grows) and up towards the axis the other way.
    EXPECT_GT(line.back().r, 0.09);
    EXPECT_LT(line.front().r, 0.02);
}

TEST(Streamlines, MirrorAtTheAxisKeepsVrOdd) {
    Grid g(10, 10, 0.1, 0.1);
    g.fill([](double r, double, double& vr, double& vz) { vr = 2 * r, vz = 1 + r; });
    double vr = 0, vz = 0;
    ASSERT_TRUE(interpolate_velocity(g.field(), 0.0, 0.05, vr, vz));
    EXPECT_NEAR(vr, 0.0, 1e-15);  // on the axis: no radial flow
    ASSERT_TRUE(interpolate_velocity(g.field(), 0.0025, 0.05, vr, vz));
    EXPECT_NEAR(vr, 2 * 0.0025, 1e-15);  // linear through the mirror image
    EXPECT_NEAR(vz, 1.005, 1e-15);       // even: the mirror holds the same v_z
    EXPECT_FALSE(interpolate_velocity(g.field(), 0.0999, 0.05, vr, vz));  // beyond the last node
}

TEST(Streamlines, StopWhereTheMaskOrTheSpeedRunsOut) {
    Grid g(20, 40, 0.1, 0.2);
    g.fill([](double, double, double& vr, double& vz) { vr = 0, vz = -1; });
    for (std::size_t iz = 0; iz < g.z.size(); ++iz)
        for (std::size_t ir = 0; ir < g.r.size(); ++ir)
            if (g.z[iz] > 0.15) g.mask[iz * g.r.size() + ir] = 0.0;  // nothing above z = 0.15
    const Polyline line = trace_streamline(g.field(true), {0.05, 0.1});
    ASSERT_GE(line.size(), 2u);
    EXPECT_LT(line.front().z, 0.15);
    EXPECT_GT(line.front().z, 0.14);  // the mask's 0.5 crossing lies between the nodes at 0.1475 and 0.1525
    // A stagnant half: v = 0 for r > 0.05; a seed there gives no line.
    g.fill([](double r, double, double& vr, double& vz) { vr = 0, vz = r < 0.05 ? -1 : 0; });
    EXPECT_TRUE(trace_streamline(g.field(), {0.08, 0.1}).empty());
    EXPECT_EQ(streamlines_from_line(g.field(), {0.08, 0.1}, {0.09, 0.1}, 3).size(), 0u);
}

// A column descending at 1 cm/s above a jet a hundred times faster at the orifice (a bed that
// moves as a block under rotation): the bulk's lines run from the top to the jet. A floor set by
// the jet's speed (2 % of 1 m/s) would stop them at their seeds.
TEST(Streamlines, ASlowColumnAboveAFastJetKeepsItsLines) {
    Grid g(20, 40, 0.1, 0.2);
    g.fill([](double r, double z, double& vr, double& vz) { vr = 0, vz = r < 0.01 && z < 0.02 ? -1.0 : -0.01; });
    const auto lines = streamlines_from_line(g.field(), {0.02, 0.15}, {0.09, 0.15}, 4);
    ASSERT_EQ(lines.size(), 4u);
    for (const Polyline& line : lines) {
        EXPECT_GT(line.front().z, g.z.back() - 0.0025);
        EXPECT_LT(line.back().z, g.z.front() + 0.0025);
    }
}

}  // namespace
}  // namespace silo::analysis
