// What a contact needs to know about one body at the current instant.
#pragma once

#include "engine/physics/vec3.hpp"

namespace silo {

// Of doubles (BodyState), or of lanes (several bodies at once, engine/cpu/lanes.hpp).
template <class R>
struct BodyStateT {
    Vec3T<R> x;      // centre of mass
    Vec3T<R> axis;   // unit symmetry axis (space frame)
    Vec3T<R> v;      // velocity of the centre
    Vec3T<R> omega;  // angular velocity (space frame)
    R half_axis;     // a / 2
    R radius;        // d / 2
};
using BodyState = BodyStateT<double>;

template <class R>
SILO_HD Vec3T<R> velocity_at(const BodyStateT<R>& b, Vec3T<R> p) { return b.v + cross(b.omega, p - b.x); }

// Result of one contact, expressed for body A (the other side receives -force at the same
// point). The torques follow from the point: torque_about.
template <class R>
struct ContactOutcomeT {
    Vec3T<R> force_on_a;
    Vec3T<R> point;
    R overlap;  // > 0 when touching
};
using ContactOutcome = ContactOutcomeT<double>;

SILO_HD ContactOutcome no_contact() { return {zero3(), zero3(), 0.0}; }

// The torque about a body's centre x of a force acting at `point`: torque_about(a.x, point, force)
// on body A, torque_about(b.x, point, -force) on body B. The backends store a contact's force and
// point and take the torques in the per-particle gather (a third fewer bytes per contact than
// storing both torques, and the same operations on the same values wherever it is computed).
template <class R>
SILO_HD Vec3T<R> torque_about(Vec3T<R> x, Vec3T<R> point, Vec3T<R> force) { return cross(point - x, force); }

}  // namespace silo
