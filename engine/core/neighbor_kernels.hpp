// Per-particle bodies of the neighbour-list build, shared by both backends. Lists are Verlet
// lists with a skin: they hold every partner whose core segments come within
// r_i + r_j + skin, and stay valid until some end point has moved more than skin / 2 (segment
// points move no further than their ends, so two particles approach by at most skin).
#pragma once

#include "engine/core/run_params.hpp"
#include "engine/core/state_view.hpp"
#include "engine/physics/segment_geometry.hpp"

namespace silo {

SILO_HD int clampi(int v, int lo, int hi) { return v < lo ? lo : (v > hi ? hi : v); }

SILO_HD void cell_coords(const CellGridView& g, Vec3 pos, int& cx, int& cy, int& cz) {
    cx = clampi(static_cast<int>(floor((pos.x - g.origin.x) / g.cell_size)), 0, g.nx - 1);
    cy = clampi(static_cast<int>(floor((pos.y - g.origin.y) / g.cell_size)), 0, g.ny - 1);
    cz = clampi(static_cast<int>(floor((pos.z - g.origin.z) / g.cell_size)), 0, g.nz - 1);
}

SILO_HD int cell_of(const ParticleView& p, const RunParams* runs, const CellGridView& g, int i) {
    if (!is_active_particle(p, i)) return -1;
    int cx, cy, cz;
    cell_coords(g, p.x[i] + runs[p.run[i]].grid_offset, cx, cy, cz);
    return (cz * g.ny + cy) * g.nx + cx;
}

// The cells over the box [lo, hi]: side `range` (the largest interaction range), or a power of
// two times larger where that would make more than 64 cells per particle (+ 100k): a far-away
// particle or a silo wider than its packing (a 100 m "no wall" silo in a collision test) keeps
// the grid small. Larger cells stay correct, they only hold more candidates. Host code of
// both backends (the CPU bins its particles' box at each rebuild, the GPU a fixed box).
inline void size_cell_grid(CellGridView& g, Vec3 lo, Vec3 hi, double range, long long particles) {
    double cell = range;
    auto cells_along = [&](double extent) { return static_cast<long long>(extent / cell) + 1; };
    const long long limit = 64LL * particles + 100000;
    while (cells_along(hi.x - lo.x) * cells_along(hi.y - lo.y) * cells_along(hi.z - lo.z) > limit) cell *= 2.0;
    g.origin = lo;
    g.cell_size = cell;
    g.nx = static_cast<int>(cells_along(hi.x - lo.x));
    g.ny = static_cast<int>(cells_along(hi.y - lo.y));
    g.nz = static_cast<int>(cells_along(hi.z - lo.z));
}

// Do the cores of i and j come within reach + skin?
SILO_HD bool within_reach(const ParticleView& p, const RunParams& ri, const RunParams& rj, int i,
                          int j, double skin) {
    const double reach = ri.shape.radius + rj.shape.radius + skin;
    const double bound = reach + ri.shape.half_axis + rj.shape.half_axis;
    const Vec3 d = p.x[i] - p.x[j];
    if (norm2(d) >= bound * bound) return false;
    const ClosestPoints cp = closest_points_segments(p.x[i], p.axis[i], ri.shape.half_axis, p.x[j],
                                                     p.axis[j], rj.shape.half_axis);
    return norm2(cp.p1 - cp.p2) < reach * reach;
}

// Sorts the n entries a[0], a[stride], ... by key(value).
template <class Key>
SILO_HD void insertion_sort(int* a, int n, int stride, Key key) {
    for (int k = 1; k < n; ++k) {
        const int v = a[k * stride];
        const int kv = key(v);
        int m = k - 1;
        while (m >= 0 && key(a[m * stride]) > kv) {
            a[(m + 1) * stride] = a[m * stride];
            --m;
        }
        a[(m + 1) * stride] = v;
    }
}

// Visit every particle in the 27 cells around particle i's cell.
template <class Visit>
SILO_HD void for_each_candidate(const ParticleView& p, const RunParams* runs, const CellGridView& g,
                                int i, Visit&& visit) {
    int cx, cy, cz;
    cell_coords(g, p.x[i] + runs[p.run[i]].grid_offset, cx, cy, cz);
    for (int z = cz - 1; z <= cz + 1; ++z) {
        if (z < 0 || z >= g.nz) continue;
        for (int y = cy - 1; y <= cy + 1; ++y) {
            if (y < 0 || y >= g.ny) continue;
            for (int x = cx - 1; x <= cx + 1; ++x) {
                if (x < 0 || x >= g.nx) continue;
                const int c = (z * g.ny + y) * g.nx + x;
                for (int m = g.cell_start[c]; m < g.cell_start[c + 1]; ++m) visit(g.cell_particles[m]);
            }
        }
    }
}

// Builds particle i's half list (partners j > i of the same run, sorted by j) and carries each
// surviving pair's tangential history over from the previous list `old`.
SILO_HD void build_half_list(const ParticleView& p, const RunParams* runs, const CellGridView& g,
                             const NeighborView& old, const NeighborView& nb, double skin, int i) {
    const RunParams& ri = runs[p.run[i]];
    Vec3 e0, e1;
    end_points(p.x[i], p.axis[i], ri.shape.half_axis, e0, e1);
    p.ref_end0[i] = e0;
    p.ref_end1[i] = e1;
    p.displacement2[i] = 0.0;
    int cnt = 0;
    if (is_active_particle(p, i)) {
        for_each_candidate(p, runs, g, i, [&](int j) {
            if (j <= i || p.run[j] != p.run[i]) return;
            if (!within_reach(p, ri, runs[p.run[j]], i, j, skin)) return;
            if (cnt < nb.capacity) {
                nb.partner[slot_of(nb, i, cnt)] = j;
            } else {
                *nb.overflow = 1;
            }
            ++cnt;
        });
    }
    if (cnt > nb.capacity) cnt = nb.capacity;
    insertion_sort(nb.partner + slot_of(nb, i, 0), cnt, nb.stride_k, [](int j) { return j; });
    nb.count[i] = cnt;
    // Both lists are sorted by partner: merge to find the surviving pairs.
    const int ocnt = old.count ? old.count[i] : 0;
    int m = 0;
    for (int k = 0; k < cnt; ++k) {
        const int j = nb.partner[slot_of(nb, i, k)];
        while (m < ocnt && old.partner[slot_of(old, i, m)] < j) ++m;
        nb.history[slot_of(nb, i, k)] =
            (m < ocnt && old.partner[slot_of(old, i, m)] == j) ? old.history[slot_of(old, i, m)] : zero3();
    }
}

// Reverse list of particle j: the slots (i, k) with i < j whose partner is j, sorted by i.
SILO_HD void build_reverse_list(const ParticleView& p, const RunParams* runs, const CellGridView& g,
                                const NeighborView& nb, int j) {
    int cnt = 0;
    if (is_active_particle(p, j)) {
        for_each_candidate(p, runs, g, j, [&](int i) {
            if (i >= j || p.run[i] != p.run[j]) return;
            // Binary search for j in i's sorted half list.
            int lo = 0, hi = nb.count[i];
            while (lo < hi) {
                const int mid = (lo + hi) / 2;
                if (nb.partner[slot_of(nb, i, mid)] < j) lo = mid + 1; else hi = mid;
            }
            if (lo < nb.count[i] && nb.partner[slot_of(nb, i, lo)] == j) {
                if (cnt < nb.capacity) {
                    nb.reverse_slot[slot_of(nb, j, cnt)] = slot_of(nb, i, lo);
                } else {
                    *nb.overflow = 1;
                }
                ++cnt;
            }
        });
    }
    if (cnt > nb.capacity) cnt = nb.capacity;
    // In order of the owning particle, the same on every backend whatever the slot layout.
    insertion_sort(nb.reverse_slot + slot_of(nb, j, 0), cnt, nb.stride_k,
                   [&nb](int slot) { return slot_owner(nb, slot); });
    nb.reverse_count[j] = cnt;
}

}  // namespace silo
