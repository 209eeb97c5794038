// Coulomb friction on the bottom plane with gravity tilted by theta (an inclined plane), against
// rigid-body theory with mu = 0.5:
//  - a rod lying flat with its axis along the slope cannot roll: it sticks for tan(theta) < mu
//    (displacement only the elastic stretch of the tangential springs, m g sin(theta) / (2 k_t),
//    and no creep) and above slides with a = g (sin(theta) - mu cos(theta));
//  - a sphere rolls without slipping for tan(theta) < 7/2 mu with a = 5/7 g sin(theta) and
//    omega = v / r; above it slips with a = g (sin(theta) - mu cos(theta)) and angular
//    acceleration 5 mu g cos(theta) / (2 r).
#include <cmath>
#include <cstdio>

#include "tests/engine/backend_param.hpp"

using namespace silo;
using namespace silo::test;

namespace {

class Friction : public ::testing::TestWithParam<std::string> {};

constexpr double kG = 9.8;
constexpr double kMu = 0.5;

// Walls out of the way, closed static bottom, gravity g (sin t, 0, -cos t): downhill is +x.
RunParams incline_params(ShapeKind shape, double theta) {
    RunParams rp = paper_params(shape);
    rp.silo.silo_radius = 100.0;
    rp.silo.orifice_radius = 0.0;
    rp.silo.bottom_omega = 0.0;
    rp.gravity = {kG * std::sin(theta), 0.0, -kG * std::cos(theta)};
    return rp;
}

struct Sample {
    double t;
    Vec3 x, v, omega, axis;
};

// Runs one particle and samples it at the given times (s).
std::vector<Sample> run(Backend& backend, SimState s, const std::vector<double>& times) {
    backend.upload(s);
    std::vector<Sample> out;
    std::int64_t done = 0;
    for (double t : times) {
        const std::int64_t target = std::llround(t / s.dt);
        backend.advance(target - done);
        done = target;
        backend.download(s);
        out.push_back({t, s.x[0], s.v[0], s.omega[0], s.axis[0]});
    }
    return out;
}

// A flat rod with its axis along x (downhill), resting on both end spheres at the equilibrium
// overlap of the normal springs.
SimState flat_rod(const RunParams& rp, double theta) {
    SimState s = make_state(rp, 1, 0.15 * 2 * rp.shape.radius);
    const double overlap = rp.shape.mass * kG * std::cos(theta) / (2 * rp.contact.kn);
    s.x[0] = {0.0, 0.0, rp.shape.radius - overlap};
    s.q[0] = axis_angle({0, 1, 0}, 0.5 * kPi);
    refresh_derived(s);
    return s;
}

SimState resting_sphere(const RunParams& rp, double theta) {
    SimState s = make_state(rp, 1, 0.15 * 2 * rp.shape.radius);
    const double overlap = rp.shape.mass * kG * std::cos(theta) / rp.contact.kn;
    s.x[0] = {0.0, 0.0, rp.shape.radius - overlap};
    refresh_derived(s);
    return s;
}

double deg(double d) { return d * kPi / 180.0; }

}  // namespace

// Below atan(0.5) = 26.57 degrees the rod sticks. Tilting gravity suddenly is a step load on
// the tangential springs: the underdamped response (zeta = gamma_t / sqrt(2 k_t m) = 0.063 for
// the rod's two end springs) overshoots to 1 + exp(-pi zeta / sqrt(1 - zeta^2)) = 1.82 times the
// static friction, so a suddenly tilted rod stays stuck only for tan(theta) < mu / 1.82 (15.4
// degrees); closer to the friction angle the springs start preloaded with their static stretch
// (the rod starts in equilibrium, as after a slow tilt). Even so the end loads are unequal (the
// friction at the floor pitches the rod: F_n2 - F_n1 = 2 r m g sin / a), so near the friction
// angle the lighter end microslips until the heavier one carries the rest (at 26.3 degrees within
// 2 % of its own cap); the displacement is then a few elastic stretches. "Sticks" means: comes to
// rest, no creep, and moves orders of magnitude less than sliding would (1e-4 m in 40 ms at 27
// degrees).
TEST_P(Friction, RodSticksBelowFrictionAngle) {
    SILO_BACKEND_OR_SKIP(backend, GetParam());
    for (double theta_deg : {10.0, 14.0, 20.0, 25.0, 26.3}) {
        const bool preload = theta_deg > 15.0;
        const double theta = deg(theta_deg);
        const RunParams rp = incline_params(ShapeKind::kSpherocylinder, theta);
        // Two tangential springs in parallel carry m g sin(theta).
        const double elastic = rp.shape.mass * kG * std::sin(theta) / (2 * rp.contact.kt);
        SimState s = flat_rod(rp, theta);
        if (preload) {
            // F_t = -k_t delta_t = -(m g sin / 2) e_x on each end: delta_t = +elastic e_x.
            s.wall_history[kBottomEnd0] = {elastic, 0.0, 0.0};
            s.wall_history[kBottomEnd1] = {elastic, 0.0, 0.0};
        }
        const auto smp = run(*backend, s, {0.02, 0.04});
        const double dx = smp[1].x.x;
        const double creep = smp[1].x.x - smp[0].x.x;
        std::printf("rod at %.1f deg (%s): displacement %.3e m (elastic stretch %.3e m), creep "
                    "over 20 ms %.2e m, v %.2e m/s\n", theta_deg,
                    preload ? "springs preloaded" : "sudden tilt", dx, elastic, creep, smp[1].v.x);
        EXPECT_LT(std::fabs(dx), 10.0 * elastic) << theta_deg;
        EXPECT_LT(std::fabs(creep), 1e-3 * elastic) << theta_deg;
        EXPECT_LT(norm(smp[1].v), 1e-6) << theta_deg;
        EXPECT_LT(std::fabs(smp[1].axis.z), 1e-6) << theta_deg;
    }
}

