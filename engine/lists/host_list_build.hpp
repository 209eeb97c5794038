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
    // Rebuilds s's lists from the particles `p` (a view of s), carrying every surviving pair's
    // history over. `view()` gives the neighbour view of s's current lists (with the caller's
    // scratch and `overflow`), `phase_done(ListPhase)` is called as each phase ends.
    template <class View, class PhaseDone>
    void rebuild(SimState& s, const ParticleView& p, int threads, int& overflow, View&& view, PhaseDone&& phase_done) {
        const int n = s.size();
        grid_.bin(p, s.runs, s.skin);
        phase_done(ListPhase::bin);
        const CellGridView g = grid_.view();
        // The current lists become the `old` lists whose histories are carried over.
        old_count_.swap(s.count);
        old_partner_.swap(s.partner);
        old_history_.swap(s.history);
        const NeighborView old = host_old_lists_view(n, s.capacity, old_count_, old_partner_, old_history_);
        if (s.capacity == 0) s.capacity = 16;
        const RunParams* runs = s.runs.data();
        const double skin = s.skin;
        for (;;) {
            const std::size_t slots = static_cast<std::size_t>(n) * s.capacity;
            s.count.assign(n, 0);
            s.partner.assign(slots, 0);
            s.history.assign(slots, zero3());
            s.reverse_count.assign(n, 0);
            s.reverse_slot.assign(slots, 0);
            overflow = 0;
            const NeighborView nb = view();
            phase_done(ListPhase::clear);
#pragma omp parallel for schedule(dynamic, 64) num_threads(threads)
            for (int i = 0; i < n; ++i) build_half_list(p, runs, g, old, nb, skin, i);
            phase_done(ListPhase::half);
            if (!overflow) {
#pragma omp parallel for schedule(dynamic, 64) num_threads(threads)
                for (int j = 0; j < n; ++j) build_reverse_list(p, runs, g, nb, j);
                phase_done(ListPhase::reverse);
            }
            if (!overflow) break;
            s.capacity += s.capacity / 2;  // grow and build again from the same old lists
        }
        ++s.rebuilds;
    }

private:
    HostNeighborGrid grid_;
    std::vector<int> old_count_, old_partner_;
    std::vector<Vec3> old_history_;
};

}  // namespace silo
