// Walls against independent expectations (the sphere rolling on the rotating bottom is a
// validation check, validation/turntable.hpp):
//  - a rod dropped flat (or slightly tilted) on the static bottom comes to rest flat on both end
//    spheres, each carrying m g / 2, without drift or spin;
//  - the side wall pushes radially inwards; a radial bounce restitutes the spring-dashpot value
//    for a particle against a fixed wall (m_eff = m);
//  - the orifice: a sphere over the hole falls freely through it (exit recorded at the crossing
//    time), one over the plate rests, one straddling the rim is pushed from the rim point
//    towards its centre, and a rod bridging a narrow orifice rests on the plate;
//  - the reach test by which the GPU lists wall slots never leaves out a slot that can touch
//    before the next list build.
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "tests/engine/backend_param.hpp"

using namespace silo;
using namespace silo::test;

namespace {

class Walls : public ::testing::TestWithParam<std::string> {};

constexpr double kG = 9.8;
constexpr double kMu = 0.5;

RunParams params(ShapeKind shape, double silo_radius, double orifice_radius, double omega) {
    RunParams rp = paper_params(shape);
    rp.silo.silo_radius = silo_radius;
    rp.silo.orifice_radius = orifice_radius;
    rp.silo.bottom_omega = omega;
    rp.gravity = {0.0, 0.0, -kG};
    return rp;
}

std::vector<ContactRecord> contacts_now(Backend& b) {
    b.advance(1);
    return b.contacts();
}

}  // namespace

// The sphere on the rotating bottom (a turntable), rolling at (2/7) Omega on the circle an
// independent ODE predicts, is validation::sphere_on_turntable: asserted on every backend by
// tests/validation/test_discharge_checks.cpp and printed by `silo selftest`.

// ------------------------------------------------------------------ rod dropped on the bottom

namespace {

struct Rest {
    Vec3 x, v, omega, axis;
    std::vector<ContactRecord> contacts;
};

Rest drop_rod(Backend& backend, const RunParams& rp, double height, double tilt, double settle) {
    const double r = rp.shape.radius;
    // Axis along x, tilted by `tilt` about y (the +x end lower for tilt > 0).
    const Quat q = axis_angle({0, 1, 0}, 0.5 * kPi + tilt);
    SimState s = one_particle(rp, {0.0, 0.0, r + height}, q);
    backend.upload(s);
    backend.advance(std::llround(settle / s.dt) - 1);
    Rest out;
    out.contacts = contacts_now(backend);
    backend.download(s);
    out.x = s.x[0];
    out.v = s.v[0];
    out.omega = s.omega[0];
    out.axis = s.axis[0];
    return out;
}

void check_rest_on_two_ends(const RunParams& rp, const Rest& rest, const char* what) {
    const double m = rp.shape.mass;
    int bottom = 0;
    double fz_sum = 0;
    Vec3 fh_sum{0, 0, 0};
    double max_fz_dev = 0, max_fh_ratio = 0;
    for (const ContactRecord& c : rest.contacts) {
        EXPECT_EQ(c.j, kWallBottom) << what;
        if (c.j != kWallBottom) continue;
        ++bottom;
        fz_sum += c.force.z;
        EXPECT_NEAR(c.force.z / (0.5 * m * kG), 1.0, 0.01) << what;
        // Static friction may hold a self-equilibrated tangential prestress after an impact, but
        // every contact must be inside its Coulomb cone.
        EXPECT_LE(std::hypot(c.force.x, c.force.y), kMu * c.force.z) << what;
        fh_sum += c.force;
        max_fz_dev = std::max(max_fz_dev, std::fabs(c.force.z / (0.5 * m * kG) - 1.0));
        max_fh_ratio = std::max(max_fh_ratio, std::hypot(c.force.x, c.force.y) / (kMu * c.force.z));
        // At an end: |x - x_c| = a / 2.
        EXPECT_NEAR(std::fabs(c.point.x - rest.x.x), rp.shape.half_axis, 1e-6) << what;
    }
    EXPECT_EQ(bottom, 2) << what;
    // At rest the horizontal forces balance.
    EXPECT_LT(std::hypot(fh_sum.x, fh_sum.y), 1e-6 * m * kG) << what;
    std::printf("%s: %d bottom contacts, F_z sum %.5f m g (each within %.1e of m g / 2), "
                "horizontal force per contact up to %.2e of mu F_n; axis_z %.1e, |v| %.1e m/s, "
                "|omega| %.1e rad/s, centre at (%.2e, %.2e)\n", what, bottom, fz_sum / (m * kG),
                max_fz_dev, max_fh_ratio, rest.axis.z, norm(rest.v), norm(rest.omega),
                rest.x.x, rest.x.y);
    EXPECT_LT(std::fabs(rest.axis.z), 1e-3) << what;
}

}  // namespace