// Above it the rod slides at g (sin - mu cos).
TEST_P(Friction, RodSlidesAboveFrictionAngle) {
    SILO_BACKEND_OR_SKIP(backend, GetParam());
    for (double theta_deg : {27.0, 30.0, 40.0}) {
        const double theta = deg(theta_deg);
        const RunParams rp = incline_params(ShapeKind::kSpherocylinder, theta);
        const auto smp = run(*backend, flat_rod(rp, theta), {0.01, 0.04});
        const double a = (smp[1].v.x - smp[0].v.x) / (smp[1].t - smp[0].t);
        const double expect = kG * (std::sin(theta) - kMu * std::cos(theta));
        std::printf("rod at %.1f deg: a = %.5f m/s^2, expected %.5f (ratio %.5f)\n", theta_deg, a,
                    expect, a / expect);
        EXPECT_NEAR(a / expect, 1.0, 0.02) << theta_deg;
        // Still flat on both ends, no sideways motion, no spin about the vertical.
        EXPECT_LT(std::fabs(smp[1].axis.z), 1e-5) << theta_deg;
        EXPECT_LT(std::fabs(smp[1].v.y), 1e-9) << theta_deg;
        EXPECT_LT(std::fabs(smp[1].omega.z), 1e-9) << theta_deg;
    }
}

// A sphere rolls without slipping below tan(theta) = 7/2 mu (60.3 degrees).
TEST_P(Friction, SphereRollsWithFiveSevenths) {
    SILO_BACKEND_OR_SKIP(backend, GetParam());
    for (double theta_deg : {10.0, 30.0, 55.0}) {
        const double theta = deg(theta_deg);
        const RunParams rp = incline_params(ShapeKind::kSphere, theta);
        const auto smp = run(*backend, resting_sphere(rp, theta), {0.01, 0.04});
        const double a = (smp[1].v.x - smp[0].v.x) / (smp[1].t - smp[0].t);
        const double expect = 5.0 / 7.0 * kG * std::sin(theta);
        // Rolling: the contact point (at -r e_z from the centre) is at rest: v_x = omega_y r.
        const double r = rp.shape.radius;
        const double slip = smp[1].v.x - smp[1].omega.y * r;
        std::printf("sphere at %.1f deg: a = %.5f m/s^2, expected 5/7 g sin = %.5f (ratio %.5f), "
                    "slip velocity %.2e m/s of v = %.4f m/s\n", theta_deg, a, expect, a / expect,
                    slip, smp[1].v.x);
        EXPECT_NEAR(a / expect, 1.0, 0.02) << theta_deg;
        EXPECT_LT(std::fabs(slip), 1e-3 * smp[1].v.x) << theta_deg;
    }
}

// Above 60.3 degrees the sphere slips: a = g (sin - mu cos), omega' = 5 mu g cos / (2 r).
TEST_P(Friction, SphereSlipsAboveSevenHalvesMu) {
    SILO_BACKEND_OR_SKIP(backend, GetParam());
    for (double theta_deg : {65.0, 75.0}) {
        const double theta = deg(theta_deg);
        const RunParams rp = incline_params(ShapeKind::kSphere, theta);
        const auto smp = run(*backend, resting_sphere(rp, theta), {0.01, 0.04});
        const double dt = smp[1].t - smp[0].t;
        const double a = (smp[1].v.x - smp[0].v.x) / dt;
        const double alpha = (smp[1].omega.y - smp[0].omega.y) / dt;
        const double r = rp.shape.radius;
        const double expect_a = kG * (std::sin(theta) - kMu * std::cos(theta));
        const double expect_alpha = 5.0 * kMu * kG * std::cos(theta) / (2.0 * r);
        std::printf("sphere at %.1f deg: a = %.4f (expected %.4f), alpha = %.3f rad/s^2 (expected "
                    "%.3f)\n", theta_deg, a, expect_a, alpha, expect_alpha);
        EXPECT_NEAR(a / expect_a, 1.0, 0.02) << theta_deg;
        EXPECT_NEAR(alpha / expect_alpha, 1.0, 0.02) << theta_deg;
    }
}

INSTANTIATE_TEST_SUITE_P(Backends, Friction, ::testing::ValuesIn(silo::test::all_backends()), silo::test::backend_name);
