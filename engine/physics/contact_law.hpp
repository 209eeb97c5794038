// Linear spring-dashpot contact with tangential history and Coulomb limit (PHYSICS.md,
// "Contact law"). One function serves particle-particle and particle-wall contacts.
#pragma once

#include "engine/physics/contact_params.hpp"
#include "engine/physics/hd.hpp"
#include "engine/physics/vec3.hpp"

namespace silo {

struct ContactForce {
    Vec3 force;   // on body A, acting at the contact point
    double normal_force;  // |F_n| after clamping (>= 0)
};

// n: unit normal pointing from body B towards body A (the direction A is pushed).
// overlap: delta_n > 0. v_rel: velocity of A minus velocity of B at the contact point.
// history: tangential spring elongation delta_t, updated in place (projected onto the current
// tangent plane, integrated with v_t, reset to the Coulomb-capped value when sliding).
SILO_HD ContactForce contact_force(const ContactParams& c, Vec3 n, double overlap, Vec3 v_rel,
                                   Vec3& history, double dt) {
    const double vn = dot(v_rel, n);  // > 0: separating, so d(delta_n)/dt = -vn
    double fn = c.kn * overlap - c.gamma_n * vn;
    if (fn < 0.0) fn = 0.0;  // never attractive

    const Vec3 vt = v_rel - vn * n;
    Vec3 h = history - dot(history, n) * n;
    h += dt * vt;
    Vec3 ft = -c.kt * h - c.gamma_t * vt;
    const double ft2 = norm2(ft);
    const double cap = c.mu * fn;
    if (ft2 > cap * cap) {
        ft = ft2 > 0.0 ? (cap / sqrt(ft2)) * ft : zero3();
        // Reset the spring so that -kt h - gamma_t vt equals the capped force.
        h = (-1.0 / c.kt) * (ft + c.gamma_t * vt);
    }
    history = h;
    return {fn * n + ft, fn};
}

}  // namespace silo
