// The cell grid of a host list build: bounding box of the active particles, cells of side
// L + skin, and a counting sort that lists each cell's particles in index order.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "engine/core/neighbor_kernels.hpp"

namespace silo {

class HostNeighborGrid {
public:
    void bin(const ParticleView& particles, const std::vector<RunParams>& runs, double skin) {
        double range = 0.0;
        for (const RunParams& r : runs) range = std::max(range, 2.0 * (r.shape.radius + r.shape.half_axis) + skin);
        Vec3 lo{std::numeric_limits<double>::max(), std::numeric_limits<double>::max(),
                std::numeric_limits<double>::max()};
        Vec3 hi{-lo.x, -lo.y, -lo.z};
        for (int i = 0; i < particles.n; ++i) {
            if (!is_active_particle(particles, i)) continue;
            const Vec3 g = particles.x[i] + runs[particles.run[i]].grid_offset;
            lo = {std::min(lo.x, g.x), std::min(lo.y, g.y), std::min(lo.z, g.z)};
            hi = {std::max(hi.x, g.x), std::max(hi.y, g.y), std::max(hi.z, g.z)};
        }
        if (lo.x > hi.x) lo = hi = zero3();  // no active particle
        size_cell_grid(grid_, lo, hi, range, particles.n);
        const int ncells = grid_.nx * grid_.ny * grid_.nz;
        particle_cell_.resize(particles.n);
        cell_start_.assign(ncells + 1, 0);
        for (int i = 0; i < particles.n; ++i) {
            const int c = cell_of(particles, runs.data(), grid_, i);
            particle_cell_[i] = c;
            if (c >= 0) ++cell_start_[c + 1];
        }
        for (int c = 0; c < ncells; ++c) cell_start_[c + 1] += cell_start_[c];
        cell_particles_.resize(cell_start_[ncells]);
        fill_.assign(cell_start_.begin(), cell_start_.end() - 1);
        for (int i = 0; i < particles.n; ++i)
            if (particle_cell_[i] >= 0) cell_particles_[fill_[particle_cell_[i]]++] = i;
        grid_.cell_start = cell_start_.data();
        grid_.cell_particles = cell_particles_.data();
        grid_.particle_cell = particle_cell_.data();
    }

    const CellGridView& view() const { return grid_; }

private:
    CellGridView grid_;
    std::vector<int> cell_start_, cell_particles_, particle_cell_, fill_;
};

}  // namespace silo
