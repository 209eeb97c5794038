// The bottom plate as a plate of zero thickness in z = 0 outside the orifice, met from both sides
// (PHYSICS.md, "Silo"), against independent expectations:
//  - an end sphere under the plate is pushed down, with the Hooke force k_n (r - |z|), at any
//    radius beyond the rim; over the plate it is pushed up with the same force;
//  - a sphere bouncing off the underside restitutes the fixed-wall spring-dashpot value, as one
//    bouncing off the top does;
//  - rods at several tilts passing the rim from above and from below (no gravity, static plate):
//    no end sphere beside the plate ever changes side, the core never crosses the plane beyond
//    the rim, and the kinetic energy never exceeds its initial value (a static, dissipative wall);
//  - a rod threaded through the orifice with its lower end under the plate is pushed down or
//    out, never up.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "tests/engine/backend_param.hpp"

using namespace silo;
using namespace silo::test;

namespace {

class BottomPlate : public ::testing::TestWithParam<std::string> {};

constexpr double kRo = 0.03;  // orifice radius

RunParams params(ShapeKind shape, double gravity) {
    RunParams rp = paper_params(shape);
    rp.silo.silo_radius = 0.095;
    rp.silo.orifice_radius = kRo;
    rp.silo.bottom_omega = 0.0;
    rp.gravity = {0.0, 0.0, -gravity};
    return rp;
}

double kinetic_energy(const SimState& s) {
    const RunParams& rp = s.runs[0];
    return 0.5 * rp.shape.mass * dot(s.v[0], s.v[0]) + 0.5 * dot(s.omega[0], s.L[0]);
}

double rho_of(Vec3 p) { return std::sqrt(p.x * p.x + p.y * p.y); }

Vec3 end_of(const SimState& s, int e) {
    const ShapeProperties& sh = s.runs[0].shape;
    return s.x[0] + (e == 0 ? -sh.half_axis : sh.half_axis) * s.axis[0];
}

// Fails the test where an end sphere beside the plate (beyond the rim by its radius, before and
// after) changed side of the plane, or where the core crosses the plane beyond the rim.
void expect_nothing_through(const Vec3 before[2], const Vec3 after[2], double r, const std::string& where) {
    for (int e = 0; e < 2; ++e) {
        const bool beside = rho_of(before[e]) > kRo + r && rho_of(after[e]) > kRo + r;
        EXPECT_FALSE(beside && (before[e].z > 0) != (after[e].z > 0)) << "end " << e << " crossed the plate: " << where;
    }
    if ((after[0].z > 0) != (after[1].z > 0)) {
        const double t = after[0].z / (after[0].z - after[1].z);
        const Vec3 cross = after[0] + t * (after[1] - after[0]);
        EXPECT_LT(rho_of(cross), kRo + 0.2 * r) << "the core crosses the plane beyond the rim: " << where;
    }
}

}  // namespace

TEST_P(BottomPlate, EndUnderThePlateIsPushedDownWithTheHookeForce) {
    const RunParams rp = params(ShapeKind::kSphere, 0.0);
    const double r = rp.shape.radius, delta = 2e-5;
    for (const double side : {-1.0, 1.0}) {
        for (const double rho : {kRo + 0.2 * r, kRo + r, kRo + 3 * r, 0.08}) {
            SILO_BACKEND_OR_SKIP(backend, GetParam());
            SimState s = one_particle(rp, {rho * std::cos(0.7), rho * std::sin(0.7), side * (r - delta)});
            backend->upload(s);
            backend->advance(1);
            double fz = 0.0;
            int plate = 0;
            for (const ContactRecord& k : backend->contacts()) {
                if (k.j != kWallBottom && k.j != kWallRim) continue;
                plate += k.j == kWallBottom;
                fz += k.force.z;
            }
            // After one step the sphere has moved by about F dt^2 / (2 m): the overlap is delta
            // to (omega_c dt)^2 / 2, about 5e-4 of itself.
            EXPECT_EQ(plate, 1) << "side " << side << " rho " << rho;
            EXPECT_NEAR(fz / (side * rp.contact.kn * delta), 1.0, 2e-3) << "side " << side << " rho " << rho;
        }
    }
}

TEST_P(BottomPlate, BounceOffTheUndersideRestitutesTheFixedWallValue) {
    const RunParams rp = params(ShapeKind::kSphere, 0.0);
    const double r = rp.shape.radius, m = rp.shape.mass, v0 = 0.3;
    const double zeta = rp.contact.gamma_n / (2 * m);
    const double e_wall = std::exp(-kPi * zeta / std::sqrt(rp.contact.kn / m - zeta * zeta));
    for (const double side : {-1.0, 1.0}) {
        SILO_BACKEND_OR_SKIP(backend, GetParam());
        SimState s = one_particle(rp, {0.05, 0.01, side * (r + 1e-4)});
        s.v[0] = {0.0, 0.0, -side * v0};
        backend->upload(s);
        backend->advance(3000);
        backend->download(s);
        const double e = side * s.v[0].z / v0;
        std::printf("bounce off the %s of the plate: e = %.5f (fixed-wall theory %.5f)\n",
                    side < 0 ? "underside" : "top", e, e_wall);
        EXPECT_NEAR(e / e_wall, 1.0, 0.01);
        EXPECT_GT(side * s.x[0].z, r);  // back on its own side, out of contact
    }
}

