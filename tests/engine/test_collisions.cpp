// Binary collisions of two free, equal particles (no gravity, far from every wall), against the
// linear spring-dashpot theory of PHYSICS.md:
//   restitution e = exp(-pi zeta / omega_d) = 0.9, contact time pi / omega_d, with
//   m_eff = m / 2, omega_d = sqrt(k_n / m_eff - zeta^2), zeta = gamma_n / (2 m_eff),
// for head-on spheres and for equal rods side-on (parallel axes, approach perpendicular to them)
// and end-on (collinear axes, approach along them); in both rod geometries the contact is
// central, so m_eff = m / 2 again. Total momentum must be conserved to rounding.
//
// The clamp F_n >= 0 ends the force a little before the overlap closes; for e = 0.9 that raises
// e by 0.2 % and changes the duration of overlap by < 0.01 %, well inside the 1 % and 2 %
// tolerances (see `clamped_theory` below, which is also checked, more tightly).
#include <cmath>
#include <cstdio>

#include "tests/engine/backend_param.hpp"

using namespace silo;
using namespace silo::test;

namespace {

class Collisions : public ::testing::TestWithParam<std::string> {};

struct Theory {
    double restitution;
    double contact_time;
};

// Undamped-clamp theory: the damped half period.
Theory linear_theory(const RunParams& rp) {
    const double meff = 0.5 * rp.shape.mass;
    const double zeta = rp.contact.gamma_n / (2 * meff);
    const double wd = std::sqrt(rp.contact.kn / meff - zeta * zeta);
    return {std::exp(-zeta * kPi / wd), kPi / wd};
}

// With the clamp: delta(t) = v0/wd e^{-zeta t} sin(wd t) until k delta + gamma delta' = 0, i.e.
// tan(wd t1) = -2 zeta wd / (w0^2 - 2 zeta^2); then free flight at the velocity of t1 until the
// overlap closes.
Theory clamped_theory(const RunParams& rp) {
    const double meff = 0.5 * rp.shape.mass;
    const double zeta = rp.contact.gamma_n / (2 * meff);
    const double w02 = rp.contact.kn / meff;
    const double wd = std::sqrt(w02 - zeta * zeta);
    const double t1 = (kPi - std::atan(2 * zeta * wd / (w02 - 2 * zeta * zeta))) / wd;
    // Per unit approach speed v0 = 1.
    const double delta1 = std::exp(-zeta * t1) * std::sin(wd * t1) / wd;
    const double rate1 = std::exp(-zeta * t1) * (std::cos(wd * t1) - zeta / wd * std::sin(wd * t1));
    return {-rate1, t1 + delta1 / -rate1};
}

struct Measured {
    double restitution;
    double contact_time;       // from the overlap, interpolated to its zero crossings
    int contact_steps;         // steps with Diagnostics.pair_contacts > 0
    double momentum_error;     // largest |P(t) - P(0)| / (m (|v0| + |v1|)) over the run
    double max_angular_speed;  // rad/s, largest |omega| of either particle
    double max_lateral_speed;  // m/s, velocity components off the line of approach
};

// Two particles on the x axis, 0 left, 1 right, approaching along x. `reach` is the centre
// distance at first touch (2 r for spheres and side-on rods, a + 2 r end-on), so the overlap is
// reach - (x1 - x0).
Measured collide(Backend& backend, const RunParams& rp, Quat q, double reach, double v0, double v1) {
    const double gap = 0.4e-3;  // initial surface gap (m)
    SimState s = make_state(rp, 2, 0.15 * 2 * rp.shape.radius);
    const double z = 1.0;  // far above the bottom
    s.x[0] = {-0.5 * (reach + gap), 0.0, z};
    s.x[1] = {0.5 * (reach + gap), 0.0, z};
    s.q[0] = s.q[1] = q;
    s.v[0] = {v0, 0.0, 0.0};
    s.v[1] = {v1, 0.0, 0.0};
    refresh_derived(s);
    backend.upload(s);

    const double m = rp.shape.mass;
    const double p_scale = m * (std::fabs(v0) + std::fabs(v1));
    const double p0 = m * (v0 + v1);
    const double dt = s.dt;
    Measured out{0, 0, 0, 0, 0, 0};
    double prev_overlap = reach - (s.x[1].x - s.x[0].x);
    double t_in = -1, t_out = -1;
    const std::int64_t max_steps = 20000;
    for (std::int64_t k = 1; k <= max_steps; ++k) {
        backend.advance(1);
        const Diagnostics d = backend.diagnostics();
        backend.download(s);
        if (d.pair_contacts > 0) ++out.contact_steps;
        const double overlap = reach - (s.x[1].x - s.x[0].x);
        if (prev_overlap <= 0 && overlap > 0 && t_in < 0)
            t_in = dt * ((k - 1) + prev_overlap / (prev_overlap - overlap));
        if (prev_overlap > 0 && overlap <= 0 && t_out < 0)
            t_out = dt * ((k - 1) + prev_overlap / (prev_overlap - overlap));
        prev_overlap = overlap;
        const double p = m * (s.v[0].x + s.v[1].x);
        out.momentum_error = std::max(out.momentum_error, std::fabs(p - p0) / p_scale);
        for (int i = 0; i < 2; ++i) {
            out.max_angular_speed = std::max(out.max_angular_speed, norm(s.omega[i]));
            out.max_lateral_speed =
                std::max(out.max_lateral_speed, std::hypot(s.v[i].y, s.v[i].z));
        }
        // Done once separated by a margin.
        if (t_out > 0 && overlap < -0.2e-3) break;
    }
    EXPECT_GT(t_in, 0) << "never touched";
    EXPECT_GT(t_out, 0) << "never separated";
    out.contact_time = t_out - t_in;
    out.restitution = (s.v[1].x - s.v[0].x) / (v0 - v1);
    return out;
}

void check(const char* what, const RunParams& rp, const Measured& m) {
    const Theory lin = linear_theory(rp);
    const Theory cl = clamped_theory(rp);
    std::printf("%s: e = %.5f (theory %.5f, clamped %.5f), contact %.3f us (theory %.3f, "
                "clamped %.3f; %d steps with pair_contacts > 0), momentum error %.1e, "
                "|omega| max %.1e rad/s, lateral v max %.1e m/s\n",
                what, m.restitution, lin.restitution, cl.restitution, m.contact_time * 1e6,
                lin.contact_time * 1e6, cl.contact_time * 1e6, m.contact_steps,
                m.momentum_error, m.max_angular_speed, m.max_lateral_speed);
    EXPECT_NEAR(lin.restitution, 0.9, 1e-12);
    // The brief's tolerances against the plain linear theory...
    EXPECT_NEAR(m.restitution / lin.restitution, 1.0, 0.01) << what;
    EXPECT_NEAR(m.contact_time / lin.contact_time, 1.0, 0.02) << what;
    // ...and the clamped theory more tightly (time discretisation only; dt = 1e-6 s).
    EXPECT_NEAR(m.restitution / cl.restitution, 1.0, 2e-3) << what;
    EXPECT_NEAR(m.contact_time / cl.contact_time, 1.0, 5e-3) << what;
    // Step count agrees with the interpolated duration to a step.
    EXPECT_NEAR(m.contact_steps * 1e-6, m.contact_time, 1.01e-6) << what;
    EXPECT_LE(m.momentum_error, 1e-12) << what;
    // Central contacts: no spin, no sideways motion.
    EXPECT_LT(m.max_angular_speed, 1e-6) << what;
    EXPECT_LT(m.max_lateral_speed, 1e-12) << what;
}

RunParams free_params(ShapeKind shape) {
    RunParams rp = paper_params(shape);
    rp.gravity = {0.0, 0.0, 0.0};
    rp.silo.silo_radius = 100.0;
    rp.silo.orifice_radius = 0.0;
    rp.silo.bottom_omega = 0.0;
    return rp;
}

}  // namespace