TEST_P(Walls, RodDroppedFlatRestsOnBothEnds) {
    SILO_BACKEND_OR_SKIP(backend, GetParam());
    const RunParams rp = params(ShapeKind::kSpherocylinder, 100.0, 0.0, 0.0);
    const Rest rest = drop_rod(*backend, rp, 1e-4, 0.0, 0.15);
    check_rest_on_two_ends(rp, rest, "rod dropped flat from 0.1 mm");
    EXPECT_LT(std::hypot(rest.x.x, rest.x.y), 1e-5);  // no horizontal drift
    EXPECT_LT(norm(rest.omega), 1e-6);                // no spin-up
    EXPECT_LT(norm(rest.v), 1e-4);
}

TEST_P(Walls, RodDroppedTiltedComesToRestFlat) {
    SILO_BACKEND_OR_SKIP(backend, GetParam());
    const RunParams rp = params(ShapeKind::kSpherocylinder, 100.0, 0.0, 0.0);
    // One end 0.14 mm lower than the other.
    Rest rest = drop_rod(*backend, rp, 2e-4, 0.02, 0.2);
    check_rest_on_two_ends(rp, rest, "rod dropped tilted by 0.02 rad from 0.2 mm");
    EXPECT_LT(norm(rest.v), 1e-4);
    EXPECT_LT(norm(rest.omega), 1e-2);
    // At rest it stays put: no creep, no spin-up over another 50 ms.
    SimState s;
    backend->download(s);
    const Vec3 x0 = s.x[0];
    backend->advance(50000);
    backend->download(s);
    std::printf("tilted drop: moved %.2e m in the next 50 ms, |omega| %.1e rad/s\n",
                norm(s.x[0] - x0), norm(s.omega[0]));
    EXPECT_LT(norm(s.x[0] - x0), 1e-7);
    EXPECT_LT(norm(s.omega[0]), 1e-4);
    EXPECT_LT(std::fabs(s.axis[0].z), 1e-3);
}

// ------------------------------------------------------------------ side wall

TEST_P(Walls, SideWallPushesRadiallyInward) {
    SILO_BACKEND_OR_SKIP(backend, GetParam());
    RunParams rp = params(ShapeKind::kSphere, 0.095, 0.0, 0.0);
    rp.gravity = {0.0, 0.0, 0.0};
    const double r = rp.shape.radius;
    const double phi = 0.7, delta = 1e-5;
    const Vec3 out{std::cos(phi), std::sin(phi), 0.0};
    const double rho = rp.silo.silo_radius - r + delta;
    SimState s = one_particle(rp, {rho * out.x, rho * out.y, 0.5});
    backend->upload(s);
    const auto cs = contacts_now(*backend);
    ASSERT_EQ(cs.size(), 1u);
    EXPECT_EQ(cs[0].j, kWallSide);
    const Vec3 f = cs[0].force;
    EXPECT_GT(-dot(f, out) / norm(f), 1.0 - 1e-9);  // radially inward
    EXPECT_NEAR(norm(f) / (rp.contact.kn * delta), 1.0, 1e-3);
    // Contact point in the middle of the overlap: between the wall (R_c) and the sphere's far
    // side (R_c + delta).
    EXPECT_NEAR(std::hypot(cs[0].point.x, cs[0].point.y), rp.silo.silo_radius + 0.5 * delta, 1e-9);
}

