// list_stats: what the neighbour lists of a checkpoint hold, the numbers a GPU work split
// depends on: slots per particle, the lengths of the half and reverse lists, how many slots
// touch and how many are beyond the centre bound, and how many wall slots each particle touches
// (until 51496ca a wall entry of the GPU's contact pass ran a particle's five wall slots in
// series; each listed slot is an entry of its own now). With an orifice radius, the state's bottom
// is opened to it (as bench_gpu's discharge does) and the rim slots are counted: listed for the
// GPU's contact pass (wall_slot_in_reach, margin wall_list_margin), searched along the core
// (rim_needs_search: past every bound) and touching. Prints JSON.
//   list_stats STATE.ckpt [ORIFICE_RADIUS_M]
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/core/state_view.hpp"
#include "engine/core/step_kernels.hpp"
#include "engine/io/checkpoint.hpp"
#include "engine/physics/particle_contact.hpp"
#include "engine/physics/walls.hpp"

int main(int argc, char** argv) {
    using namespace silo;
    if (argc != 2 && argc != 3) {
        std::fprintf(stderr, "usage: %s STATE.ckpt [ORIFICE_RADIUS_M]\n", argv[0]);
        return 2;
    }
    SimState s = read_checkpoint_state(argv[1]);
    if (argc == 3)
        for (RunParams& rp : s.runs) rp.silo.orifice_radius = std::stod(argv[2]);
    long long wall_listed = 0, rim_listed = 0, rim_searched = 0, rim_touching = 0;
    std::map<int, int> half, reverse, walls_touching;
    long long slots = 0, beyond = 0, touching = 0;
    for (int i = 0; i < s.size(); ++i) {
        ++half[s.count[i]];
        ++reverse[s.reverse_count[i]];
        const ShapeProperties& sh = s.runs[s.run[i]].shape;
        const BodyState a{s.x[i], s.axis[i], s.v[i], s.omega[i], sh.half_axis, sh.radius};
        const RunParams& rp = s.runs[s.run[i]];
        int touching_walls = 0;
        for (int k = 0; k < kWallSlots; ++k) {
            Vec3 history = s.wall_history[static_cast<std::size_t>(i) * kWallSlots + k];  // a copy: the state is not stepped
            touching_walls += wall_slot_contact(rp.contact, rp.silo, a, k, history, s.dt).overlap > 0.0;
        }
        ++walls_touching[touching_walls];
        if ((s.status[i] & kActive) != 0) {
            for (int k = 0; k < kWallSlots; ++k) {
                const bool listed = wall_slot_in_reach(rp.silo, a, k, wall_list_margin(s.skin));
                wall_listed += listed;
                if (k == kRim) rim_listed += listed;
            }
            rim_searched += rim_needs_search(rp.silo, a);
            Vec3 history = zero3();
            rim_touching += wall_slot_contact(rp.contact, rp.silo, a, kRim, history, s.dt).overlap > 0.0;
        }
        for (int k = 0; k < s.count[i]; ++k) {
            const int j = s.partner[static_cast<std::size_t>(i) * s.capacity + k];
            const ShapeProperties& sj = s.runs[s.run[j]].shape;
            const BodyState b{s.x[j], s.axis[j], s.v[j], s.omega[j], sj.half_axis, sj.radius};
            const double bound = a.radius + b.radius + a.half_axis + b.half_axis;
            ++slots;
            beyond += norm2(a.x - b.x) >= bound * bound;
            touching += closest_approach(a, b).touching;
        }
    }
    nlohmann::json r;
    r["particles"] = s.size();
    r["capacity"] = s.capacity;
    r["slots"] = slots;
    r["slots_per_particle"] = s.size() ? double(slots) / s.size() : 0.0;
    r["touching_fraction"] = slots ? double(touching) / slots : 0.0;
    r["beyond_centre_bound_fraction"] = slots ? double(beyond) / slots : 0.0;
    // Entry k: how many particles have a list of length k.
    const auto histogram = [](const std::map<int, int>& h) {
        std::vector<int> v(h.empty() ? 0 : h.rbegin()->first + 1, 0);
        for (const auto& [len, m] : h) v[len] = m;
        return v;
    };
    r["half_list_lengths"] = histogram(half);
    r["reverse_list_lengths"] = histogram(reverse);
    r["wall_slots_touching"] = histogram(walls_touching);
    r["wall_slots_listed"] = wall_listed;
    r["rim_slots_listed"] = rim_listed;
    r["rim_slots_searched"] = rim_searched;
    r["rim_slots_touching"] = rim_touching;
    std::printf("%s\n", r.dump(2).c_str());
}
