// Binary collisions against the linear spring-dashpot theory (PHYSICS.md, "Contact law"):
// restitution e = exp(-pi zeta / omega_d), contact time pi / omega_d, with
// omega_d = sqrt(k_n / m_eff - zeta^2), zeta = gamma_n / (2 m_eff); m_eff = m / 2 for two equal
// free particles in a central contact (head-on spheres, rods side-on and end-on), m_eff = m
// against a wall. No gravity, walls far away unless the wall is the partner.
//
// The clamp F_n >= 0 ends the force a little before the overlap closes; for e = 0.9 that raises
// e by 0.2 % and changes the duration of overlap by < 0.01 %, inside the tolerances against the
// plain theory (1 %, 2 %); the clamped theory is checked too, more tightly.
#pragma once

#include "engine/core/backend.hpp"
#include "validation/check_row.hpp"

namespace silo::validation {

struct CollisionTheory {
    double restitution;
    double contact_time;
};

// The damped half period, without the clamp.
CollisionTheory linear_theory(const ContactParams& params, double meff);
// With the clamp: the force ends where k delta + gamma delta' = 0, then free flight until the
// overlap closes.
CollisionTheory clamped_theory(const ContactParams& params, double meff);

enum class PairGeometry {
    kSpheresHeadOn,  // spheres on the x axis, approaching along it
    kRodsSideOn,     // rods with parallel axes along y, approaching along x
    kRodsEndOn,      // rods with collinear axes along x, approaching along x
};

// e, contact time (against both theories), steps in contact, momentum, and no spin or sideways
// motion from a central contact.
Rows pair_collision(Backend& backend, PairGeometry geometry, const Tamper& tamper = {});

// A linear contact restitutes the same e at every speed: head-on spheres at 0.1 and 4 m/s.
Rows restitution_independent_of_speed(Backend& backend, const Tamper& tamper = {});

enum class WallKind {
    kSide,    // radial bounce off the cylinder
    kBottom,  // vertical bounce on the (closed, static) bottom from above
};

// A sphere bouncing off a fixed wall: e and contact time of m_eff = m, no tangential velocity.
Rows wall_bounce(Backend& backend, WallKind wall, const Tamper& tamper = {});

}  // namespace silo::validation
