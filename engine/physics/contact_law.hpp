// Linear spring-dashpot contact with tangential history and Coulomb limit (PHYSICS.md,
// "Contact law"). One function serves particle-particle and particle-wall contacts.
#pragma once

#include "engine/physics/contact_params.hpp"
#include "engine/physics/hd.hpp"
#include "engine/physics/vec3.hpp"

namespace silo {

template <class R>
struct ContactForceT {
    Vec3T<R> force;  // on body A, acting at the contact point
    R normal_force;  // |F_n| after clamping (>= 0)
};
using ContactForce = ContactForceT<double>;

// n: unit normal pointing from body B towards body A (the direction A is pushed).
// overlap: delta_n > 0. v_rel: velocity of A minus velocity of B at the contact point.
// history: tangential spring elongation delta_t, updated in place (projected onto the current
// tangent plane, integrated with v_t, reset to the Coulomb-capped value when sliding).
// R is double, or lanes of contacts computed at once (engine/cpu/lanes.hpp): the conditions are
// choices, so every lane takes the operations one double would.
template <class R>
SILO_HD_INLINE ContactForceT<R> contact_force(const ContactParams& params, Vec3T<R> n, R overlap, Vec3T<R> v_rel,
                                              Vec3T<R>& history, double dt) {
    const R vn = dot(v_rel, n);  // > 0: separating, so d(delta_n)/dt = -vn
    R fn = params.kn * overlap - params.gamma_n * vn;
    fn = choose(fn < 0.0, R(0.0), fn);  // never attractive

    const Vec3T<R> vt = v_rel - vn * n;
    Vec3T<R> h = history - dot(history, n) * n;
    h += dt * vt;
    Vec3T<R> ft = -params.kt * h - params.gamma_t * vt;
    const R ft2 = norm2(ft);
    const R cap = params.mu * fn;
    const MaskOf<R> sliding = ft2 > cap * cap;
    if (any_lane(sliding)) {
        const Vec3T<R> capped = choose(ft2 > 0.0, (cap / sqrt(ft2)) * ft, Vec3T<R>{0.0, 0.0, 0.0});
        // Reset the spring so that -kt h - gamma_t vt equals the capped force.
        h = choose(sliding, (-1.0 / params.kt) * (capped + params.gamma_t * vt), h);
        ft = choose(sliding, capped, ft);
    }
    history = h;
    return {fn * n + ft, fn};
}

}  // namespace silo
