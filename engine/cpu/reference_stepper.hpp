// The shared step kernels (engine/core/step_kernels.hpp) in the plainest loops: one loop per
// kernel over all particles, begin_step, the rebuild check, contact_forces, finish_step, the
// order they were written for. The CPU backend's one-pass step (engine/cpu/cpu_step.hpp) must
// give exactly its bits; tests and bench_engine hold the backend against it, and bench_engine's
// profile times its loops one by one (ReferencePhaseTimes).
#pragma once

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <vector>

#include "engine/core/host_views.hpp"
#include "engine/core/sim_state.hpp"
#include "engine/core/step_kernels.hpp"
#include "engine/lists/host_list_build.hpp"

namespace silo {

// Seconds spent in each loop of the reference step, and the list rebuilds, summed over advance()
// calls that were given them.
struct ReferencePhaseTimes {
    double begin_step = 0, rebuild_bin = 0, rebuild_half = 0, rebuild_reverse = 0, rebuild_other = 0,
           pair_forces = 0, wall_forces = 0, finish_step = 0;
    std::int64_t rebuilds = 0;
    double total() const {
        return begin_step + rebuild_bin + rebuild_half + rebuild_reverse + rebuild_other + pair_forces +
               wall_forces + finish_step;
    }
};

class ReferenceStepper {
public:
    ReferenceStepper(const SimState& start, int threads) : state_(start), threads_(threads) {
        const std::size_t n = state_.x.size();
        displacement2_.assign(n, 0.0);
        max_overlap_.assign(n, 0.0);
        walls_.assign(n);
        pairs_.assign(state_.partner.size());
    }

    // Backend::advance; with `times`, each loop is timed into it (clocks only then).
    void advance(std::int64_t steps, ReferencePhaseTimes* times = nullptr) {
        times_ = times;
        const int n = state_.size();
        if (!state_.forces_valid) {
            if (state_.capacity == 0) rebuild();
            evaluate_forces(false);
            state_.forces_valid = true;
        }
        const double limit2 = rebuild_limit2(state_.skin);
        for (std::int64_t k = 0; k < steps; ++k) {
            const ParticleView particles = particle_view();
            const RunParams* runs = state_.runs.data();
            const double dt = state_.dt;
            const std::int64_t next = state_.step + 1;
            double worst = 0.0;
            start_clock();
#pragma omp parallel for schedule(static) num_threads(threads_) reduction(max : worst)
            for (int i = 0; i < n; ++i) {
                begin_step(particles, runs, i, dt, next);
                worst = std::max(worst, particles.displacement2[i]);
            }
            lap(&ReferencePhaseTimes::begin_step);
            if (worst > limit2) rebuild();
            evaluate_forces(true);
            state_.step = next;
        }
        times_ = nullptr;
    }

    const SimState& state() const { return state_; }
    // Touching pair slots of the last evaluation.
    std::int64_t touching_pairs() const {
        std::int64_t c = 0;
        for (double o : pairs_.overlap) c += o > 0.0;
        return c;
    }

private:
    using Clock = std::chrono::steady_clock;

    void start_clock() {
        if (times_) lap_start_ = Clock::now();
    }
    // The seconds since the last start or lap into `field`, and the clock restarted.
    void lap(double ReferencePhaseTimes::*field) {
        if (!times_) return;
        const Clock::time_point now = Clock::now();
        times_->*field += std::chrono::duration<double>(now - lap_start_).count();
        lap_start_ = now;
    }

    ParticleView particle_view() {
        return host_particle_view(state_, displacement2_.data(), max_overlap_.data(), walls_);
    }

    NeighborView neighbor_view() { return host_neighbor_view(state_, pairs_.scratch(&overflow_)); }

    // Untimed, contact_forces as the former backend ran it (the speed baseline); timed, its two
    // halves in loops of their own so that they are timed apart (independent: every particle's
    // slots and walls write only its own results, the same bits).
    void evaluate_forces(bool kick) {
        const int n = state_.size();
        const ParticleView particles = particle_view();
        const NeighborView lists = neighbor_view();
        const RunParams* runs = state_.runs.data();
        const double dt = state_.dt;
        if (!times_) {
#pragma omp parallel for schedule(static) num_threads(threads_)
            for (int i = 0; i < n; ++i) contact_forces(particles, lists, runs, i, dt);
        } else {
            start_clock();
#pragma omp parallel for schedule(static) num_threads(threads_)
            for (int i = 0; i < n; ++i)
                for (int k = 0; k < lists.count[i]; ++k) pair_force_slot(particles, lists, runs, i, k, dt);
            lap(&ReferencePhaseTimes::pair_forces);
#pragma omp parallel for schedule(static) num_threads(threads_)
            for (int i = 0; i < n; ++i) wall_forces(particles, runs, i, dt);
            lap(&ReferencePhaseTimes::wall_forces);
        }
#pragma omp parallel for schedule(static) num_threads(threads_)
        for (int i = 0; i < n; ++i) finish_step(particles, lists, runs, i, dt, kick);
        lap(&ReferencePhaseTimes::finish_step);
    }

    void rebuild() {
        start_clock();
        lists_.rebuild(
            state_, particle_view(), threads_, overflow_, [this] { return neighbor_view(); },
            [this](ListPhase phase) {
                lap(phase == ListPhase::bin       ? &ReferencePhaseTimes::rebuild_bin
                    : phase == ListPhase::half    ? &ReferencePhaseTimes::rebuild_half
                    : phase == ListPhase::reverse ? &ReferencePhaseTimes::rebuild_reverse
                                                  : &ReferencePhaseTimes::rebuild_other);
            });
        pairs_.assign(state_.partner.size());
        lap(&ReferencePhaseTimes::rebuild_other);
        if (times_) ++times_->rebuilds;
    }

    SimState state_;
    int threads_;
    int overflow_ = 0;
    std::vector<double> displacement2_, max_overlap_;
    HostPairResults pairs_;
    HostWallResults walls_;
    HostListBuilder lists_;
    ReferencePhaseTimes* times_ = nullptr;  // during advance(), if timed
    Clock::time_point lap_start_{};
};

}  // namespace silo
