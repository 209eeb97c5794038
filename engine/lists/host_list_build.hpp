// The neighbour-list rebuild of a host SimState: the shared list builders
// (engine/core/neighbor_kernels.hpp) in OpenMP loops over particles, growing the capacity until
// every list fits. Used by the CPU backend, by the lists' restore when a checkpoint is loaded or
// a state renumbered (list_restore.hpp), and by bench_engine's phase-timed stepper, which is told
// when each phase ends.
#pragma once

#include <cstddef>
#include <vector>

#include "engine/core/host_views.hpp"
#include "engine/core/sim_state.hpp"
#include "engine/lists/host_neighbor_grid.hpp"

namespace silo {

enum class ListPhase { bin, clear, half, reverse };

class HostListBuilder {
public:
    // Rebuilds the lists of `state` from its `particles` (a view of it), carrying every surviving
    // pair's history over. `view()` gives the neighbour view of its current lists (with the caller's
    // scratch and `overflow`), `phase_done(ListPhase)` is called as each phase ends.
    template <class View, class PhaseDone>
    void rebuild(SimState& state, const ParticleView& particles, int threads, int& overflow, View&& view,
                 PhaseDone&& phase_done) {
        const int n = state.size();
        grid_.bin(particles, state.runs, state.skin);
        phase_done(ListPhase::bin);
        const CellGridView grid = grid_.view();
        // The current lists become the `old` lists whose histories are carried over.
        old_count_.swap(state.count);
        old_partner_.swap(state.partner);
        old_history_.swap(state.history);
        const NeighborView old = host_old_lists_view(n, state.capacity, old_count_, old_partner_, old_history_);
        if (state.capacity == 0) state.capacity = 16;
        const RunParams* runs = state.runs.data();
        const double skin = state.skin;
        for (;;) {
            const std::size_t slots = static_cast<std::size_t>(n) * state.capacity;
            state.count.assign(n, 0);
            state.partner.assign(slots, 0);
            state.history.assign(slots, zero3());
            state.reverse_count.assign(n, 0);
            state.reverse_slot.assign(slots, 0);
            overflow = 0;
            const NeighborView lists = view();
            phase_done(ListPhase::clear);
#pragma omp parallel for schedule(dynamic, 64) num_threads(threads)
            for (int i = 0; i < n; ++i) build_half_list(particles, runs, grid, old, lists, skin, i);
            phase_done(ListPhase::half);
            if (!overflow) {
#pragma omp parallel for schedule(dynamic, 64) num_threads(threads)
                for (int j = 0; j < n; ++j) build_reverse_list(particles, runs, grid, lists, j);
                phase_done(ListPhase::reverse);
            }
            if (!overflow) break;
            state.capacity += state.capacity / 2;  // grow and build again from the same old lists
        }
        ++state.rebuilds;
    }

private:
    HostNeighborGrid grid_;
    std::vector<int> old_count_, old_partner_;
    std::vector<Vec3> old_history_;
};

}  // namespace silo
