// The contact law of touching sphere pairs, kLanes pairs at a time (engine/cpu/lanes.hpp): the
// shared touching_contact and torque_about of lanes, each lane a pair of the list, so each pair's
// result has the bits touching_contact gives it alone. Pairs of several owners fill the lanes
// (engine/cpu/sphere_block.hpp): one owner has about two touching pairs.
//
// The pairs' inputs are first copied into rows, one per component (the owner's and the partner's
// centre, velocity and angular velocity, the history), so that the lanes load whole rows; the
// results come back in rows too (SphereLaneRows).
#pragma once

#include <vector>

#include "engine/cpu/lanes.hpp"
#include "engine/physics/particle_contact.hpp"

namespace silo {

// A touching pair of the list: its slot, its owner and its partner (the owner's body is A).
struct TouchingPair {
    int slot, owner, partner;
};

// The rows of a block's pairs: for each group of kLanes pairs, one row of kLanes doubles per
// component (inputs, then results), the groups one after the other, so that pair u's component r
// lies at a constant offset from the start of u's column.
class SphereLaneRows {
public:
    enum Row {
        kOwnerX, kOwnerV = kOwnerX + 3, kOwnerOmega = kOwnerV + 3,
        kPartnerX = kOwnerOmega + 3, kPartnerV = kPartnerX + 3, kPartnerOmega = kPartnerV + 3,
        kHistory = kPartnerOmega + 3,  // in, and out updated
        kForce = kHistory + 3, kTorqueOwner = kForce + 3, kTorquePartner = kTorqueOwner + 3,
        kPoint = kTorquePartner + 3, kOverlap = kPoint + 3,
        kRows
    };
    static constexpr int kGroup = kRows * kLanes;  // doubles per group

    // Room for `pairs` pairs.
    void size_for(int pairs) { data_.assign(static_cast<std::size_t>((pairs + kLanes - 1) / kLanes) * kGroup, 0.0); }
    // Pair u's column: its component r at column(u)[r * kLanes]; for the first pair of a group,
    // the group's rows.
    SILO_HD_INLINE double* column(int u) { return data_.data() + (u / kLanes) * kGroup + u % kLanes; }

private:
    std::vector<double> data_;
};

// Pair u's vector in rows row, row + 1, row + 2 of its column, and a group's.
SILO_HD_INLINE void put3(double* col, int row, Vec3 a) {
    col[row * kLanes] = a.x;
    col[(row + 1) * kLanes] = a.y;
    col[(row + 2) * kLanes] = a.z;
}
SILO_HD_INLINE Vec3 get3(const double* col, int row) {
    return {col[row * kLanes], col[(row + 1) * kLanes], col[(row + 2) * kLanes]};
}
SILO_HD_INLINE Vec3T<Lanes> load3(const double* group, int row) {
    return {load_lanes(group + row * kLanes), load_lanes(group + (row + 1) * kLanes),
            load_lanes(group + (row + 2) * kLanes)};
}
SILO_HD_INLINE void store3(double* group, int row, Vec3T<Lanes> a) {
    store_lanes(group + row * kLanes, a.x);
    store_lanes(group + (row + 1) * kLanes, a.y);
    store_lanes(group + (row + 2) * kLanes, a.z);
}

// The pairs' inputs copied into the rows (u < pair_count), the last lanes' filled with pair 0's (their
// results are never read): `owner_body(k)` and `partner_body(k)` are particle k's body as the
// step's contact law sees it, in either role (one of them may be another chunk's copy).
template <class OwnerBodies, class PartnerBodies>
SILO_HD_INLINE void gather_sphere_pairs(const OwnerBodies& owner_body, const PartnerBodies& partner_body,
                                        const Vec3* history, const TouchingPair* pairs, int pair_count,
                                        SphereLaneRows& rows) {
    using R = SphereLaneRows;
    const int padded = (pair_count + kLanes - 1) / kLanes * kLanes;
    for (int u = 0; u < padded; ++u) {
        const TouchingPair& t = pairs[u < pair_count ? u : 0];
        const BodyState& a = owner_body(t.owner);
        const BodyState& b = partner_body(t.partner);
        double* col = rows.column(u);
        put3(col, R::kOwnerX, a.x);
        put3(col, R::kOwnerV, a.v);
        put3(col, R::kOwnerOmega, a.omega);
        put3(col, R::kPartnerX, b.x);
        put3(col, R::kPartnerV, b.v);
        put3(col, R::kPartnerOmega, b.omega);
        put3(col, R::kHistory, history[t.slot]);
    }
}

// The contact law of the pair_count gathered pairs, all of radius `radius` (one run), in lanes: for each,
// the force on the owner, the torques of both, the point, the overlap and the updated history.
SILO_HD_INLINE void sphere_contacts_in_lanes(const ContactParams& params, double radius, int pair_count, double dt,
                                             SphereLaneRows& rows) {
    using R = SphereLaneRows;
    for (int u = 0; u < pair_count; u += kLanes) {
        double* g = rows.column(u);
        BodyStateT<Lanes> a{}, b{};
        a.x = load3(g, R::kOwnerX);
        a.v = load3(g, R::kOwnerV);
        a.omega = load3(g, R::kOwnerOmega);
        a.radius = radius;
        b.x = load3(g, R::kPartnerX);
        b.v = load3(g, R::kPartnerV);
        b.omega = load3(g, R::kPartnerOmega);
        b.radius = radius;
        Vec3T<Lanes> h = load3(g, R::kHistory);
        const ContactOutcomeT<Lanes> o = touching_contact(params, a, b, sphere_approach(a, b), h, dt);
        store3(g, R::kHistory, h);
        store3(g, R::kForce, o.force_on_a);
        store3(g, R::kTorqueOwner, torque_about(a.x, o.point, o.force_on_a));
        store3(g, R::kTorquePartner, torque_about(b.x, o.point, -o.force_on_a));
        store3(g, R::kPoint, o.point);
        store_lanes(g + R::kOverlap * kLanes, o.overlap);
    }
}

// Room for the pairs of a block of owners, per thread: the owners' slots at most.
struct SphereBlockScratch {
    std::vector<TouchingPair> pairs;
    SphereLaneRows rows;
    void size_for(int slots) {
        pairs.resize(slots);
        rows.size_for(slots);
    }
};

}  // namespace silo
