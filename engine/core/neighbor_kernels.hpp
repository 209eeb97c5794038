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

SILO_HD void cell_coords(const CellGridView& grid, Vec3 pos, int& cx, int& cy, int& cz) {
    cx = clampi(static_cast<int>(floor((pos.x - grid.origin.x) / grid.cell_size)), 0, grid.nx - 1);
    cy = clampi(static_cast<int>(floor((pos.y - grid.origin.y) / grid.cell_size)), 0, grid.ny - 1);
    cz = clampi(static_cast<int>(floor((pos.z - grid.origin.z) / grid.cell_size)), 0, grid.nz - 1);
}

SILO_HD int cell_of(const ParticleView& particles, const RunParams* runs, const CellGridView& grid, int i) {
    if (!is_active_particle(particles, i)) return -1;
    int cx, cy, cz;
    cell_coords(grid, particles.x[i] + runs[particles.run[i]].grid_offset, cx, cy, cz);
    return (cz * grid.ny + cy) * grid.nx + cx;
}

// The cells over the box [lo, hi]: side `range` (the largest interaction range), or a power of
// two times larger where that would make more than 64 cells per particle (+ 100k): a far-away
// particle or a silo wider than its packing (a 100 m "no wall" silo in a collision test) keeps
// the grid small. Larger cells stay correct, they only hold more candidates. Host code of
// both backends (the CPU bins its particles' box at each rebuild, the GPU a fixed box).
inline void size_cell_grid(CellGridView& grid, Vec3 lo, Vec3 hi, double range, long long particles) {
    double cell = range;
    auto cells_along = [&](double extent) { return static_cast<long long>(extent / cell) + 1; };
    const long long limit = 64LL * particles + 100000;
    while (cells_along(hi.x - lo.x) * cells_along(hi.y - lo.y) * cells_along(hi.z - lo.z) > limit) cell *= 2.0;
    grid.origin = lo;
    grid.cell_size = cell;
    grid.nx = static_cast<int>(cells_along(hi.x - lo.x));
    grid.ny = static_cast<int>(cells_along(hi.y - lo.y));
    grid.nz = static_cast<int>(cells_along(hi.z - lo.z));
}

// Do the cores of i and j come within reach + skin?
SILO_HD bool within_reach(const ParticleView& particles, const RunParams& params_i, const RunParams& params_j, int i,
                          int j, double skin) {
    const double reach = params_i.shape.radius + params_j.shape.radius + skin;
    const double bound = reach + params_i.shape.half_axis + params_j.shape.half_axis;
    const Vec3 d = particles.x[i] - particles.x[j];
    if (norm2(d) >= bound * bound) return false;
    const ClosestPoints cp = closest_points_segments(particles.x[i], particles.axis[i], params_i.shape.half_axis,
                                                     particles.x[j], particles.axis[j], params_j.shape.half_axis);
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
SILO_HD void for_each_candidate(const ParticleView& particles, const RunParams* runs, const CellGridView& grid, int i,
                                Visit&& visit) {
    int cx, cy, cz;
    cell_coords(grid, particles.x[i] + runs[particles.run[i]].grid_offset, cx, cy, cz);
    for (int z = cz - 1; z <= cz + 1; ++z) {
        if (z < 0 || z >= grid.nz) continue;
        for (int y = cy - 1; y <= cy + 1; ++y) {
            if (y < 0 || y >= grid.ny) continue;
            for (int x = cx - 1; x <= cx + 1; ++x) {
                if (x < 0 || x >= grid.nx) continue;
                const int c = (z * grid.ny + y) * grid.nx + x;
                for (int m = grid.cell_start[c]; m < grid.cell_start[c + 1]; ++m) visit(grid.cell_particles[m]);
            }
        }
    }
}

// Builds particle i's half list (partners j > i of the same run, sorted by j) and carries each
// surviving pair's tangential history over from the previous list `old`.
SILO_HD void build_half_list(const ParticleView& particles, const RunParams* runs, const CellGridView& grid,
                             const NeighborView& old, const NeighborView& lists, double skin, int i) {
    const RunParams& params_i = runs[particles.run[i]];
    Vec3 e0, e1;
    end_points(particles.x[i], particles.axis[i], params_i.shape.half_axis, e0, e1);
    particles.ref_end0[i] = e0;
    particles.ref_end1[i] = e1;
    particles.displacement2[i] = 0.0;
    int cnt = 0;
    if (is_active_particle(particles, i)) {
        for_each_candidate(particles, runs, grid, i, [&](int j) {
            if (j <= i || particles.run[j] != particles.run[i]) return;
            if (!within_reach(particles, params_i, runs[particles.run[j]], i, j, skin)) return;
            if (cnt < lists.capacity) {
                lists.partner[slot_of(lists, i, cnt)] = j;
            } else {
                *lists.overflow = 1;
            }
            ++cnt;
        });
    }
    if (cnt > lists.capacity) cnt = lists.capacity;
    insertion_sort(lists.partner + slot_of(lists, i, 0), cnt, lists.stride_k, [](int j) { return j; });
    lists.count[i] = cnt;
    // Both lists are sorted by partner: merge to find the surviving pairs.
    const int ocnt = old.count ? old.count[i] : 0;
    int m = 0;
    for (int k = 0; k < cnt; ++k) {
        const int j = lists.partner[slot_of(lists, i, k)];
        while (m < ocnt && old.partner[slot_of(old, i, m)] < j) ++m;
        lists.history[slot_of(lists, i, k)] =
            (m < ocnt && old.partner[slot_of(old, i, m)] == j) ? old.history[slot_of(old, i, m)] : zero3();
    }
}

// Reverse list of particle j: the slots (i, k) with i < j whose partner is j, sorted by i.
SILO_HD void build_reverse_list(const ParticleView& particles, const RunParams* runs, const CellGridView& grid,
                                const NeighborView& lists, int j) {
    int cnt = 0;
    if (is_active_particle(particles, j)) {
        for_each_candidate(particles, runs, grid, j, [&](int i) {
            if (i >= j || particles.run[i] != particles.run[j]) return;
            // Binary search for j in i's sorted half list.
            int lo = 0, hi = lists.count[i];
            while (lo < hi) {
                const int mid = (lo + hi) / 2;
                if (lists.partner[slot_of(lists, i, mid)] < j)
                    lo = mid + 1;
                else
                    hi = mid;
            }
            if (lo < lists.count[i] && lists.partner[slot_of(lists, i, lo)] == j) {
                if (cnt < lists.capacity) {
                    lists.reverse_slot[slot_of(lists, j, cnt)] = slot_of(lists, i, lo);
                } else {
                    *lists.overflow = 1;
                }
                ++cnt;
            }
        });
    }
    if (cnt > lists.capacity) cnt = lists.capacity;
    // In order of the owning particle, the same on every backend whatever the slot layout.
    insertion_sort(lists.reverse_slot + slot_of(lists, j, 0), cnt, lists.stride_k,
                   [&lists](int slot) { return slot_owner(lists, slot); });
    lists.reverse_count[j] = cnt;
}

}  // namespace silo