TEST_P(Walls, SideWallRadialBounce) {
    SILO_BACKEND_OR_SKIP(backend, GetParam());
    RunParams rp = params(ShapeKind::kSphere, 0.095, 0.0, 0.0);
    rp.gravity = {0.0, 0.0, 0.0};
    const double r = rp.shape.radius, m = rp.shape.mass;
    const double phi = -2.3;
    const Vec3 out{std::cos(phi), std::sin(phi), 0.0};
    const double v0 = 0.5;
    const double rho0 = rp.silo.silo_radius - r - 2e-4;
    SimState s = one_particle(rp, {rho0 * out.x, rho0 * out.y, 0.5});
    s.v[0] = v0 * out;
    backend->upload(s);
    int steps_in_contact = 0;
    for (int k = 0; k < 5000; ++k) {
        backend->advance(1);
        const Diagnostics d = backend->diagnostics();
        if (d.max_overlap > 0) ++steps_in_contact;
    }
    backend->download(s);
    // Fixed wall: m_eff = m, zeta = gamma_n / (2 m), omega_d = sqrt(k / m - zeta^2).
    const double zeta = rp.contact.gamma_n / (2 * m);
    const double wd = std::sqrt(rp.contact.kn / m - zeta * zeta);
    const double e_wall = std::exp(-kPi * zeta / wd);
    const double tc = kPi / wd;
    const double e = -dot(s.v[0], out) / v0;
    const Vec3 tangential = s.v[0] - dot(s.v[0], out) * out;
    std::printf("side-wall bounce: e = %.5f (fixed-wall theory %.5f), contact %d steps (theory "
                "%.1f us), tangential velocity after %.1e m/s\n",
                e, e_wall, steps_in_contact, tc * 1e6, norm(tangential));
    EXPECT_NEAR(e / e_wall, 1.0, 0.01);
    EXPECT_NEAR(steps_in_contact * s.dt / tc, 1.0, 0.02);
    EXPECT_LT(norm(tangential), 1e-12);
}

// ------------------------------------------------------------------ orifice

TEST_P(Walls, SphereOverTheHoleFallsThrough) {
    SILO_BACKEND_OR_SKIP(backend, GetParam());
    const RunParams rp = params(ShapeKind::kSphere, 0.095, 0.03, 0.0);
    const double z0 = rp.shape.radius + 2e-3;
    const Vec3 x0{0.004, -0.003, z0};
    SimState s = one_particle(rp, x0);
    backend->upload(s);
    // Free fall: crosses z = 0 at sqrt(2 z0 / g); 40 ms is just past it.
    const std::int64_t steps = 40000;
    backend->advance(steps);
    backend->download(s);
    const double t = steps * s.dt;
    EXPECT_NEAR(s.x[0].z, z0 - 0.5 * kG * t * t, 1e-9);
    EXPECT_NEAR(s.x[0].x, x0.x, 1e-15);
    EXPECT_NEAR(s.x[0].y, x0.y, 1e-15);
    std::vector<std::int64_t> exit_step;
    std::vector<Vec3> exit_v;
    backend->exits(exit_step, exit_v);
    const double t_cross = std::sqrt(2 * z0 / kG);
    ASSERT_GE(exit_step[0], 0);
    EXPECT_NEAR(exit_step[0] * s.dt, t_cross, 1.01e-6);
    EXPECT_NEAR(exit_v[0].z, -kG * t_cross, 1e-5);
    // Far below it is removed.
    backend->advance(60000);
    EXPECT_EQ(backend->diagnostics().active, 0);
    EXPECT_EQ(backend->diagnostics().exited, 1);
}

