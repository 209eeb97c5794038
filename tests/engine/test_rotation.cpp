// A free symmetric top (rod L/d = 3.3, no gravity, no contacts) against Euler's equations.
// Body frame (e1, e2, e3 = symmetry axis), I1 = I2 = I_perp, I3 = I_par:
//   I1 w1' = (I1 - I3) w2 w3,  I1 w2' = (I3 - I1) w3 w1,  w3 = const,
// so (w1, w2) turns about e3 at Omega_b = w3 (I3 - I1) / I1 (negative for a rod: I3 < I1).
// In space L is constant and the axis precesses about it at |L| / I1 at a fixed angle.
// Also: |L| and the kinetic energy 1/2 omega . L conserved, omega consistent with de/dt.
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "tests/engine/backend_param.hpp"
#include "tests/engine/least_squares.hpp"

using namespace silo;
using namespace silo::test;

namespace {

class Rotation : public ::testing::TestWithParam<std::string> {};

RunParams free_params() {
    RunParams rp = paper_params(ShapeKind::kSpherocylinder, 3.3);
    rp.gravity = {0.0, 0.0, 0.0};
    rp.silo.silo_radius = 100.0;
    rp.silo.orifice_radius = 0.0;
    rp.silo.bottom_omega = 0.0;
    return rp;
}

// Unwrapped angle sequence.
double unwrap(double prev_unwrapped, double prev_raw, double raw) {
    double d = raw - prev_raw;
    while (d > kPi) d -= 2 * kPi;
    while (d < -kPi) d += 2 * kPi;
    return prev_unwrapped + d;
}

struct Series {
    std::vector<double> t, body_angle, space_angle, w3, cone_cos, energy, lmag;
    std::vector<Vec3> L;
    double max_axis_rate_error = 0.0;  // |de/dt - omega x e| / |omega| (central difference)
};

Series spin(Backend& backend, double dt, std::int64_t steps, std::int64_t every) {
    const RunParams rp = free_params();
    const double I1 = rp.shape.inertia_perpendicular, I3 = rp.shape.inertia_parallel;
    SimState s = make_state(rp, 1, 0.15 * 2 * rp.shape.radius, dt);
    s.x[0] = {0.0, 0.0, 1.0};
    // A generic orientation and body angular velocity w = (30, -20, 50) rad/s.
    s.q[0] = normalized(Quat{0.9, 0.2, -0.3, 0.25});
    const Vec3 w_body{30.0, -20.0, 50.0};
    const Vec3 L_body{I1 * w_body.x, I1 * w_body.y, I3 * w_body.z};
    s.L[0] = rotate(s.q[0], L_body);
    refresh_derived(s);
    backend.upload(s);

    // Space frame around L: u1, u2 perpendicular to L.
    const Vec3 L0 = s.L[0];
    const Vec3 lhat = (1.0 / norm(L0)) * L0;
    Vec3 u1 = cross(lhat, Vec3{1, 0, 0});
    u1 = (1.0 / norm(u1)) * u1;
    const Vec3 u2 = cross(lhat, u1);

    Series out;
    double prev_body_raw = 0, prev_space_raw = 0;
    for (std::int64_t k = 0; k <= steps; k += every) {
        if (k > 0) {
            // Stop one step short to get the axis rate over the sample's last step.
            backend.advance(every - 1);
            backend.download(s);
            const Vec3 e_a = s.axis[0], w_a = s.omega[0];
            backend.advance(1);
            backend.download(s);
            const Vec3 e_b = s.axis[0], w_b = s.omega[0];
            const Vec3 rate = (1.0 / dt) * (e_b - e_a);
            const Vec3 mid = cross(0.5 * (w_a + w_b), 0.5 * (e_a + e_b));
            out.max_axis_rate_error =
                std::max(out.max_axis_rate_error, norm(rate - mid) / norm(w_b));
        }
        const Vec3 e = s.axis[0];
        const Vec3 w_b = rotate_inverse(s.q[0], s.omega[0]);
        const double body_raw = std::atan2(w_b.y, w_b.x);
        const Vec3 ep = e - dot(e, lhat) * lhat;
        const double space_raw = std::atan2(dot(ep, u2), dot(ep, u1));
        out.t.push_back(k * dt);
        out.body_angle.push_back(k == 0 ? body_raw : unwrap(out.body_angle.back(), prev_body_raw, body_raw));
        out.space_angle.push_back(k == 0 ? space_raw : unwrap(out.space_angle.back(), prev_space_raw, space_raw));
        prev_body_raw = body_raw;
        prev_space_raw = space_raw;
        out.w3.push_back(w_b.z);
        out.cone_cos.push_back(dot(e, lhat));
        out.energy.push_back(0.5 * dot(s.omega[0], s.L[0]));
        out.lmag.push_back(norm(s.L[0]));
        out.L.push_back(s.L[0]);
    }
    return out;
}

using silo::test::slope;

double max_rel_dev(const std::vector<double>& y) {
    double worst = 0;
    for (double v : y) worst = std::max(worst, std::fabs(v - y.front()) / std::fabs(y.front()));
    return worst;
}

}  // namespace

