// The shared step kernels (engine/core/step_kernels.hpp) in the plainest loops: one loop per
// kernel over all particles, begin_step, the rebuild check, contact_forces, finish_step, the
// order they were written for. The CPU backend's one-pass step (engine/cpu/cpu_step.hpp) must
// give exactly its bits; tests and bench_engine hold the backend against it.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include "engine/core/sim_state.hpp"
#include "engine/core/step_kernels.hpp"
#include "engine/cpu/host_list_build.hpp"
#include "engine/cpu/host_views.hpp"

namespace silo {

class ReferenceStepper {
public:
    ReferenceStepper(const SimState& s, int threads) : s_(s), threads_(threads) {
        const std::size_t n = s_.x.size();
        displacement2_.assign(n, 0.0);
        max_overlap_.assign(n, 0.0);
        walls_.assign(n);
        size_pair_scratch();
    }

    // Backend::advance.
    void advance(std::int64_t steps) {
        const int n = s_.size();
        if (!s_.forces_valid) {
            if (s_.capacity == 0) rebuild();
            evaluate_forces(false);
            s_.forces_valid = true;
        }
        const double limit2 = rebuild_limit2(s_.skin);
        for (std::int64_t k = 0; k < steps; ++k) {
            const ParticleView p = particle_view();
            const RunParams* runs = s_.runs.data();
            const double dt = s_.dt;
            const std::int64_t next = s_.step + 1;
            double worst = 0.0;
#pragma omp parallel for schedule(static) num_threads(threads_) reduction(max : worst)
            for (int i = 0; i < n; ++i) {
                begin_step(p, runs, i, dt, next);
                worst = std::max(worst, p.displacement2[i]);
            }
            if (worst > limit2) rebuild();
            evaluate_forces(true);
            s_.step = next;
        }
    }

    const SimState& state() const { return s_; }

private:
    ParticleView particle_view() { return host_particle_view(s_, displacement2_.data(), max_overlap_.data(), walls_); }

    NeighborView neighbor_view() {
        return host_neighbor_view(s_, {pair_force_.data(), pair_point_.data(), pair_overlap_.data(), &overflow_});
    }

    void size_pair_scratch() {
        const std::size_t slots = s_.partner.size();
        pair_force_.assign(slots, zero3());
        pair_point_.assign(slots, zero3());
        pair_overlap_.assign(slots, 0.0);
    }

    void evaluate_forces(bool kick) {
        const int n = s_.size();
        const ParticleView p = particle_view();
        const NeighborView nb = neighbor_view();
        const RunParams* runs = s_.runs.data();
        const double dt = s_.dt;
#pragma omp parallel for schedule(static) num_threads(threads_)
        for (int i = 0; i < n; ++i) contact_forces(p, nb, runs, i, dt);
#pragma omp parallel for schedule(static) num_threads(threads_)
        for (int i = 0; i < n; ++i) finish_step(p, nb, runs, i, dt, kick);
    }

    void rebuild() {
        lists_.rebuild(s_, particle_view(), threads_, overflow_, [this] { return neighbor_view(); },
                       [](ListPhase) {});
        size_pair_scratch();
    }

    SimState s_;
    int threads_;
    int overflow_ = 0;
    std::vector<double> displacement2_, max_overlap_;
    std::vector<Vec3> pair_force_, pair_point_;
    std::vector<double> pair_overlap_;
    HostWallResults walls_;
    HostListBuilder lists_;
};

}  // namespace silo