TEST_P(Walls, SphereOverThePlateRests) {
    SILO_BACKEND_OR_SKIP(backend, GetParam());
    const RunParams rp = params(ShapeKind::kSphere, 0.095, 0.03, 0.0);
    const double r = rp.shape.radius, m = rp.shape.mass;
    const double overlap = m * kG / rp.contact.kn;
    // Centre over the plate but close to the edge: the plate supports it, the rim does not.
    for (double rho : {0.05, 0.03 + 0.3 * r}) {
        SimState s = one_particle(rp, {rho, 0.0, r - overlap});
        backend->upload(s);
        backend->advance(50000 - 1);
        const auto cs = contacts_now(*backend);
        backend->download(s);
        EXPECT_NEAR(s.x[0].z, r - overlap, 1e-9) << rho;
        EXPECT_NEAR(s.x[0].x, rho, 1e-9) << rho;
        std::vector<std::int64_t> exit_step;
        std::vector<Vec3> exit_v;
        backend->exits(exit_step, exit_v);
        EXPECT_EQ(exit_step[0], -1) << rho;
        ASSERT_EQ(cs.size(), 1u) << rho;
        EXPECT_EQ(cs[0].j, kWallBottom) << rho;
        EXPECT_NEAR(cs[0].force.z / (m * kG), 1.0, 1e-6) << rho;
    }
}

TEST_P(Walls, SphereStraddlingTheRimIsPushedFromTheRimPoint) {
    SILO_BACKEND_OR_SKIP(backend, GetParam());
    const double Ro = 0.03;
    const RunParams rp = params(ShapeKind::kSphere, 0.095, Ro, 0.0);
    const double r = rp.shape.radius;
    const double phi = 1.1, delta = 1e-5;
    const Vec3 radial{std::cos(phi), std::sin(phi), 0.0};
    // Centre over the hole, 0.3 r inside the rim, at distance r - delta from the rim point q.
    const double rho = Ro - 0.3 * r;
    const double z = std::sqrt((r - delta) * (r - delta) - 0.09 * r * r);
    const Vec3 x{rho * radial.x, rho * radial.y, z};
    const Vec3 q = Ro * radial;
    const Vec3 n = (1.0 / norm(x - q)) * (x - q);
    SimState s = one_particle(rp, x);
    backend->upload(s);
    const auto cs = contacts_now(*backend);
    ASSERT_EQ(cs.size(), 1u);
    EXPECT_EQ(cs[0].j, kWallRim);
    const Vec3 f = cs[0].force;
    EXPECT_GT(dot(f, n) / norm(f), 1.0 - 1e-9);  // from the rim point towards the centre
    EXPECT_GT(f.z, 0.0);                          // it supports the sphere
    EXPECT_NEAR(norm(f) / (rp.contact.kn * delta), 1.0, 1e-3);
    EXPECT_NEAR(norm(cs[0].point - (q - (0.5 * delta) * n)), 0.0, 1e-9);
    // A single edge cannot hold a sphere whose centre is not above it: released, it rolls over
    // the edge into the hole and leaves.
    SimState s2 = one_particle(rp, {rho * radial.x, rho * radial.y, std::sqrt(r * r - 0.09 * r * r)});
    backend->upload(s2);
    backend->advance(100000);
    std::vector<std::int64_t> exit_step;
    std::vector<Vec3> exit_v;
    backend->exits(exit_step, exit_v);
    EXPECT_GE(exit_step[0], 0);
    std::printf("straddling sphere released on the rim: left at %.1f ms\n", exit_step[0] * 1e-3);
}

