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

// Result of one contact, expressed for body A (the other side receives -force at the same
// point). The torques follow from the point: torque_about.
struct ContactOutcome {
    Vec3 force_on_a;
    Vec3 point;
    double overlap;  // > 0 when touching
};

SILO_HD ContactOutcome no_contact() { return {zero3(), zero3(), 0.0}; }

// The torque about a body's centre x of a force acting at `point`: torque_about(a.x, point, force)
// on body A, torque_about(b.x, point, -force) on body B. The backends store a contact's force and
// point and take the torques in the per-particle gather (a third fewer bytes per contact than
// storing both torques, and the same operations on the same values wherever it is computed).
SILO_HD Vec3 torque_about(Vec3 x, Vec3 point, Vec3 force) { return cross(point - x, force); }

}  // namespace silo
