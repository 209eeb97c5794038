#include "engine/lists/list_restore.hpp"

#include <omp.h>

#include <vector>

#include "engine/core/host_views.hpp"
#include "engine/lists/host_list_build.hpp"

namespace silo {

void restore_neighbor_lists(SimState& s) {
    if (s.capacity == 0) return;
    const int n = s.size();
    const std::vector<Vec3> x = s.x, axis = s.axis;
    const std::vector<Vec3> ref0 = s.ref_end0, ref1 = s.ref_end1;
    const std::int64_t rebuilds = s.rebuilds;
    const double skin = s.skin;
    // The configuration of the last listing, recovered from its ends: the centre between them and,
    // for a rod, the axis along them (a sphere's two ends are its centre).
    for (int i = 0; i < n; ++i) {
        const double h = s.runs[s.run[i]].shape.half_axis;
        if (h > 0.0) {
            s.x[i] = 0.5 * (ref0[i] + ref1[i]);
            s.axis[i] = (0.5 / h) * (ref1[i] - ref0[i]);
        } else {
            s.x[i] = ref0[i];
        }
    }
    s.skin = skin * (1.0 + kRestoreSkinMargin);
    std::vector<double> displacement2(n, 0.0), max_overlap(n, 0.0);
    HostWallResults walls;
    walls.assign(static_cast<std::size_t>(n));
    int overflow = 0;
    HostListBuilder builder;
    const ParticleView p = host_particle_view(s, displacement2.data(), max_overlap.data(), walls);
    const auto lists = [&] { return host_neighbor_view(s, {nullptr, nullptr, nullptr, &overflow}); };
    builder.rebuild(s, p, omp_get_max_threads(), overflow, lists, [](ListPhase) {});
    s.x = x;
    s.axis = axis;
    s.skin = skin;
    s.ref_end0 = ref0;
    s.ref_end1 = ref1;
    s.rebuilds = rebuilds;
}

}  // namespace silo
