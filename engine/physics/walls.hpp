// The silo's walls (PHYSICS.md, "Silo"): a static cylindrical side wall, a flat bottom at z = 0
// rotating about the axis with angular velocity Omega, and a central orifice of radius R_o whose
// rim is a circle. Against the plane and the inside of the cylinder the deepest point of a capsule
// is an end sphere, so each end gets its own contact; against the rim the closest point of the
// segment is found along it.
#pragma once

#include "engine/physics/body.hpp"
#include "engine/physics/contact_law.hpp"
#include "engine/physics/segment_geometry.hpp"

namespace silo {

struct SiloGeometry {
    double silo_radius;      // R_c
    double orifice_radius;   // R_o; 0 = closed bottom
    double bottom_omega;     // 2 pi f (rad/s)
};

// Contact slots per particle, each with its own tangential history.
enum WallSlot : int {
    kSideEnd0 = 0,
    kSideEnd1 = 1,
    kBottomEnd0 = 2,
    kBottomEnd1 = 3,
    kRim = 4,
    kWallSlots = 5
};

// Velocity of the rotating bottom's surface at point p: Omega e_z x p.
SILO_HD Vec3 bottom_velocity(double omega, Vec3 p) { return {-omega * p.y, omega * p.x, 0.0}; }

// Contact of the end sphere (centre p, radius r) of body a with a wall surface, given the unit
// normal n from the wall towards the particle, the overlap and the wall velocity at the point.
SILO_HD ContactOutcome sphere_wall_contact(const ContactParams& params, const BodyState& a, Vec3 p, Vec3 n,
                                           double overlap, double omega_wall, Vec3& history, double dt) {
    const Vec3 point = p - (a.radius - 0.5 * overlap) * n;
    const Vec3 v_rel = velocity_at(a, point) - bottom_velocity(omega_wall, point);
    const ContactForce f = contact_force(params, n, overlap, v_rel, history, dt);
    return {f.force, point, overlap};
}

// Side wall contact of end sphere p. The wall is at rest.
SILO_HD ContactOutcome side_wall_contact(const ContactParams& params, const SiloGeometry& geometry, const BodyState& a,
                                         Vec3 p, Vec3& history, double dt) {
    const double rho = sqrt(p.x * p.x + p.y * p.y);
    const double overlap = rho + a.radius - geometry.silo_radius;
    if (overlap <= 0.0 || rho <= 0.0) {
        history = zero3();
        return no_contact();
    }
    const Vec3 n{-p.x / rho, -p.y / rho, 0.0};
    return sphere_wall_contact(params, a, p, n, overlap, 0.0, history, dt);
}

// Contact of end sphere p with the bottom plate, a plate of zero thickness in the plane z = 0
// outside the orifice (rho >= R_o). An end over the plate is pushed up, an end under it (a rod
// leaving through the orifice at an angle can put its lower end there) is pushed down: the normal
// points from the plane to the centre and the overlap is r - |z|, so nothing is ever pushed
// through. Over the hole there is no plate; the rim contact covers the edge. A particle that has
// left still meets the plate from below.
SILO_HD ContactOutcome bottom_contact(const ContactParams& params, const SiloGeometry& geometry, const BodyState& a,
                                      Vec3 p, Vec3& history, double dt) {
    const double overlap = a.radius - fabs(p.z);
    const double rho2 = p.x * p.x + p.y * p.y;
    if (overlap <= 0.0 || rho2 < geometry.orifice_radius * geometry.orifice_radius) {
        history = zero3();
        return no_contact();
    }
    const Vec3 n{0.0, 0.0, p.z >= 0.0 ? 1.0 : -1.0};
    return sphere_wall_contact(params, a, p, n, overlap, geometry.bottom_omega, history, dt);
}

// End spheres of body a: a sphere (half_axis 0) has one, whose second end's slots stay untouched.
SILO_HD int end_spheres(const BodyState& a) { return a.half_axis > 0.0 ? 2 : 1; }

// The end sphere (0 or 1) of a side or bottom slot k, and its centre.
SILO_HD int end_of_slot(int k) { return k == kSideEnd0 || k == kBottomEnd0 ? 0 : 1; }
SILO_HD bool is_side_slot(int k) { return k == kSideEnd0 || k == kSideEnd1; }
SILO_HD Vec3 end_centre(const BodyState& a, int end) { return a.x + (end == 0 ? -a.half_axis : a.half_axis) * a.axis; }

// Whether the core from e0 to e1 (squared distances from the axis rho0_2, rho1_2) stays farther
// than `radius` from the rim circle by a bound alone: every rim point lies in the plane z = 0 at
// distance R from the axis, so a point is at least |z| and |rho - R| from it. A core wholly above
// or below the plane by more than the radius, or wholly inside the hole (rho is convex along it:
// largest at an end) by more than it, has no rim contact, which rim_contact would otherwise find
// only after its search along the core (two Newton solves). The margin of 1e-9 radius keeps the
// answer that of the search despite rounding.
SILO_HD bool core_clear_of_rim(Vec3 e0, Vec3 e1, double rho0_2, double rho1_2, double radius, double R) {
    const double clear = radius * (1.0 + 1e-9);
    if ((e0.z > clear && e1.z > clear) || (e0.z < -clear && e1.z < -clear)) return true;
    const double inner = R - clear;
    return inner > 0.0 && larger(rho0_2, rho1_2) < inner * inner;
}

// Whether rim_contact has to search along the core for its closest point to the rim: no where a
// bound already rules the contact out (closed bottom, centre out of reach, both ends over the
// plate, core_clear_of_rim). NaN searches: a blow-up must reach the sums.
SILO_HD bool rim_needs_search(const SiloGeometry& geometry, const BodyState& a) {
    const double R = geometry.orifice_radius;
    if (R <= 0.0) return false;
    // Every point of the core is within half_axis of the centre, and the distance to the circle
    // is 1-Lipschitz: a centre farther than half_axis + radius from the rim cannot touch it.
    const double reach = a.half_axis + a.radius;
    if (closest_rim_point(a.x, R).dist2 >= reach * reach) return false;
    // With both end-sphere centres beside the plate on one side (rho >= R, both z >= 0 or both
    // z < 0) the plate contacts of the ends cover the core (plate_covers: z is linear along it, so
    // one end is nearest the plane). Only rounding at the tie rho = R (a rod lying flat across the
    // rim: the closest point is right at the edge) could make the search count, adding a spurious
    // second support to the plate contacts of the two ends.
    const Vec3 e0 = end_centre(a, 0);
    const Vec3 e1 = end_centre(a, 1);
    const double R2 = R * R;
    const double rho0_2 = e0.x * e0.x + e0.y * e0.y;
    const double rho1_2 = e1.x * e1.x + e1.y * e1.y;
    const bool one_side = (e0.z >= 0.0) == (e1.z >= 0.0);
    const bool beside_plate = one_side && rho0_2 >= R2 && rho1_2 >= R2;
    return !(beside_plate || core_clear_of_rim(e0, e1, rho0_2, rho1_2, a.radius, R));
}

// Whether the plate contact of an end sphere already supports the core at its point p (beyond the
// rim radius): an end beside the plate (rho >= R) on p's side of the plane and no farther from it
// than p. The distance from a core point beside the plate to the plate is |z|, linear along the
// core, so it is smallest at an end or where the core crosses the cylinder rho = R; in the first
// case the end's plate contact is the contact, in the second the rim's closest point is.
SILO_HD bool plate_covers(const SiloGeometry& geometry, const BodyState& a, Vec3 p) {
    const double R2 = geometry.orifice_radius * geometry.orifice_radius;
    for (int e = 0; e < end_spheres(a); ++e) {
        const Vec3 q = end_centre(a, e);
        const bool same_side = (q.z >= 0.0) == (p.z >= 0.0);
        if (same_side && q.x * q.x + q.y * q.y >= R2 && fabs(q.z) <= fabs(p.z)) return true;
    }
    return false;
}

// Orifice rim contact: the closest point of the core segment to the rim circle, a circle in the
// plane z = 0, met from above, from below or from the hole's side. Counted where that point lies
// over the hole, or beyond the rim radius where no end's plate contact covers it (a rod threaded
// through the orifice, leaning on the edge from above or from below); otherwise the plate
// contact already supports the particle there, and counting the rim too would double the support.
SILO_HD_COLD ContactOutcome rim_contact(const ContactParams& params, const SiloGeometry& geometry, const BodyState& a,
                                        Vec3& history, double dt) {
    if (!rim_needs_search(geometry, a)) {
        history = zero3();
        return no_contact();
    }
    const double R = geometry.orifice_radius;
    const double s = closest_segment_param_to_rim(a.x, a.axis, a.half_axis, R);
    const Vec3 p = a.x + s * a.axis;
    const RimPoint rp = closest_rim_point(p, R);
    const double rho = sqrt(p.x * p.x + p.y * p.y);
    const bool counted = rho < R * (1.0 - 1e-9) || !plate_covers(geometry, a, p);
    if (!counted || rp.dist2 >= a.radius * a.radius) {
        history = zero3();
        return no_contact();
    }
    const double dist = sqrt(rp.dist2);
    const Vec3 n = dist > 0.0 ? (1.0 / dist) * (p - rp.q) : Vec3{0.0, 0.0, 1.0};
    return sphere_wall_contact(params, a, p, n, a.radius - dist, geometry.bottom_omega, history, dt);
}

// Wall slot k of body a (WallSlot).
SILO_HD ContactOutcome wall_slot_contact(const ContactParams& params, const SiloGeometry& geometry, const BodyState& a,
                                         int k, Vec3& history, double dt) {
    if (k == kRim) return rim_contact(params, geometry, a, history, dt);
    const int e = end_of_slot(k);
    if (e >= end_spheres(a)) return no_contact();
    const Vec3 p = end_centre(a, e);
    return is_side_slot(k) ? side_wall_contact(params, geometry, a, p, history, dt)
                           : bottom_contact(params, geometry, a, p, history, dt);
}

// Whether any wall slot of body a can touch: most particles of a packing touch no wall, and
// this bounding-sphere test spares them the contact geometry of all five slots.
SILO_HD bool beyond_every_wall(const SiloGeometry& geometry, const BodyState& a) {
    const double reach = a.half_axis + a.radius;
    const double rho = sqrt(a.x.x * a.x.x + a.x.y * a.x.y);
    return a.x.z > reach && rho + reach < geometry.silo_radius;
}

// Whether wall slot k of body a can touch its wall before any point of the body has moved more
// than `margin` (conservative: a slot it says no to has no contact until then). The GPU lists only
// those slots at each neighbour-list rebuild.
SILO_HD bool wall_slot_in_reach(const SiloGeometry& geometry, const BodyState& a, int k, double margin) {
    if (k == kRim) {
        if (geometry.orifice_radius <= 0.0) return false;
        const double reach = a.half_axis + a.radius + margin;  // the rim test of rim_contact, widened
        return closest_rim_point(a.x, geometry.orifice_radius).dist2 < reach * reach;
    }
    const int e = end_of_slot(k);
    if (e >= end_spheres(a)) return false;
    const Vec3 p = end_centre(a, e);
    if (is_side_slot(k)) return sqrt(p.x * p.x + p.y * p.y) + a.radius + margin > geometry.silo_radius;
    return fabs(p.z) < a.radius + margin;
}

}  // namespace silo