// Rods at several tilts thrown at the rim from above and from below, with no gravity and a static
// plate: whatever the contacts do (edge, plate, sliding into the hole), nothing crosses the plate.
TEST_P(BottomPlate, TiltedRodsPassingTheRimNeverCrossThePlate) {
    const RunParams rp = params(ShapeKind::kSpherocylinder, 0.0);
    const double r = rp.shape.radius, h = rp.shape.half_axis;
    int cases = 0, touched = 0;
    for (const double side : {-1.0, 1.0}) {
        for (const double tilt : {0.15, 0.5, 0.9, 1.3, -0.5, -1.1}) {
            for (const double offset : {-0.5, 0.0, 0.5}) {
                SILO_BACKEND_OR_SKIP(backend, GetParam());
                // Axis in the xz plane, tilt from the vertical; the centre starts beyond the
                // reach of the plate on the given side and moves towards it near the rim.
                const Quat q = axis_angle({0, 1, 0}, tilt);
                const double reach = h * std::fabs(std::cos(tilt)) + r;
                SimState s = one_particle(rp, {kRo + offset * h, 0.0, side * (reach + 1e-3)}, q);
                s.v[0] = {0.0, 0.0, -side * 0.4};
                backend->upload(s);
                backend->download(s);
                const double e0 = kinetic_energy(s);
                double e_max = e0;
                bool contact = false;
                for (int chunk = 0; chunk < 400; ++chunk) {
                    const Vec3 before[2] = {end_of(s, 0), end_of(s, 1)};
                    backend->advance(50);
                    backend->download(s);
                    contact = contact || backend->diagnostics().max_overlap > 0.0;
                    e_max = std::fmax(e_max, kinetic_energy(s));
                    const Vec3 after[2] = {end_of(s, 0), end_of(s, 1)};
                    char where[96];
                    std::snprintf(where, sizeof where, "side %g tilt %g offset %g chunk %d", side, tilt, offset, chunk);
                    expect_nothing_through(before, after, r, where);
                }
                ++cases;
                touched += contact;
                // Velocity Verlet's energy error in a contact is of order (omega_c dt)^2, under 1e-3.
                EXPECT_LE(e_max, e0 * (1 + 1e-3)) << "energy gained: side " << side << " tilt " << tilt;
            }
        }
    }
    std::printf("%d rods thrown at the rim, %d touched the plate or the rim\n", cases, touched);
    EXPECT_GE(touched, cases / 2);  // the throws do test the contacts
}

TEST_P(BottomPlate, RodThreadedThroughTheOrificeIsPushedDownOrOutNeverUp) {
    const RunParams rp = params(ShapeKind::kSpherocylinder, 9.8);
    const double r = rp.shape.radius, h = rp.shape.half_axis;
    for (const double tilt : {0.9, 1.2, 1.45}) {
        SILO_BACKEND_OR_SKIP(backend, GetParam());
        // The lower end under the plate beyond the rim, overlapping the underside by 1e-5 m, the
        // core through the hole (its upper end over the hole).
        const Quat q = axis_angle({0, 1, 0}, kPi - tilt);  // axis points down and out (+x)
        const Vec3 axis = body_axis(q);
        const Vec3 lower{kRo + 0.3 * r + 0.5 * r, 0.0, -(r - 1e-5)};
        const Vec3 centre = lower - h * axis;
        SimState s = one_particle(rp, centre, q);
        backend->upload(s);
        backend->advance(1);
        double fz_plate = 0.0;
        for (const ContactRecord& k : backend->contacts())
            if (k.j == kWallBottom) fz_plate += k.force.z;
        EXPECT_LT(fz_plate, 0.0) << "tilt " << tilt;
        for (int chunk = 0; chunk < 200; ++chunk) {
            const Vec3 before[2] = {end_of(s, 0), end_of(s, 1)};
            backend->advance(100);
            backend->download(s);
            const Vec3 after[2] = {end_of(s, 0), end_of(s, 1)};
            expect_nothing_through(before, after, r, "tilt " + std::to_string(tilt) + " chunk " + std::to_string(chunk));
        }
    }
}

INSTANTIATE_TEST_SUITE_P(Backends, BottomPlate, ::testing::ValuesIn(silo::test::all_backends()),
                         silo::test::backend_name);
