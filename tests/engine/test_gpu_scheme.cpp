// The GPU's step schedule stepped on the host (engine/cuda/gpu_step.hpp with the shared step
// kernels), checked bit for bit against the CPU backend on every machine, GPU or not.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <memory>
#include <vector>

#include "engine/core/host_views.hpp"
#include "engine/cuda/gpu_step.hpp"
#include "engine/lists/host_list_build.hpp"
#include "tests/engine/run_test_helpers.hpp"

namespace {

using namespace silo;
using namespace silo::run_test;
using silo::test::TempDir;

// The GPU's contact pass computes only the wall slots that wall_slot_listed names at each list
// build (within reach + twice the skin) and sets the others to no contact once (drop_wall_slot),
// and its particle pass ends one step and begins the next in one call (finish_and_begin). This
// stepper runs the GPU's scheme in the GPU's order (one begin, then per step: rebuild if due, all
// contacts, finish_and_begin for every particle; the last step's finish alone) with the shared
// step functions on the host, against the CPU backend (its own one-pass schedule,
// engine/cpu/cpu_step.hpp), so that the scheme itself is checked on every machine: a slot left
// out that would have touched, or a fused step that is not the two halves, changes the bits.
class HostGpuSchemeStepper {
public:
    explicit HostGpuSchemeStepper(const SimState& s) : s_(s) {
        d2_.assign(s_.size(), 0.0);
        max_overlap_.assign(s_.size(), 0.0);
        walls_.assign(s_.size());
        listed_.assign(static_cast<std::size_t>(s_.size()) * kWallSlots, 0);
        pairs_.assign(s_.partner.size());
    }

    void advance(std::int64_t steps) {
        if (!s_.forces_valid) {
            if (s_.capacity == 0) {
                rebuild();
            } else {
                lists_changed();
            }
            forces(false);
            s_.forces_valid = true;
        } else {
            lists_changed();  // the GPU builds its work list at upload
        }
        if (steps == 0) return;
        const RunParams* runs = s_.runs.data();
        for (int i = 0; i < s_.size(); ++i) begin_step(pview(), runs, i, s_.dt, s_.step + 1);
        for (std::int64_t k = 0; k < steps; ++k) {
            const ParticleView p = pview();
            double worst = 0.0;
            for (int i = 0; i < s_.size(); ++i) worst = std::max(worst, p.displacement2[i]);
            if (worst > rebuild_limit2(s_.skin)) rebuild();
            const bool last = k + 1 == steps;
            contacts();
            const NeighborView nb = nview();
            if (!last) {
                for (int i = 0; i < s_.size(); ++i) finish_and_begin(p, nb, runs, i, s_.dt, s_.step + 2);
            } else {
                for (int i = 0; i < s_.size(); ++i) finish_step(p, nb, runs, i, s_.dt, true);
            }
            ++s_.step;
        }
    }

    const SimState& state() const { return s_; }
    std::int64_t listed_slot_steps = 0, dropped_slots = 0;

private:
    ParticleView pview() { return host_particle_view(s_, d2_.data(), max_overlap_.data(), walls_); }
    NeighborView nview() {
        return host_neighbor_view(s_, pairs_.scratch(&overflow_));
    }

    // After every list build or upload: the wall slots listed.
    void lists_changed() { build_wall_list(); }

    void build_wall_list() {
        const ParticleView p = pview();
        for (int i = 0; i < s_.size(); ++i)
            for (int k = 0; k < kWallSlots; ++k) {
                const bool on = wall_slot_listed(p, s_.runs.data(), i, k, wall_list_margin(s_.skin));
                listed_[static_cast<std::size_t>(i) * kWallSlots + k] = on;
                if (!on) {
                    drop_wall_slot(p, i, k);
                    ++dropped_slots;
                }
            }
    }

    void rebuild() {
        lists_.rebuild(s_, pview(), 1, overflow_, [this] { return nview(); }, [](ListPhase) {});
        pairs_.assign(s_.partner.size());
        lists_changed();
    }

    void contacts() {
        const ParticleView p = pview();
        const NeighborView nb = nview();
        const RunParams* runs = s_.runs.data();
        for (int i = 0; i < s_.size(); ++i)
            for (int k = 0; k < nb.count[i]; ++k) pair_force_slot(p, nb, runs, i, k, s_.dt);
        for (int i = 0; i < s_.size(); ++i)
            for (int k = 0; k < kWallSlots; ++k)
                if (listed_[static_cast<std::size_t>(i) * kWallSlots + k]) {
                    wall_slot_force(p, runs, i, k, p.run[i], s_.dt);
                    ++listed_slot_steps;
                }
    }

    void forces(bool kick) {
        contacts();
        const NeighborView nb = nview();
        for (int i = 0; i < s_.size(); ++i) finish_step(pview(), nb, s_.runs.data(), i, s_.dt, kick);
    }

    SimState s_;
    HostListBuilder lists_;
    HostWallResults walls_;
    std::vector<double> d2_, max_overlap_;
    HostPairResults pairs_;
    std::vector<std::uint8_t> listed_;
    int overflow_ = 0;
};

TEST(GpuScheme, ListedWallSlotsAndFusedStepsGiveTheCpuBackendsBits) {
    TempDir tmp;
    const json fill = rod_fill(100, 11);
    ASSERT_EQ(run(parse_run_config(fill), tmp.sub("fill")).status, "completed");
    // A rotating discharge through a wide orifice, stopped early: rods on the turning bottom,
    // across the rim and falling through it, the state the two steppers start from.
    const json dj = discharge_of(fill, tmp.sub("fill/final_state.ckpt"), 0.04, 1.0, 0.1);
    ASSERT_EQ(run(parse_run_config(dj), tmp.sub("discharge")).status, "completed");
    const SimState start = load_state(tmp.sub("discharge/final_state.ckpt"));

    const std::int64_t steps = 30000;  // 0.3 s at dt = 1e-5
    std::unique_ptr<Backend> cpu = make_cpu_backend(1);
    cpu->upload(start);
    cpu->advance(steps);
    SimState every_slot;
    cpu->download(every_slot);
    HostGpuSchemeStepper listed(start);
    listed.advance(steps);

    int exits = 0;
    for (std::size_t i = 0; i < every_slot.exit_step.size(); ++i)
        exits += every_slot.exit_step[i] > start.step;
    std::printf("gpu scheme: %d exits and %lld rebuilds in %lld steps; %.2f listed wall slots per particle-step, "
                "%lld slots dropped at the builds\n",
                exits, static_cast<long long>(every_slot.rebuilds - start.rebuilds), static_cast<long long>(steps),
                static_cast<double>(listed.listed_slot_steps) / (static_cast<double>(steps) * start.size()),
                static_cast<long long>(listed.dropped_slots));
    EXPECT_GT(exits, 5);
    EXPECT_GT(every_slot.rebuilds - start.rebuilds, 10);
    expect_identical_states(every_slot, listed.state());
}

}  // namespace