TEST_P(Rotation, FreeSymmetricTop) {
    SILO_BACKEND_OR_SKIP(backend, GetParam());
    const RunParams rp = free_params();
    const double I1 = rp.shape.inertia_perpendicular, I3 = rp.shape.inertia_parallel;
    for (double dt : {1e-6, 1e-4}) {
        const std::int64_t steps = dt < 1e-5 ? 100000 : 2000;  // 0.1 s and 0.2 s
        const Series sr = spin(*backend, dt, steps, steps / 100);
        const double w3 = sr.w3.front();
        const double omega_b = w3 * (I3 - I1) / I1;
        const double lmag = sr.lmag.front();
        const double omega_s = lmag / I1;
        const double body_rate = slope(sr.t, sr.body_angle);
        const double space_rate = slope(sr.t, sr.space_angle);
        double l_drift = 0;
        for (const Vec3& L : sr.L) l_drift = std::max(l_drift, norm(L - sr.L.front()) / lmag);
        std::printf("dt = %.0e s: body precession %.9f rad/s (Euler %.9f), space precession "
                    "%.9f rad/s (|L|/I_perp %.9f); max relative drift: L %.1e, energy %.1e, w3 "
                    "%.1e, cone angle cos %.1e; axis rate vs omega x e %.1e\n",
                    dt, body_rate, omega_b, space_rate, omega_s, l_drift, max_rel_dev(sr.energy),
                    max_rel_dev(sr.w3), max_rel_dev(sr.cone_cos), sr.max_axis_rate_error);
        EXPECT_LT(omega_b, 0.0);  // a rod: I3 < I1, (w1, w2) turns backwards about e3
        EXPECT_NEAR(body_rate / omega_b, 1.0, 1e-9) << "dt " << dt;
        EXPECT_NEAR(space_rate / omega_s, 1.0, 1e-9) << "dt " << dt;
        // L changes only by torques: none. The orientation is rounded once per step (one
        // quaternion product and normalisation), so quantities that depend on it (L . e, hence
        // w3, the cone angle and the energy) may drift by up to ~ steps * eps.
        const double rounding = static_cast<double>(steps) * std::numeric_limits<double>::epsilon();
        EXPECT_LE(l_drift, 1e-12) << "dt " << dt;
        EXPECT_LE(max_rel_dev(sr.energy), rounding) << "dt " << dt;
        EXPECT_LE(max_rel_dev(sr.w3), rounding) << "dt " << dt;
        EXPECT_LE(max_rel_dev(sr.cone_cos), rounding) << "dt " << dt;
        // Central difference over one step: error O((|omega| dt)^2).
        const double wdt = norm(Vec3{30, -20, 50}) * dt;
        EXPECT_LT(sr.max_axis_rate_error, 1.0 * wdt * wdt + 1e-8) << "dt " << dt;
        // The precession angles covered must be substantial for the rates to mean something.
        EXPECT_GT(std::fabs(sr.body_angle.back() - sr.body_angle.front()), 1.0);
        EXPECT_GT(std::fabs(sr.space_angle.back() - sr.space_angle.front()), 1.0);
    }
}

