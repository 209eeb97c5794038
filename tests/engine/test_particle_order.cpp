// Renumbering the particles of a state (engine/protocols/particle_order.hpp): the order the
// slabs give a wide bed and leave a column, and that a renumbered state is the same physical
// state: every particle carries its motion and exit along, every touching pair its tangential
// history (negated where the pair's lower index changes side), and it takes the same steps as the
// original to within rounding (positions about 3e-16 m apart after 100 steps of a settled bed,
// where pair histories left un-negated move particles by micrometres).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "engine/core/backend.hpp"
#include "engine/io/checkpoint.hpp"
#include "engine/protocols/particle_order.hpp"

namespace silo {
namespace {

const std::string kStates = std::string(SILO_SOURCE_DIR) + "/bench/states/";

// The settled rods of bench/states with a 60 mm orifice opened and the bottom at 0.64 Hz, the
// particles over the hole thrown down so that 300 steps have exits.
SimState discharging_rods() {
    SimState s = read_checkpoint_state(kStates + "rods3.3_n2000_seed1.ckpt");
    RunParams& rp = s.runs.at(0);
    rp.silo.orifice_radius = 0.03;
    rp.silo.bottom_omega = 2.0 * M_PI * 0.64;
    for (int i = 0; i < s.size(); ++i)
        if (s.x[i].x * s.x[i].x + s.x[i].y * s.x[i].y < 0.03 * 0.03 && s.x[i].z < 0.02) s.v[i].z -= 20.0;
    s.forces_valid = false;
    return s;
}

// A fixed scramble of 0..n-1 (a linear congruential walk, no library generator).
std::vector<int> scrambled(int n) {
    std::vector<int> order(n);
    for (int k = 0; k < n; ++k) order[k] = k;
    std::uint64_t r = 12345;
    for (int k = n - 1; k > 0; --k) {
        r = r * 6364136223846793005ULL + 1442695040888963407ULL;
        std::swap(order[k], order[static_cast<int>((r >> 33) % static_cast<std::uint64_t>(k + 1))]);
    }
    return order;
}

// The touching pairs' histories, keyed by (lower, higher) original index, each as the history of
// the original lower-indexed particle relative to the other.
std::map<std::pair<int, int>, Vec3> pair_histories(const SimState& s, const std::vector<int>& original) {
    std::map<std::pair<int, int>, Vec3> out;
    for (int i = 0; i < s.size(); ++i)
        for (int k = 0; k < s.count[i]; ++k) {
            const std::size_t slot = static_cast<std::size_t>(i) * s.capacity + k;
            const Vec3 h = s.history[slot];
            if (norm2(h) == 0.0) continue;
            const int a = original[i], b = original[s.partner[slot]];
            out[{std::min(a, b), std::max(a, b)}] = a < b ? h : -1.0 * h;
        }
    return out;
}

// How many touching pairs of `before` the renumbered `after` lacks or holds with another history.
int pairs_not_carried(const SimState& before, const SimState& after, const std::vector<int>& order) {
    std::vector<int> identity(before.size());
    for (int i = 0; i < before.size(); ++i) identity[i] = i;
    const auto want = pair_histories(before, identity), got = pair_histories(after, order);
    int missing = static_cast<int>(got.size() > want.size() ? got.size() - want.size() : 0);
    for (const auto& [pair, h] : want) {
        const auto it = got.find(pair);
        if (it == got.end() || !(it->second.x == h.x && it->second.y == h.y && it->second.z == h.z)) ++missing;
    }
    return missing;
}

SimState advanced(const SimState& start, int steps) {
    auto b = make_cpu_backend(2);
    b->upload(start);
    b->advance(steps);
    SimState end;
    b->download(end);
    return end;
}

TEST(SlabOrder, AWideBedIsNumberedBySlabsAndCutAcrossItsNarrowerSection) {
    const SimState s = read_checkpoint_state(kStates + "spheres_n2000_seed1.ckpt");
    const std::vector<int> order = slab_order(s);
    ASSERT_EQ(static_cast<int>(order.size()), s.size());
    std::vector<int> seen(s.size(), 0);
    for (int i : order) ++seen.at(i);
    for (int c : seen) ASSERT_EQ(c, 1);  // a permutation
    // 2000 spheres of 9.9 mm in a 190 mm cylinder: a bed about 60 mm deep, wider along x than tall.
    Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
    for (const Vec3& x : s.x) {
        lo = Vec3{std::min(lo.x, x.x), std::min(lo.y, x.y), std::min(lo.z, x.z)};
        hi = Vec3{std::max(hi.x, x.x), std::max(hi.y, x.y), std::max(hi.z, x.z)};
    }
    ASSERT_GT(std::max(hi.x - lo.x, hi.y - lo.y), 2.0 * (hi.z - lo.z));
    // Slabs across the longer horizontal extent, one interaction range (d + skin) thick.
    const bool along_x = hi.x - lo.x >= hi.y - lo.y;
    const double slab = 2.0 * s.runs[0].shape.radius + s.skin;
    auto slab_of = [&](int i) { return std::floor(((along_x ? s.x[i].x - lo.x : s.x[i].y - lo.y)) / slab); };
    for (int k = 1; k < s.size(); ++k) {
        const double a = slab_of(order[k - 1]), b = slab_of(order[k]);
        ASSERT_TRUE(a < b || (a == b && order[k - 1] < order[k])) << k;
    }
    // The pairs across the middle index: a vertical plane through the bed, about 190 mm x 60 mm,
    // against the fill's horizontal one of pi (95 mm)^2, 2.5 times larger.
    auto across_middle = [](const SimState& st) {
        const int cut = st.size() / 2;
        int n = 0;
        for (int i = 0; i < cut; ++i)
            for (int k = 0; k < st.count[i]; ++k) n += st.partner[static_cast<std::size_t>(i) * st.capacity + k] >= cut;
        return n;
    };
    SimState renumbered = s;
    renumber_particles(renumbered, order);
    EXPECT_LT(across_middle(renumbered), 0.6 * across_middle(s));
}

TEST(SlabOrder, AColumnKeepsItsOrder) {
    SimState s = read_checkpoint_state(kStates + "spheres_n2000_seed1.ckpt");
    // The same bed squeezed into a column ten times narrower and ten times taller.
    for (Vec3& x : s.x) x = Vec3{0.1 * x.x, 0.1 * x.y, 10.0 * x.z};
    const std::vector<int> order = slab_order(s);
    for (int k = 0; k < s.size(); ++k) ASSERT_EQ(order[k], k);
}

TEST(Renumber, EveryParticleCarriesItsStateAndEveryTouchingPairItsHistory) {
    const SimState s = discharging_rods();
    const std::vector<int> order = scrambled(s.size());
    SimState r = s;
    renumber_particles(r, order);
    for (int k = 0; k < s.size(); ++k) {
        const int i = order[k];
        ASSERT_TRUE(r.x[k].x == s.x[i].x && r.v[k].z == s.v[i].z && r.omega[k].y == s.omega[i].y &&
                    r.q[k].w == s.q[i].w && r.ref_end1[k].x == s.ref_end1[i].x && r.status[k] == s.status[i])
            << k;
        for (int w = 0; w < kWallSlots; ++w)
            ASSERT_EQ(r.wall_history[k * kWallSlots + w].x, s.wall_history[i * kWallSlots + w].x);
    }
    EXPECT_EQ(r.rebuilds, s.rebuilds);
    EXPECT_EQ(pairs_not_carried(s, r, order), 0);
    // The check finds a history of the wrong sign.
    for (std::size_t slot = 0; slot < r.history.size(); ++slot)
        if (norm2(r.history[slot]) > 0.0) {
            r.history[slot] = -1.0 * r.history[slot];
            break;
        }
    EXPECT_EQ(pairs_not_carried(s, r, order), 1);
}

// The state `s` renumbered by `order`, and the mistake renumber_particles avoids: a history
// kept as it was where the pair's lower index changes side (negated here first, so that the
// renumbering's negation undoes it).
std::pair<SimState, SimState> renumbered_and_mistaken(const SimState& s, const std::vector<int>& order) {
    SimState r = s, wrong = s;
    renumber_particles(r, order);
    std::vector<int> renamed(s.size());
    for (int k = 0; k < s.size(); ++k) renamed[order[k]] = k;
    for (int i = 0; i < s.size(); ++i)
        for (int k = 0; k < s.count[i]; ++k) {
            const std::size_t slot = static_cast<std::size_t>(i) * s.capacity + k;
            if (renamed[i] > renamed[s.partner[slot]]) wrong.history[slot] = -1.0 * wrong.history[slot];
        }
    renumber_particles(wrong, order);
    return {r, wrong};
}

struct Divergence {
    double moved = 0.0, apart = 0.0, apart_mistaken = 0.0;  // largest over the particles (m)
    int exits = 0, exits_differing = 0;
};

// `steps` steps of s, of s renumbered and of the mistaken renumbering, compared particle by
// particle through the order.
Divergence after_steps(const SimState& s, int steps) {
    const std::vector<int> order = scrambled(s.size());
    const auto [r, wrong] = renumbered_and_mistaken(s, order);
    const SimState a = advanced(s, steps), b = advanced(r, steps), c = advanced(wrong, steps);
    Divergence d;
    for (int k = 0; k < s.size(); ++k) {
        const int i = order[k];
        d.moved = std::max(d.moved, norm(a.x[i] - s.x[i]));
        d.apart = std::max(d.apart, norm(b.x[k] - a.x[i]));
        d.apart_mistaken = std::max(d.apart_mistaken, norm(c.x[k] - a.x[i]));
        d.exits += a.exit_step[i] >= 0;
        d.exits_differing += b.exit_step[k] != a.exit_step[i];
    }
    return d;
}

TEST(Renumber, TheRenumberedBedTakesTheSameStepsToWithinRounding) {
    // The settled bed, 100 steps: rounding stays in the last bits of the positions (about 3e-16 m),
    // while pair histories of the wrong sign set particles moving. (Later a pair that just touches
    // in one run and just misses in the other drops its history in one only, and the two part by
    // more: about 1e-8 m in 300 steps.)
    const Divergence rest = after_steps(read_checkpoint_state(kStates + "rods3.3_n2000_seed1.ckpt"), 100);
    EXPECT_LT(rest.apart, 1e-14);
    EXPECT_GT(rest.apart_mistaken, 1e-9);
    // Discharging, particles thrown at 20 m/s through the hole: the impacts amplify rounding (to
    // about 1e-9 m in 300 steps) and the mistaken histories (to millimetres); the same particles
    // leave at the same steps.
    const Divergence flow = after_steps(discharging_rods(), 300);
    EXPECT_GT(flow.moved, 1e-2);
    EXPECT_GT(flow.exits, 5);
    EXPECT_EQ(flow.exits_differing, 0);
    EXPECT_LT(flow.apart, 1e-7);
    EXPECT_GT(flow.apart_mistaken, 1e-4);
    std::printf("at rest: %.2g m apart (mistaken %.2g m); discharging: %.2g m (mistaken %.2g m), %d exits\n", rest.apart,
                rest.apart_mistaken, flow.apart, flow.apart_mistaken, flow.exits);
}

}  // namespace
}  // namespace silo
