#include "engine/protocols/particle_order.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

#include "engine/lists/list_restore.hpp"

namespace silo {
namespace {

template <class T>
void permute(std::vector<T>& v, const std::vector<int>& order, std::size_t per = 1) {
    if (v.empty()) return;
    std::vector<T> out(v.size());
    for (std::size_t k = 0; k < order.size(); ++k)
        std::copy_n(v.begin() + static_cast<std::ptrdiff_t>(order[k] * per), per,
                    out.begin() + static_cast<std::ptrdiff_t>(k * per));
    v.swap(out);
}

double component(Vec3 v, int axis) { return axis == 0 ? v.x : (axis == 1 ? v.y : v.z); }

// Particles [first, end) of one run, in the order of slab_order.
void order_run(const SimState& state, int first, int end, std::vector<int>& order) {
    Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
    for (int i = first; i < end; ++i) {
        if (!(state.status[i] & kActive)) continue;
        lo = Vec3{std::min(lo.x, state.x[i].x), std::min(lo.y, state.x[i].y), std::min(lo.z, state.x[i].z)};
        hi = Vec3{std::max(hi.x, state.x[i].x), std::max(hi.y, state.x[i].y), std::max(hi.z, state.x[i].z)};
    }
    const int axis = hi.x - lo.x >= hi.y - lo.y ? 0 : 1;
    if (!(component(hi, axis) - component(lo, axis) > hi.z - lo.z)) {  // a column, or no active particle
        for (int i = first; i < end; ++i) order.push_back(i);
        return;
    }
    const ShapeProperties& sh = state.runs[state.run[first]].shape;
    const double slab = 2.0 * (sh.radius + sh.half_axis) + state.skin;
    std::vector<std::pair<long long, int>> keyed;
    std::vector<int> inactive;
    for (int i = first; i < end; ++i) {
        if (!(state.status[i] & kActive))
            inactive.push_back(i);
        else
            keyed.push_back(
                {static_cast<long long>(std::floor((component(state.x[i], axis) - component(lo, axis)) / slab)), i});
    }
    std::sort(keyed.begin(), keyed.end());  // within a slab by present index
    for (const auto& e : keyed) order.push_back(e.second);
    order.insert(order.end(), inactive.begin(), inactive.end());
}

}  // namespace

std::vector<int> slab_order(const SimState& state) {
    const std::vector<int> bounds = run_boundaries(state);
    std::vector<int> order;
    order.reserve(state.x.size());
    for (std::size_t r = 0; r + 1 < bounds.size(); ++r) order_run(state, bounds[r], bounds[r + 1], order);
    return order;
}

void renumber_particles(SimState& state, const std::vector<int>& order) {
    const int n = state.size();
    if (static_cast<int>(order.size()) != n) throw std::logic_error("renumber_particles: order of the wrong size");
    bool identity = true;
    for (int k = 0; k < n && identity; ++k) identity = order[k] == k;
    if (identity) return;
    for (std::vector<Vec3>* v : {&state.x, &state.v, &state.L, &state.F, &state.T, &state.axis, &state.omega,
                                 &state.exit_velocity, &state.ref_end0, &state.ref_end1})
        permute(*v, order);
    permute(state.q, order);
    permute(state.run, order);
    permute(state.status, order);
    permute(state.exit_step, order);
    permute(state.wall_history, order, kWallSlots);
    if (state.capacity == 0 || state.count.size() != static_cast<std::size_t>(n)) return;

    // Every pair under its new lower index, then the lists rebuilt from the last listing with
    // these as the lists whose histories carry over.
    std::vector<int> renamed(n);
    for (int k = 0; k < n; ++k) renamed[order[k]] = k;
    std::vector<std::vector<std::pair<int, Vec3>>> pairs(n);
    for (int i = 0; i < n; ++i)
        for (int k = 0; k < state.count[i]; ++k) {
            const std::size_t slot = static_cast<std::size_t>(i) * state.capacity + k;
            const int a = renamed[i], b = renamed[state.partner[slot]];
            if (a < b)
                pairs[a].push_back({b, state.history[slot]});
            else
                pairs[b].push_back({a, -1.0 * state.history[slot]});
        }
    int capacity = state.capacity;
    for (const auto& p : pairs) capacity = std::max(capacity, static_cast<int>(p.size()));
    state.capacity = capacity;
    const std::size_t slots = static_cast<std::size_t>(n) * capacity;
    state.count.assign(n, 0);
    state.partner.assign(slots, 0);
    state.history.assign(slots, zero3());
    state.reverse_count.assign(n, 0);
    state.reverse_slot.assign(slots, 0);
    for (int a = 0; a < n; ++a) {
        std::sort(pairs[a].begin(), pairs[a].end(), [](const auto& l, const auto& r) { return l.first < r.first; });
        state.count[a] = static_cast<int>(pairs[a].size());
        for (std::size_t k = 0; k < pairs[a].size(); ++k) {
            state.partner[static_cast<std::size_t>(a) * capacity + k] = pairs[a][k].first;
            state.history[static_cast<std::size_t>(a) * capacity + k] = pairs[a][k].second;
        }
    }
    restore_neighbor_lists(state);
}

}  // namespace silo
