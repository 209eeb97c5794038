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
void order_run(const SimState& s, int first, int end, std::vector<int>& order) {
    Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
    for (int i = first; i < end; ++i) {
        if (!(s.status[i] & kActive)) continue;
        lo = Vec3{std::min(lo.x, s.x[i].x), std::min(lo.y, s.x[i].y), std::min(lo.z, s.x[i].z)};
        hi = Vec3{std::max(hi.x, s.x[i].x), std::max(hi.y, s.x[i].y), std::max(hi.z, s.x[i].z)};
    }
    const int axis = hi.x - lo.x >= hi.y - lo.y ? 0 : 1;
    if (!(component(hi, axis) - component(lo, axis) > hi.z - lo.z)) {  // a column, or no active particle
        for (int i = first; i < end; ++i) order.push_back(i);
        return;
    }
    const ShapeProperties& sh = s.runs[s.run[first]].shape;
    const double slab = 2.0 * (sh.radius + sh.half_axis) + s.skin;
    std::vector<std::pair<long long, int>> keyed;
    std::vector<int> inactive;
    for (int i = first; i < end; ++i) {
        if (!(s.status[i] & kActive)) inactive.push_back(i);
        else keyed.push_back({static_cast<long long>(std::floor((component(s.x[i], axis) - component(lo, axis)) / slab)), i});
    }
    std::sort(keyed.begin(), keyed.end());  // within a slab by present index
    for (const auto& e : keyed) order.push_back(e.second);
    order.insert(order.end(), inactive.begin(), inactive.end());
}

}  // namespace

std::vector<int> slab_order(const SimState& s) {
    const std::vector<int> bounds = run_boundaries(s);
    std::vector<int> order;
    order.reserve(s.x.size());
    for (std::size_t r = 0; r + 1 < bounds.size(); ++r) order_run(s, bounds[r], bounds[r + 1], order);
    return order;
}

void renumber_particles(SimState& s, const std::vector<int>& order) {
    const int n = s.size();
    if (static_cast<int>(order.size()) != n) throw std::logic_error("renumber_particles: order of the wrong size");
    bool identity = true;
    for (int k = 0; k < n && identity; ++k) identity = order[k] == k;
    if (identity) return;
    for (std::vector<Vec3>* v : {&s.x, &s.v, &s.L, &s.F, &s.T, &s.axis, &s.omega, &s.exit_velocity, &s.ref_end0,
                                 &s.ref_end1})
        permute(*v, order);
    permute(s.q, order);
    permute(s.run, order);
    permute(s.status, order);
    permute(s.exit_step, order);
    permute(s.wall_history, order, kWallSlots);
    if (s.capacity == 0 || s.count.size() != static_cast<std::size_t>(n)) return;

    // Every pair under its new lower index, then the lists rebuilt from the last listing with
    // these as the lists whose histories carry over.
    std::vector<int> renamed(n);
    for (int k = 0; k < n; ++k) renamed[order[k]] = k;
    std::vector<std::vector<std::pair<int, Vec3>>> pairs(n);
    for (int i = 0; i < n; ++i)
        for (int k = 0; k < s.count[i]; ++k) {
            const std::size_t slot = static_cast<std::size_t>(i) * s.capacity + k;
            const int a = renamed[i], b = renamed[s.partner[slot]];
            if (a < b) pairs[a].push_back({b, s.history[slot]});
            else pairs[b].push_back({a, -1.0 * s.history[slot]});
        }
    int capacity = s.capacity;
    for (const auto& p : pairs) capacity = std::max(capacity, static_cast<int>(p.size()));
    s.capacity = capacity;
    const std::size_t slots = static_cast<std::size_t>(n) * capacity;
    s.count.assign(n, 0);
    s.partner.assign(slots, 0);
    s.history.assign(slots, zero3());
    s.reverse_count.assign(n, 0);
    s.reverse_slot.assign(slots, 0);
    for (int a = 0; a < n; ++a) {
        std::sort(pairs[a].begin(), pairs[a].end(), [](const auto& l, const auto& r) { return l.first < r.first; });
        s.count[a] = static_cast<int>(pairs[a].size());
        for (std::size_t k = 0; k < pairs[a].size(); ++k) {
            s.partner[static_cast<std::size_t>(a) * capacity + k] = pairs[a][k].first;
            s.history[static_cast<std::size_t>(a) * capacity + k] = pairs[a][k].second;
        }
    }
    restore_neighbor_lists(s);
}

}  // namespace silo
