#include "engine/lists/list_restore.hpp"

#include <omp.h>

#include <vector>

#include "engine/core/host_views.hpp"
#include "engine/lists/host_list_build.hpp"

namespace silo {

void restore_neighbor_lists(SimState& state) {
    if (state.capacity == 0) return;
    const int n = state.size();
    const std::vector<Vec3> x = state.x, axis = state.axis;
    const std::vector<Vec3> ref0 = state.ref_end0, ref1 = state.ref_end1;
    const std::int64_t rebuilds = state.rebuilds;
    const double skin = state.skin;
    // The configuration of the last listing, recovered from its ends: the centre between them and,
    // for a rod, the axis along them (a sphere's two ends are its centre).
    for (int i = 0; i < n; ++i) {
        const double half_axis = state.runs[state.run[i]].shape.half_axis;
        if (half_axis > 0.0) {
            state.x[i] = 0.5 * (ref0[i] + ref1[i]);
            state.axis[i] = (0.5 / half_axis) * (ref1[i] - ref0[i]);
        } else {
            state.x[i] = ref0[i];
        }
    }
    state.skin = skin * (1.0 + kRestoreSkinMargin);
    std::vector<double> displacement2(n, 0.0), max_overlap(n, 0.0);
    HostWallResults walls;
    walls.assign(static_cast<std::size_t>(n));
    int overflow = 0;
    HostListBuilder builder;
    const ParticleView particles = host_particle_view(state, displacement2.data(), max_overlap.data(), walls);
    const auto lists = [&] { return host_neighbor_view(state, {nullptr, nullptr, nullptr, &overflow}); };
    builder.rebuild(state, particles, omp_get_max_threads(), overflow, lists, [](ListPhase) {});
    state.x = x;
    state.axis = axis;
    state.skin = skin;
    state.ref_end0 = ref0;
    state.ref_end1 = ref1;
    state.rebuilds = rebuilds;
}

}  // namespace silo