TEST_P(Walls, RodBridgingNarrowOrificeRests) {
    SILO_BACKEND_OR_SKIP(backend, GetParam());
    // D = 10 mm: wider than the rod diameter (6.06 mm), shorter than its length (20 mm); the end
    // spheres' centres (at +-6.97 mm) are over the plate.
    const double Ro = 0.005;
    const RunParams rp = params(ShapeKind::kSpherocylinder, 0.095, Ro, 0.0);
    const double r = rp.shape.radius, m = rp.shape.mass;
    const double overlap = m * kG / (2 * rp.contact.kn);
    SimState s = one_particle(rp, {0.0, 0.0, r - overlap}, axis_angle({0, 1, 0}, 0.5 * kPi));
    backend->upload(s);
    backend->advance(50000 - 1);
    const auto cs = contacts_now(*backend);
    backend->download(s);
    double fz = 0;
    int bottom = 0, rim = 0;
    for (const ContactRecord& c : cs) {
        fz += c.force.z;
        bottom += c.j == kWallBottom;
        rim += c.j == kWallRim;
    }
    std::printf("rod bridging a 10 mm orifice: %d bottom and %d rim contacts, total F_z = %.5f m "
                "g, centre z - r = %.2e m\n", bottom, rim, fz / (m * kG), s.x[0].z - r);
    EXPECT_NEAR(fz / (m * kG), 1.0, 1e-3);
    EXPECT_EQ(bottom, 2);
    EXPECT_EQ(rim, 0);  // both ends over the plate: the plate carries it, the edge adds nothing
    EXPECT_LT(norm(s.omega[0]), 1e-6);
    EXPECT_LT(norm(s.v[0]), 1e-8);
    EXPECT_NEAR(s.x[0].z, r - overlap, 1e-7);
    EXPECT_LT(std::hypot(s.x[0].x, s.x[0].y), 1e-9);
    std::vector<std::int64_t> exit_step;
    std::vector<Vec3> exit_v;
    backend->exits(exit_step, exit_v);
    EXPECT_EQ(exit_step[0], -1);
    // Standing upright over the same hole it falls through.
    SimState up = one_particle(rp, {0.0, 0.0, rp.shape.half_axis + r + 1e-3});
    backend->upload(up);
    backend->advance(60000);  // the centre crosses z = 0 after 47 ms
    backend->exits(exit_step, exit_v);
    EXPECT_GE(exit_step[0], 0);
}

// A rod lying flat across the edge with one end over the hole and its centre over the plate,
// 2 mm from the edge: a lever resting on the edge and on its far end. Statics (torques about the
// centre, c = 2 mm from the edge, a/2 from the supported end): F_edge c = F_end a/2 and
// F_edge + F_end = m g, so F_edge = m g (a/2) / (a/2 + c), F_end = m g c / (a/2 + c).
TEST_P(Walls, RodLyingAcrossTheEdgeRestsOnEdgeAndEnd) {
    SILO_BACKEND_OR_SKIP(backend, GetParam());
    const double Ro = 0.03, c = 0.002;
    const RunParams rp = params(ShapeKind::kSpherocylinder, 0.095, Ro, 0.0);
    const double r = rp.shape.radius, m = rp.shape.mass, h = rp.shape.half_axis;
    SimState s = one_particle(rp, {Ro + c, 0.0, r - m * kG / (2 * rp.contact.kn)},
                     axis_angle({0, 1, 0}, 0.5 * kPi));
    backend->upload(s);
    backend->advance(100000 - 1);
    const auto cs = contacts_now(*backend);
    backend->download(s);
    double f_edge = 0, f_end = 0;
    int bottom = 0, rim = 0;
    for (const ContactRecord& k : cs) {
        if (k.j == kWallRim) {
            ++rim;
            f_edge += k.force.z;
            EXPECT_NEAR(k.point.x, Ro, 1e-6);
        }
        if (k.j == kWallBottom) {
            ++bottom;
            f_end += k.force.z;
            EXPECT_NEAR(k.point.x, Ro + c + h, 1e-6);
        }
    }
    const double expect_edge = h / (h + c), expect_end = c / (h + c);
    std::printf("rod across the edge: %d rim and %d bottom contacts, F_edge %.5f m g (statics "
                "%.5f), F_end %.5f m g (statics %.5f), |v| %.1e, |omega| %.1e, x moved %.1e m\n",
                rim, bottom, f_edge / (m * kG), expect_edge, f_end / (m * kG), expect_end,
                norm(s.v[0]), norm(s.omega[0]), s.x[0].x - (Ro + c));
    EXPECT_EQ(rim, 1);
    EXPECT_EQ(bottom, 1);
    EXPECT_NEAR(f_edge / (m * kG), expect_edge, 2e-3);
    EXPECT_NEAR(f_end / (m * kG), expect_end, 2e-3);
    EXPECT_LT(std::fabs(s.x[0].x - (Ro + c)), 1e-6);
    EXPECT_LT(norm(s.omega[0]), 1e-4);
}

