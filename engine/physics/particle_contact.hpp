// Spherocylinder-spherocylinder contact: closest points of the two cores, overlap of the two
// swept spheres there, and the contact law applied at the contact point.
#pragma once

#include "engine/physics/body.hpp"
#include "engine/physics/contact_law.hpp"
#include "engine/physics/segment_geometry.hpp"

namespace silo {

// Where the two cores come closest, and whether the swept spheres overlap there (of doubles, or
// of lanes: engine/cpu/lanes.hpp).
template <class R>
struct ApproachT {
    ClosestPointsT<R> cp;
    R dist2 = 0.0;  // squared distance of the closest points
    R reach = 0.0;  // r_a + r_b
    MaskOf<R> touching{};  // also when the distance is NaN
};
using Approach = ApproachT<double>;

// Whether closest points dist2 (squared) apart lie within `reach` (r_a + r_b) of each other: the
// swept spheres overlap. NaN (a blow-up) counts as touching: it must reach the sums.
template <class R>
SILO_HD MaskOf<R> within_reach(R dist2, R reach) { return !(dist2 >= reach * reach); }

SILO_HD Approach closest_approach(const BodyState& a, const BodyState& b) {
    Approach approach;
    approach.reach = a.radius + b.radius;
    // Centres further apart than the two half axes plus the reach: no point of one core comes
    // within the reach of the other, so the segment algebra is skipped. (Few list pairs are: the
    // list build tests the cores' distance; 0.2 % of the slots of the settled 10k-rod packing.)
    const double bound = approach.reach + a.half_axis + b.half_axis;
    if (norm2(a.x - b.x) >= bound * bound) return approach;
    // Two spheres: the closest points are the centres (same result, without the segment algebra).
    approach.cp = (a.half_axis == 0.0 && b.half_axis == 0.0)
                      ? ClosestPoints{a.x, b.x}
                      : closest_points_segments(a.x, a.axis, a.half_axis, b.x, b.axis, b.half_axis);
    approach.dist2 = norm2(approach.cp.p1 - approach.cp.p2);
    approach.touching = within_reach(approach.dist2, approach.reach);
    return approach;
}

// The Approach closest_approach gives two spheres (half axes 0), without its early exit for
// bodies out of reach: the closest points are the centres.
template <class R>
SILO_HD ApproachT<R> sphere_approach(const BodyStateT<R>& a, const BodyStateT<R>& b) {
    ApproachT<R> approach;
    approach.reach = a.radius + b.radius;
    approach.cp = ClosestPointsT<R>{a.x, b.x};
    approach.dist2 = norm2(approach.cp.p1 - approach.cp.p2);
    approach.touching = within_reach(approach.dist2, approach.reach);
    return approach;
}

// The contact law at the closest `approach` of two touching bodies (approach.touching), history
// updated in place. Callers always pass the lower-index particle as A, so that both sides of a
// pair are computed from identical inputs in identical order (deterministic, exact
// action-reaction). Of doubles, or of lanes of touching pairs (each lane as one double).
template <class R>
SILO_HD_INLINE ContactOutcomeT<R> touching_contact(const ContactParams& params, const BodyStateT<R>& a,
                                                   const BodyStateT<R>& b, const ApproachT<R>& approach,
                                                   Vec3T<R>& history, double dt) {
    const Vec3T<R> sep = approach.cp.p1 - approach.cp.p2;
    const R reach = approach.reach;
    const R dist = sqrt(approach.dist2);
    Vec3T<R> n = (1.0 / dist) * sep;
    // Coincident cores (unphysical, only after a blow-up): push apart along the centre line.
    const MaskOf<R> apart = dist > 1e-12 * reach;
    if (!all_lanes(apart)) {
        const Vec3T<R> dc = a.x - b.x;
        const R l = norm(dc);
        n = choose(apart, n, choose(l > 0.0, (1.0 / l) * dc, Vec3T<R>{0.0, 0.0, 1.0}));
    }
    const R overlap = reach - dist;
    const Vec3T<R> point = approach.cp.p2 + (b.radius - 0.5 * overlap) * n;
    const Vec3T<R> v_rel = velocity_at(a, point) - velocity_at(b, point);
    const ContactForceT<R> f = contact_force(params, n, overlap, v_rel, history, dt);
    return {f.force, point, overlap};
}

// The contact of a and b (A the lower-index particle): the law where they touch; where they do
// not, no contact and the history dropped.
SILO_HD ContactOutcome particle_contact(const ContactParams& params, const BodyState& a, const BodyState& b,
                                        Vec3& history, double dt) {
    const Approach approach = closest_approach(a, b);
    if (!approach.touching) {
        history = zero3();  // contact open: its history is dropped
        return no_contact();
    }
    return touching_contact(params, a, b, approach, history, dt);
}

}  // namespace silo
