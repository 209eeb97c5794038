// Time integration: velocity Verlet for translation; for rotation a kick-rotate-kick splitting of
// the angular momentum in which the free-rotor step is the exact solution for a symmetric top
// (every spherocylinder is one). The free step conserves |L| and the rotational energy exactly, so
// a torque-free top precesses at the analytic rate for any dt.
#pragma once

#include "engine/physics/hd.hpp"
#include "engine/physics/vec3.hpp"

namespace silo {

// A symmetric top's principal moments and the inverses the step uses, divided once per particle-
// step (inertia_of) instead of in each formula: the same bits, since each inverse is the 1.0 / I
// that the formulas wrote before; a division is a long software sequence on the GPU.
struct Inertia {
    double parallel;
    double perpendicular;
    double inv_perpendicular;  // 1 / I_perp
    double spin_coefficient;   // 1 / I_par - 1 / I_perp
};

SILO_HD Inertia symmetric_top(double parallel, double perpendicular) {
    const double inv_perpendicular = 1.0 / perpendicular;
    return {parallel, perpendicular, inv_perpendicular, 1.0 / parallel - inv_perpendicular};
}

// Half kick: v += F/m * h, L += T * h (L is the space-frame angular momentum).
SILO_HD void half_kick(Vec3& v, Vec3& L, Vec3 F, Vec3 T, double inv_mass, double half_dt) {
    v += (inv_mass * half_dt) * F;
    L += half_dt * T;
}

// Exact free motion of a symmetric top for a time dt:
//   q(t) = Rot(L^, |L| t / I_perp) * q(0) * Rot(e_z body, (L.e)(1/I_par - 1/I_perp) t).
SILO_HD Quat free_rotation(Quat q, Vec3 L, Inertia I, double dt) {
    const double lmag = norm(L);
    if (lmag > 0.0) {
        const Vec3 e = body_axis(q);
        const double spin_rate = dot(L, e) * I.spin_coefficient;
        const Quat q_space = axis_angle((1.0 / lmag) * L, lmag * dt / I.perpendicular);
        const Quat q_body = axis_angle(Vec3{0.0, 0.0, 1.0}, spin_rate * dt);
        q = q_space * q * q_body;
    }
    return normalized(q);
}

SILO_HD void drift(Vec3& x, Quat& q, Vec3 v, Vec3 L, Inertia I, double dt) {
    x += dt * v;
    q = free_rotation(q, L, I, dt);
}

// omega = L / I_perp + (L.e)(1/I_par - 1/I_perp) e  (space frame).
SILO_HD Vec3 angular_velocity(Vec3 e, Vec3 L, Inertia I) {
    return I.inv_perpendicular * L + (dot(L, e) * I.spin_coefficient) * e;
}

SILO_HD double rotational_energy(Vec3 e, Vec3 L, Inertia I) {
    const double lpar = dot(L, e);
    const Vec3 lperp = L - lpar * e;
    return 0.5 * (lpar * lpar / I.parallel + norm2(lperp) / I.perpendicular);
}

}  // namespace silo
