// The complete, host-side state of a simulation (one run or a batch of runs): what a checkpoint
// holds and what a backend uploads and downloads. Derived per-step scratch (pair results, cell
// grid) is not part of it.
#pragma once

#include <cstdint>
#include <vector>

#include "engine/core/run_params.hpp"
#include "engine/core/state_view.hpp"

namespace silo {

struct SimState {
    std::vector<RunParams> runs;
    double dt = 1e-6;
    double skin = 0.0;
    std::int64_t step = 0;  // steps completed
    bool forces_valid = false;  // F and T hold the forces of the current positions

    // Particles.
    std::vector<Vec3> x, v, L, F, T, axis, omega, exit_velocity, ref_end0, ref_end1;
    std::vector<Quat> q;
    std::vector<int> run;
    std::vector<std::uint8_t> status;
    std::vector<std::int64_t> exit_step;
    std::vector<Vec3> wall_history;  // n * kWallSlots

    // Neighbour lists and the tangential history of every pair.
    int capacity = 0;
    std::vector<int> count, partner, reverse_count, reverse_slot;
    std::vector<Vec3> history;
    std::int64_t rebuilds = 0;

    // Runs of a batch at different steps of their own (a run that joined a running batch, paused
    // runs resumed together): per run, the batch's step at the run's own step 0, so that the
    // run's own step is step - step_offset[k]. Empty: every run at the batch's step. The physics
    // never reads the time (the bottom turns at a constant rate: its velocity is omega x r), only
    // the exit steps are counted, in the batch's steps (make_batch and extract_run convert them).
    std::vector<std::int64_t> step_offset;

    int size() const { return static_cast<int>(x.size()); }
    void resize(int n);  // particles; neighbour lists are sized by the backend
};

inline void SimState::resize(int n) {
    x.assign(n, zero3());
    v = L = F = T = axis = omega = exit_velocity = ref_end0 = ref_end1 = x;
    q.assign(n, Quat{1.0, 0.0, 0.0, 0.0});
    run.assign(n, 0);
    status.assign(n, kActive);
    exit_step.assign(n, -1);
    wall_history.assign(static_cast<std::size_t>(n) * kWallSlots, zero3());
    count.clear();
    partner.clear();
    reverse_count.clear();
    reverse_slot.clear();
    history.clear();
    capacity = 0;
    forces_valid = false;
}

// Whole-system figures the driver needs between chunks of steps. Reductions are done in a fixed
// order, so they are the same bits whatever the thread count.
struct Diagnostics {
    double kinetic_translational = 0.0;
    double kinetic_rotational = 0.0;
    double max_overlap = 0.0;  // largest overlap of any contact (m)
    double max_overlap_ratio = 0.0;  // largest overlap divided by the particle diameter
    std::int64_t active = 0;
    std::int64_t exited = 0;
    std::int64_t pair_contacts = 0;
    bool finite = true;  // no NaN or Inf in positions and velocities
    double max_height = 0.0;
    std::int64_t rebuilds = 0;
};

// The sum of two partial diagnostics (counts and energies added, largest values kept), the step
// of every reduction: the CPU's blocks, the GPU's tree, the runs of a batch.
SILO_HD void add_diagnostics(Diagnostics& a, const Diagnostics& b) {
    a.kinetic_translational += b.kinetic_translational;
    a.kinetic_rotational += b.kinetic_rotational;
    a.max_overlap = larger(a.max_overlap, b.max_overlap);
    a.max_overlap_ratio = larger(a.max_overlap_ratio, b.max_overlap_ratio);
    a.max_height = larger(a.max_height, b.max_height);
    a.active += b.active;
    a.exited += b.exited;
    a.pair_contacts += b.pair_contacts;
    a.finite = a.finite && b.finite;
}

// Diagnostics of several parts in order; the rebuild count is the last part's (one counter).
inline Diagnostics combine(const std::vector<Diagnostics>& parts) {
    Diagnostics t;
    for (const Diagnostics& diagnostics : parts) {
        add_diagnostics(t, diagnostics);
        t.rebuilds = diagnostics.rebuilds;
    }
    return t;
}

// First particle of each run and one past the last (runs are contiguous in a state).
inline std::vector<int> run_boundaries(const SimState& state) {
    std::vector<int> b(state.runs.size() + 1, state.size());
    for (int i = state.size() - 1; i >= 0; --i) b[state.run[i]] = i;
    for (int k = static_cast<int>(state.runs.size()) - 1; k >= 0; --k)
        if (b[k] > b[k + 1]) b[k] = b[k + 1];  // a run without particles
    return b;
}

}  // namespace silo
