// What a contact needs to know about one body at the current instant.
#pragma once

#include "engine/physics/vec3.hpp"

namespace silo {

struct BodyState {
    Vec3 x;      // centre of mass
    Vec3 axis;   // unit symmetry axis (space frame)
    Vec3 v;      // velocity of the centre
    Vec3 omega;  // angular velocity (space frame)
    double half_axis;  // a / 2
    double radius;     // d / 2
};

SILO_HD Vec3 velocity_at(const BodyState& b, Vec3 p) { return b.v + cross(b.omega, p - b.x); }

// Result of one contact, expressed for body A (the other side receives -force).
struct ContactOutcome {
    Vec3 force_on_a;
    Vec3 torque_on_a;
    Vec3 torque_on_b;  // zero for walls
    Vec3 point;
    double overlap;  // > 0 when touching
};

SILO_HD ContactOutcome no_contact() {
    return {zero3(), zero3(), zero3(), zero3(), 0.0};
}

}  // namespace silo
