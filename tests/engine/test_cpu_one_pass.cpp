// The CPU backend's one-pass step (engine/cpu/cpu_step.hpp) against the shared kernels in their
// plain loops (engine/cpu/reference_stepper.hpp), the order the GPU follows too: bit for bit, for
// 1, 2 and 3 threads and either vector instructions, on the settled beds of bench/states with the
// orifice open and the bottom rotating, particles falling through the hole (exits, removals, lists
// rebuilt), in stretches of steps. And the comparison itself: a state one ulp away in one velocity is found different.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "engine/core/backend.hpp"
#include "engine/cpu/reference_stepper.hpp"
#include "engine/io/checkpoint.hpp"
#include "engine/protocols/particle_order.hpp"
#include "validation/state_compare.hpp"

namespace silo {
namespace {

const std::string kStates = std::string(SILO_SOURCE_DIR) + "/bench/states/";

// Every array a step writes that a later step or a checkpoint reads, the lists and counters too
// (both sides build their lists with the same builder).
bool same_state(const SimState& a, const SimState& b) { return validation::compare_states(a, b, true).values == 0; }

// A settled bed with a 60 mm orifice opened under it, the bottom at 0.64 Hz, the particles over
// the hole thrown down at 20 m/s (they cross z = 0 within a few hundred steps) and a shallow
// removal depth, so that a short run has exits, removals and rebuilds. "slabs:" before the file
// name: numbered by slab_order first, as a discharge numbers its fill's bed (other chunk bounds,
// other pairs across them).
SimState discharging_bed(const std::string& name) {
    const bool slabs = name.rfind("slabs:", 0) == 0;
    SimState s = read_checkpoint_state(kStates + (slabs ? name.substr(6) : name));
    if (slabs) renumber_particles(s, slab_order(s));
    RunParams& rp = s.runs.at(0);
    rp.silo.orifice_radius = 0.03;
    rp.silo.bottom_omega = 2.0 * M_PI * 0.64;
    rp.removal_depth = 0.002;
    for (int i = 0; i < s.size(); ++i)
        if (s.x[i].x * s.x[i].x + s.x[i].y * s.x[i].y < 0.03 * 0.03 && s.x[i].z < 0.02) s.v[i].z -= 20.0;
    s.forces_valid = false;  // the opened orifice changes the forces
    return s;
}

SimState run_backend(const SimState& start, int threads, const std::vector<int>& stretches,
                     CpuVectors vectors = best_cpu_vectors()) {
    auto b = make_cpu_backend(threads, vectors);
    b->upload(start);
    for (int steps : stretches) b->advance(steps);
    SimState end;
    b->download(end);
    return end;
}

SimState run_reference(const SimState& start, int threads, const std::vector<int>& stretches) {
    ReferenceStepper r(start, threads);
    for (int steps : stretches) r.advance(steps);
    return r.state();
}

class OnePass : public ::testing::TestWithParam<const char*> {};

TEST_P(OnePass, SameBitsAsTheSharedKernelsInTheirOwnLoops) {
    const SimState start = discharging_bed(GetParam());
    const std::vector<int> stretches = {1, 150, 199};
    const SimState ref = run_reference(start, 1, stretches);
    // The scenario does what it is meant to: particles left, some were removed, lists rebuilt.
    int exited = 0, removed = 0;
    for (int i = 0; i < ref.size(); ++i) {
        exited += ref.exit_step[i] >= 0;
        removed += !(ref.status[i] & kActive);
    }
    EXPECT_GT(exited, 5);
    EXPECT_GT(removed, 0);
    EXPECT_GT(ref.rebuilds, start.rebuilds);
    // The sphere contacts in lanes of the baseline's instructions and of AVX2 (where the CPU has
    // it): the same bits as the reference's one contact at a time.
    for (CpuVectors vectors : {CpuVectors::kBaseline, best_cpu_vectors()})
        for (int threads : {1, 2, 3})
            EXPECT_TRUE(same_state(run_backend(start, threads, stretches, vectors), ref))
                << threads << " thread(s), " << cpu_vectors_name(vectors);
}

TEST_P(OnePass, AStateOneUlpAwayIsFoundDifferent) {
    const SimState start = discharging_bed(GetParam());
    // Every velocity one ulp up: a single particle's nudge can be rounded away within the steps
    // (a free-falling particle's kicks absorb it), but not those of the particles in contact.
    SimState nudged = start;
    for (Vec3& v : nudged.v) v.x = std::nextafter(v.x, 1.0);
    const std::vector<int> stretches = {50};
    EXPECT_FALSE(same_state(run_backend(nudged, 2, stretches), run_reference(start, 1, stretches)));
}

INSTANTIATE_TEST_SUITE_P(Beds, OnePass,
                         ::testing::Values("spheres_n2000_seed1.ckpt", "rods3.3_n2000_seed1.ckpt",
                                           "slabs:spheres_n2000_seed1.ckpt", "slabs:rods3.3_n2000_seed1.ckpt"),
                         [](const auto& info) {
                             const std::string name = info.param;
                             const bool slabs = name.rfind("slabs:", 0) == 0;
                             const bool spheres = name[slabs ? 6 : 0] == 's';
                             return std::string(slabs ? "slabs_" : "") + (spheres ? "spheres" : "rods");
                         });

}  // namespace
}  // namespace silo
