// Spherocylinder-spherocylinder contact: closest points of the two cores, overlap of the two
// swept spheres there, and the contact law applied at the contact point.
#pragma once

#include "engine/physics/body.hpp"
#include "engine/physics/contact_law.hpp"
#include "engine/physics/segment_geometry.hpp"

namespace silo {

// Callers always pass the lower-index particle as A, so that both sides of a pair are computed
// from identical inputs in identical order (deterministic, exact action-reaction).
SILO_HD ContactOutcome particle_contact(const ContactParams& c, const BodyState& a,
                                        const BodyState& b, Vec3& history, double dt) {
    const double reach = a.radius + b.radius;
    // Centres further apart than the two half axes plus the reach: no point of one core comes
    // within the reach of the other (a list with a skin holds many such pairs), so the segment
    // algebra is skipped.
    const double bound = reach + a.half_axis + b.half_axis;
    if (norm2(a.x - b.x) >= bound * bound) {
        history = zero3();
        return no_contact();
    }
    // Two spheres: the closest points are the centres (same result, without the segment algebra).
    const ClosestPoints cp = (a.half_axis == 0.0 && b.half_axis == 0.0)
                                 ? ClosestPoints{a.x, b.x}
                                 : closest_points_segments(a.x, a.axis, a.half_axis, b.x, b.axis, b.half_axis);
    const Vec3 sep = cp.p1 - cp.p2;
    const double dist2 = norm2(sep);
    if (dist2 >= reach * reach) {
        history = zero3();  // contact open: its history is dropped
        return no_contact();
    }
    const double dist = sqrt(dist2);
    // Coincident cores (unphysical, only after a blow-up): push apart along the centre line.
    Vec3 n;
    if (dist > 1e-12 * reach) {
        n = (1.0 / dist) * sep;
    } else {
        const Vec3 dc = a.x - b.x;
        const double l = norm(dc);
        n = l > 0.0 ? (1.0 / l) * dc : Vec3{0.0, 0.0, 1.0};
    }
    const double overlap = reach - dist;
    const Vec3 point = cp.p2 + (b.radius - 0.5 * overlap) * n;
    const Vec3 v_rel = velocity_at(a, point) - velocity_at(b, point);
    const ContactForce f = contact_force(c, n, overlap, v_rel, history, dt);
    ContactOutcome out;
    out.force_on_a = f.force;
    out.torque_on_a = cross(point - a.x, f.force);
    out.torque_on_b = cross(point - b.x, -f.force);
    out.point = point;
    out.overlap = overlap;
    return out;
}

}  // namespace silo