// A free sphere (I_par = I_perp) keeps its angular velocity and angular momentum. (Its
// orientation enters no force and the engine does not integrate it for spheres, so only omega
// and L are checked.)
TEST_P(Rotation, FreeSphereKeepsOmega) {
    SILO_BACKEND_OR_SKIP(backend, GetParam());
    RunParams rp = paper_params(ShapeKind::kSphere);
    rp.gravity = {0.0, 0.0, 0.0};
    rp.silo.silo_radius = 100.0;
    SimState s = make_state(rp, 1, 0.15 * 2 * rp.shape.radius);
    s.x[0] = {0.0, 0.0, 1.0};
    const double I = rp.shape.inertia_parallel;
    const Vec3 w{3.0, 4.0, 12.0};  // |w| = 13 rad/s
    s.L[0] = I * w;
    refresh_derived(s);
    backend->upload(s);
    backend->advance(100000);
    backend->download(s);
    EXPECT_NEAR(norm(s.omega[0] - w), 0.0, 1e-12 * 13.0);
    EXPECT_NEAR(norm(s.L[0] - I * w), 0.0, 1e-15 * I * 13.0);
    EXPECT_NEAR(norm(s.x[0] - Vec3{0.0, 0.0, 1.0}), 0.0, 1e-15);
}

// The small-angle sine and cosine of a time step's rotation (plain + and *, the same bits on
// every backend) against the C library's, over the whole range where the series is used: within
// 1 ulp, and equal where the library is exact (sin 0 = 0, cos 0 = 1, odd and even symmetry).
TEST(SmallAngle, SeriesSinCosAgreeWithTheLibraryToAnUlp) {
    int checked = 0;
    for (double h = -0.00999; h < 0.01; h += 1.37e-5) {
        double s, c;
        sin_cos(h, s, c);
        const double ulp_s = std::nextafter(std::fabs(std::sin(h)), 1.0) - std::fabs(std::sin(h));
        const double ulp_c = std::nextafter(std::cos(h), 2.0) - std::cos(h);
        ASSERT_LE(std::fabs(s - std::sin(h)), ulp_s) << "h = " << h;
        ASSERT_LE(std::fabs(c - std::cos(h)), ulp_c) << "h = " << h;
        double s2, c2;
        sin_cos(-h, s2, c2);
        ASSERT_EQ(s2, -s);
        ASSERT_EQ(c2, c);
        ++checked;
    }
    EXPECT_GT(checked, 1000);
    double s, c;
    sin_cos(0.0, s, c);
    EXPECT_EQ(s, 0.0);
    EXPECT_EQ(c, 1.0);
    sin_cos(0.5, s, c);  // beyond the series: the library's
    EXPECT_EQ(s, std::sin(0.5));
    EXPECT_EQ(c, std::cos(0.5));
}

TEST(CubeRoot, WithinTwoUlpOfTheExtendedPrecisionRootOverEveryMagnitude) {
    int checked = 0;
    double worst = 0.0;
    for (double x = 1e-300; x < 1e300; x *= 1.0137) {
        // The 80-bit library root, rounded: glibc's double cbrt itself is up to 3 ulp off.
        const double want = static_cast<double>(std::cbrt(static_cast<long double>(x)));
        const double ulp = std::nextafter(want, 2.0 * want) - want;
        worst = std::max(worst, std::fabs(silo::cube_root(x) - want) / ulp);
        ++checked;
    }
    EXPECT_GT(checked, 90000);
    EXPECT_LE(worst, 2.0);
    // Exact cubes come out exact; zero stays zero.
    EXPECT_EQ(silo::cube_root(8.0), 2.0);
    EXPECT_EQ(silo::cube_root(27.0), 3.0);
    EXPECT_EQ(silo::cube_root(1e-9), 1e-3);
    EXPECT_EQ(silo::cube_root(0.0), 0.0);
}

INSTANTIATE_TEST_SUITE_P(Backends, Rotation, ::testing::ValuesIn(silo::test::all_backends()), silo::test::backend_name);
