// Every check of validation/ can fail: run with a deliberate fault in what the engine runs
// (Tamper: a wrong damping, stiffness, friction, inertia, gravity or wall speed; the expectation
// stays nominal), the rows that measure the faulted quantity report FAIL. Without such a test a
// check that compares nothing (a theory computed from the engine's own output, a tolerance too
// wide) would pass for ever. One thread on the CPU: the fault, not the backend, is under test.
#include "tests/common/expect_rows.hpp"
#include "validation/collisions.hpp"
#include "validation/free_rotation.hpp"
#include "validation/incline.hpp"
#include "validation/turntable.hpp"

using namespace silo;
using namespace silo::test;
using namespace silo::validation;

namespace {

Tamper damping(double factor) {
    return [factor](RunParams& rp) { rp.contact.gamma_n *= factor; };
}
Tamper stiffness(double factor) {
    return [factor](RunParams& rp) { rp.contact.kn *= factor; };
}
Tamper friction(double mu) {
    return [mu](RunParams& rp) { rp.contact.mu = mu; };
}
Tamper gravity(Vec3 g) {
    return [g](RunParams& rp) { rp.gravity = g; };
}

}  // namespace

TEST(ChecksCanFail, PairCollisionsWithWrongDampingStiffnessOrAnExternalForce) {
    auto b = make_cpu_backend(1);
    for (PairGeometry p : {PairGeometry::kSpheresHeadOn, PairGeometry::kRodsSideOn, PairGeometry::kRodsEndOn}) {
        const Rows damped = pair_collision(*b, p, damping(1.5));
        expect_fail(damped, ": e (linear");
        expect_fail(damped, ": e (clamped");
        const Rows stiff = pair_collision(*b, p, stiffness(1.2));
        expect_fail(stiff, "contact time (s, linear)");
        expect_fail(stiff, "contact time (s, clamped)");
        // A force from outside (gravity along and across the line of approach).
        const Rows pushed = pair_collision(*b, p, gravity({2.0, 0.0, -2.0}));
        expect_fail(pushed, "momentum error");
        expect_fail(pushed, "sideways v");
    }
}

TEST(ChecksCanFail, RestitutionAtTwoSpeedsWithWrongDamping) {
    auto b = make_cpu_backend(1);
    const Rows rows = restitution_independent_of_speed(*b, damping(0.5));
    expect_fail(rows, "0.1 m/s: e");
    expect_fail(rows, "4.0 m/s: e");
}

TEST(ChecksCanFail, WallBouncesWithWrongDampingStiffnessOrASidewaysForce) {
    auto b = make_cpu_backend(1);
    for (WallKind w : {WallKind::kSide, WallKind::kBottom}) {
        expect_fail(wall_bounce(*b, w, damping(1.5)), ": e (fixed wall");
        expect_fail(wall_bounce(*b, w, stiffness(1.2)), "steps in contact");
    }
    expect_fail(wall_bounce(*b, WallKind::kBottom, gravity({1.0, 0.0, 0.0})), "tangential v");
}

TEST(ChecksCanFail, RodStickingWithTooLittleFriction) {
    auto b = make_cpu_backend(1);
    const Rows rows = rod_sticks(*b, 25.0, friction(0.3));
    expect_fail(rows, "displacement");
    expect_fail(rows, "creep");
    expect_fail(rows, "|v| at 40 ms");
}

TEST(ChecksCanFail, RodSlidingWithWrongFriction) {
    auto b = make_cpu_backend(1);
    expect_fail(rod_slides(*b, 30.0, friction(0.45)), "a = g (sin - mu cos)");
}

TEST(ChecksCanFail, SphereRollingWithWrongInertiaOrTooLittleFriction) {
    auto b = make_cpu_backend(1);
    const Tamper heavy_inertia = [](RunParams& rp) {
        rp.shape.inertia_parallel *= 1.5;
        rp.shape.inertia_perpendicular *= 1.5;
    };
    expect_fail(sphere_rolls(*b, 30.0, heavy_inertia), "a = 5/7 g sin");
    // At 55 degrees rolling needs mu > 2/7 tan = 0.41.
    expect_fail(sphere_rolls(*b, 55.0, friction(0.2)), "slip velocity");
}

TEST(ChecksCanFail, SphereSlippingWithWrongFriction) {
    auto b = make_cpu_backend(1);
    const Rows rows = sphere_slips(*b, 65.0, friction(0.4));
    expect_fail(rows, "a = g (sin - mu cos)");
    expect_fail(rows, "alpha =");
}

TEST(ChecksCanFail, TurntableAtTheWrongSpeedOrWithWrongInertia) {
    auto b = make_cpu_backend(1);
    const Rows fast = sphere_on_turntable(*b, [](RunParams& rp) { rp.silo.bottom_omega *= 1.05; });
    expect_fail(fast, "v turns at 2/7 Omega");
    expect_fail(fast, "contact slip");
    // The circle follows from the angular momentum about the contact point (not from mu): a
    // sphere of another inertia ends on another circle than the ODE's.
    const Rows heavy = sphere_on_turntable(*b, [](RunParams& rp) {
        rp.shape.inertia_parallel *= 1.5;
        rp.shape.inertia_perpendicular *= 1.5;
    });
    expect_fail(heavy, "circle centre off the ODE");
    expect_fail(heavy, "circle radius off the ODE");
}

TEST(ChecksCanFail, SymmetricTopWithWrongInertia) {
    auto b = make_cpu_backend(1);
    const Tamper inertia = [](RunParams& rp) { rp.shape.inertia_perpendicular *= 1.0 + 1e-6; };
    const Rows rows = symmetric_top(*b, 1e-4, 2000, inertia);
    expect_fail(rows, "body precession");
    expect_fail(rows, "space precession");
}

TEST(ChecksCanFail, FreeSphereWithWrongInertiaOrGravity) {
    auto b = make_cpu_backend(1);
    expect_fail(free_sphere(*b, [](RunParams& rp) { rp.shape.inertia_parallel *= 1.01; rp.shape.inertia_perpendicular *= 1.01; }),
                "|omega - omega0|");
    expect_fail(free_sphere(*b, gravity({0.0, 0.0, -1e-9})), "|x - x0|");
}