INSTANTIATE_TEST_SUITE_P(Backends, Walls, ::testing::ValuesIn(silo::test::all_backends()), silo::test::backend_name);

// The GPU lists a wall slot only while wall_slot_in_reach says it may touch before any point of
// the particle has moved `margin` (engine/physics/walls.hpp); a slot it leaves out is set to no
// contact until the next list build. Checked here against the contact itself: random rods and
// spheres near the walls, the orifice and its rim, each slot said out of reach is moved rigidly
// (a translation and a turn, no point moving more than the margin) and must find no contact; and
// every slot touching now is in reach with no margin at all.
TEST(WallReach, SlotOutOfReachFindsNoContactWithinTheMargin) {
    const ContactParams c = paper_params(ShapeKind::kSpherocylinder).contact;
    const SiloGeometry g{0.04, 0.02, 2.0 * M_PI * 0.64};
    const double margin = 0.002;
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const auto unit = [&] {
        for (;;) {
            const Vec3 e{u(rng), u(rng), u(rng)};
            if (norm2(e) > 1e-4 && norm2(e) <= 1.0) return (1.0 / norm(e)) * e;
        }
    };
    int left_out = 0, near_misses = 0, touching = 0;
    for (double half_axis : {0.0069, 0.0}) {
        for (int trial = 0; trial < 4000; ++trial) {
            BodyState a{};
            const double rho = 0.045 * std::sqrt(0.5 * (u(rng) + 1.0)), phi = M_PI * u(rng);
            a.x = {rho * std::cos(phi), rho * std::sin(phi), 0.015 * u(rng) + 0.005};
            a.axis = unit();
            a.half_axis = half_axis;
            a.radius = 0.003;
            for (int k = 0; k < kWallSlots; ++k) {
                Vec3 history = zero3();
                if (wall_slot_contact(c, g, a, k, history, 1e-6).overlap > 0.0) {
                    ++touching;
                    EXPECT_TRUE(wall_slot_in_reach(g, a, k, 0.0)) << "slot " << k << " touching but out of reach";
                }
                if (wall_slot_in_reach(g, a, k, margin)) continue;
                ++left_out;
                bool near = false;
                for (int move = 0; move < 40; ++move) {
                    // Ends move at most |shift| + half_axis * angle <= margin.
                    BodyState b = a;
                    b.x = a.x + (0.5 * margin * std::fabs(u(rng))) * unit();
                    const Vec3 turn = unit();
                    const double angle = half_axis > 0.0 ? 0.5 * margin / half_axis * std::fabs(u(rng)) : 0.0;
                    const Vec3 w = cross(turn, a.axis);
                    b.axis = (1.0 / norm(a.axis + angle * w)) * (a.axis + angle * w);  // a turn of <= angle
                    Vec3 h = zero3();
                    const ContactOutcome o = wall_slot_contact(c, g, b, k, h, 1e-6);
                    EXPECT_EQ(o.overlap, 0.0) << "slot " << k << " left out but touching after a move within the margin";
                    // Near misses: the slot would touch with a margin three times larger.
                    near = near || wall_slot_in_reach(g, b, k, 3.0 * margin);
                }
                near_misses += near;
            }
        }
    }
    std::printf("wall reach: %d slots touching, %d left out (%d within three margins of their wall)\n", touching,
                left_out, near_misses);
    EXPECT_GT(touching, 500);
    EXPECT_GT(near_misses, 500);  // the test must probe the edge of the reach, not only far slots
}