TEST_P(Collisions, HeadOnSpheres) {
    SILO_BACKEND_OR_SKIP(backend, GetParam());
    const RunParams rp = free_params(ShapeKind::kSphere);
    // Unequal speeds, so that total momentum is not trivially zero.
    const Measured m = collide(*backend, rp, Quat{1, 0, 0, 0}, 2 * rp.shape.radius, 0.7, -0.3);
    check("sphere head-on", rp, m);
}

TEST_P(Collisions, RodsSideOn) {
    SILO_BACKEND_OR_SKIP(backend, GetParam());
    const RunParams rp = free_params(ShapeKind::kSpherocylinder);
    // Axes along y (body z rotated by -90 degrees about x), approach along x.
    const Quat q = axis_angle({1, 0, 0}, -0.5 * kPi);
    ASSERT_NEAR(body_axis(q).y, 1.0, 1e-15);
    const Measured m = collide(*backend, rp, q, 2 * rp.shape.radius, 0.6, -0.4);
    check("rods side-on", rp, m);
}

TEST_P(Collisions, RodsEndOn) {
    SILO_BACKEND_OR_SKIP(backend, GetParam());
    const RunParams rp = free_params(ShapeKind::kSpherocylinder);
    // Axes along x (body z rotated by +90 degrees about y), approach along x.
    const Quat q = axis_angle({0, 1, 0}, 0.5 * kPi);
    ASSERT_NEAR(body_axis(q).x, 1.0, 1e-15);
    const double reach = 2 * rp.shape.half_axis + 2 * rp.shape.radius;
    const Measured m = collide(*backend, rp, q, reach, 0.55, -0.45);
    check("rods end-on", rp, m);
}

// Slow and fast impacts: a linear contact restitutes the same e at every speed.
TEST_P(Collisions, RestitutionIndependentOfSpeed) {
    SILO_BACKEND_OR_SKIP(backend, GetParam());
    const RunParams rp = free_params(ShapeKind::kSphere);
    for (double v : {0.05, 2.0}) {
        const Measured m = collide(*backend, rp, Quat{1, 0, 0, 0}, 2 * rp.shape.radius, v, -v);
        const Theory cl = clamped_theory(rp);
        std::printf("sphere head-on at %.2f m/s: e = %.5f, contact %.3f us\n", 2 * v, m.restitution,
                    m.contact_time * 1e6);
        EXPECT_NEAR(m.restitution / cl.restitution, 1.0, 2e-3) << "v = " << v;
        EXPECT_NEAR(m.contact_time / cl.contact_time, 1.0, 5e-3) << "v = " << v;
    }
}

INSTANTIATE_TEST_SUITE_P(Backends, Collisions, ::testing::ValuesIn(silo::test::all_backends()), silo::test::backend_name);
