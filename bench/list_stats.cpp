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
    SimState state = read_checkpoint_state(argv[1]);
    if (argc == 3)
        for (RunParams& rp : state.runs) rp.silo.orifice_radius = std::stod(argv[2]);
    long long wall_listed = 0, rim_listed = 0, rim_searched = 0, rim_touching = 0;
    std::map<int, int> half, reverse, walls_touching;
    long long slots = 0, beyond = 0, touching = 0;
    for (int i = 0; i < state.size(); ++i) {
        ++half[state.count[i]];
        ++reverse[state.reverse_count[i]];
        const ShapeProperties& sh = state.runs[state.run[i]].shape;
        const BodyState a{state.x[i], state.axis[i], state.v[i], state.omega[i], sh.half_axis, sh.radius};
        const RunParams& params = state.runs[state.run[i]];
        int touching_walls = 0;
        for (int k = 0; k < kWallSlots; ++k) {
            Vec3 history =
                state.wall_history[static_cast<std::size_t>(i) * kWallSlots + k];  // a copy: the state is not stepped
            touching_walls += wall_slot_contact(params.contact, params.silo, a, k, history, state.dt).overlap > 0.0;
        }
        ++walls_touching[touching_walls];
        if ((state.status[i] & kActive) != 0) {
            for (int k = 0; k < kWallSlots; ++k) {
                const bool listed = wall_slot_in_reach(params.silo, a, k, wall_list_margin(state.skin));
                wall_listed += listed;
                if (k == kRim) rim_listed += listed;
            }
            rim_searched += rim_needs_search(params.silo, a);
            Vec3 history = zero3();
            rim_touching += wall_slot_contact(params.contact, params.silo, a, kRim, history, state.dt).overlap > 0.0;
        }
        for (int k = 0; k < state.count[i]; ++k) {
            const int j = state.partner[static_cast<std::size_t>(i) * state.capacity + k];
            const ShapeProperties& sj = state.runs[state.run[j]].shape;
            const BodyState b{state.x[j], state.axis[j], state.v[j], state.omega[j], sj.half_axis, sj.radius};
            const double bound = a.radius + b.radius + a.half_axis + b.half_axis;
            ++slots;
            beyond += norm2(a.x - b.x) >= bound * bound;
            touching += closest_approach(a, b).touching;
        }
    }
    nlohmann::json r;
    r["particles"] = state.size();
    r["capacity"] = state.capacity;
    r["slots"] = slots;
    r["slots_per_particle"] = state.size() ? double(slots) / state.size() : 0.0;
    r["touching_fraction"] = slots ? double(touching) / slots : 0.0;
    r["beyond_centre_bound_fraction"] = slots ? double(beyond) / slots : 0.0;
    // Entry k: how many particles have a list of length k.
    const auto histogram = [](const std::map<int, int>& counts) {
        std::vector<int> v(counts.empty() ? 0 : counts.rbegin()->first + 1, 0);
        for (const auto& [len, m] : counts) v[len] = m;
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