// A rod (or sphere, half_axis 0) of radius 3 mm with its centre uniform in area within 35 mm of
// the silo's axis, |z| < z_range, and a uniformly random axis: the region around a 20 mm rim.
BodyState random_body_around_rim(std::mt19937_64& rng, double half_axis, double z_range) {
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    BodyState a{};
    const double rho = 0.035 * std::sqrt(0.5 * (u(rng) + 1.0)), phi = M_PI * u(rng);
    a.x = {rho * std::cos(phi), rho * std::sin(phi), z_range * u(rng)};
    for (;;) {
        const Vec3 e{u(rng), u(rng), u(rng)};
        if (norm2(e) < 1e-4 || norm2(e) > 1.0) continue;
        a.axis = (1.0 / norm(e)) * e;
        break;
    }
    a.half_axis = half_axis;
    a.radius = 0.003;
    return a;
}

// rim_contact skips its search along the core where core_clear_of_rim bounds the core away from
// the rim circle (engine/physics/walls.hpp). Checked against the distance itself, worked out here
// without the search: 2001 points along the core, each at distance sqrt((rho - R)^2 + z^2) from
// the circle. A core the bound clears must be farther than its radius at every sample; and the
// bound must clear most of the cores that are (else it saves nothing).
TEST(RimBound, CoreClearOfTheRimNeverTouchesIt) {
    std::mt19937_64 rng(11);
    const double R = 0.02, radius = 0.003;
    int cleared = 0, far = 0;
    for (double half_axis : {0.0069, 0.0025, 0.0}) {
        for (int trial = 0; trial < 20000; ++trial) {
            const BodyState a = random_body_around_rim(rng, half_axis, 0.02);
            const Vec3 x = a.x;
            const Vec3 e0 = x - half_axis * a.axis, e1 = x + half_axis * a.axis;
            double nearest = 1e300;
            for (int k = 0; k <= 2000; ++k) {
                const Vec3 p = e0 + (k / 2000.0) * (e1 - e0);
                const double dr = std::sqrt(p.x * p.x + p.y * p.y) - R;
                nearest = std::min(nearest, std::sqrt(dr * dr + p.z * p.z));
            }
            const bool clear = core_clear_of_rim(e0, e1, e0.x * e0.x + e0.y * e0.y, e1.x * e1.x + e1.y * e1.y, radius, R);
            if (clear) {
                ++cleared;
                EXPECT_GT(nearest, radius) << "cleared core at " << x.x << " " << x.y << " " << x.z;
            }
            far += nearest > radius;
        }
    }
    std::printf("rim bound: %d of %d cores farther than the radius from the rim cleared\n", cleared, far);
    EXPECT_GT(cleared, far / 2);
}

// rim_contact answers "no contact" without its search wherever rim_needs_search says no. The
// search itself (closest point of the core to the rim, counted within the radius over the hole
// or where no end's plate contact covers it) must then find no contact either: random rods and spheres around the rim, above, below and across
// the plane.
TEST(RimBound, NoSearchMeansTheSearchFindsNoContact) {
    std::mt19937_64 rng(5);
    const SiloGeometry g{0.04, 0.02, 0.0};
    const double radius = 0.003;
    int skipped = 0, searched = 0;
    for (double half_axis : {0.0069, 0.0}) {
        for (int trial = 0; trial < 20000; ++trial) {
            const BodyState a = random_body_around_rim(rng, half_axis, 0.012);
            if (rim_needs_search(g, a)) {
                ++searched;
                continue;
            }
            ++skipped;
            const double s = closest_segment_param_to_rim(a.x, a.axis, a.half_axis, g.orifice_radius);
            const Vec3 p = a.x + s * a.axis;
            const double rho_p = std::sqrt(p.x * p.x + p.y * p.y);
            const bool counted = rho_p < g.orifice_radius * (1.0 - 1e-9) || !plate_covers(g, a, p);
            EXPECT_FALSE(counted && closest_rim_point(p, g.orifice_radius).dist2 < radius * radius)
                << "skipped a rim contact at " << a.x.x << " " << a.x.y << " " << a.x.z;
        }
    }
    std::printf("rim search: %d skipped by the bounds, %d searched\n", skipped, searched);
    EXPECT_GT(searched, 1000);
    EXPECT_GT(skipped, 10000);
}
