// The CPU backend's step schedule (engine/cpu/step_schedule.hpp) on the settled sphere bed: every
// cross slot is listed once as incoming by the chunk that holds its partner, in the order the
// reactions must enter the partners' sums (partner, then owner, ascending); and a rebalance by
// measured times moves the bound towards the slower chunk, and only when the chunks differ by more
// than the tolerance. (That no result depends on the bounds is test_cpu_one_pass's part.)
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "engine/core/host_views.hpp"
#include "engine/cpu/step_schedule.hpp"
#include "engine/io/checkpoint.hpp"
#include "engine/lists/host_list_build.hpp"

namespace silo {
namespace {

struct Bed {
    SimState s;
    std::vector<double> displacement2, max_overlap;
    HostWallResults walls;
    int overflow = 0;
    HostListBuilder lists;

    Bed() : s(read_checkpoint_state(std::string(SILO_SOURCE_DIR) + "/bench/states/spheres_n2000_seed1.ckpt")) {
        displacement2.assign(s.size(), 0.0);
        max_overlap.assign(s.size(), 0.0);
        walls.assign(s.size());
        lists.rebuild(s, particles(), 1, overflow, [this] { return neighbors(); }, [](ListPhase) {});
    }
    ParticleView particles() { return host_particle_view(s, displacement2.data(), max_overlap.data(), walls); }
    NeighborView neighbors() { return host_neighbor_view(s, {nullptr, nullptr, nullptr, &overflow}); }
};

TEST(StepSchedule, EveryCrossSlotComesInOnceToThePartnersChunkInSumOrder) {
    Bed bed;
    const NeighborView nb = bed.neighbors();
    for (int chunks : {2, 3}) {
        StepSchedule sc;
        sc.plan(bed.particles(), nb, bed.s.runs.data(), bed.s.skin, chunks);
        ASSERT_EQ(sc.chunks(), chunks);
        ASSERT_GT(sc.cross_slots(), 0u);
        std::vector<int> seen(bed.s.partner.size(), 0);
        for (int t = 0; t < chunks; ++t) {
            int last_partner = -1, last_owner = -1;
            for (int c = sc.incoming_begin(t); c < sc.incoming_end(t); ++c) {
                const int slot = sc.incoming_slot(c);
                const int j = nb.partner[slot], owner = slot_owner(nb, slot);
                EXPECT_GE(j, sc.chunk_begin(t));
                EXPECT_LT(j, sc.chunk_end(t));
                EXPECT_LT(owner, sc.chunk_begin(t));  // before every owner of the chunk itself
                EXPECT_TRUE(j > last_partner || (j == last_partner && owner > last_owner));
                last_partner = j;
                last_owner = owner;
                ++seen[slot];
            }
        }
        for (std::size_t c = 0; c < sc.cross_slots(); ++c) EXPECT_EQ(seen[sc.cross_slot(static_cast<int>(c))], 1);
        int incoming = 0;
        for (int v : seen) incoming += v;
        EXPECT_EQ(static_cast<std::size_t>(incoming), sc.cross_slots());
    }
}

TEST(StepSchedule, RebalanceMovesTheBoundTowardsTheSlowerChunkBeyondTheTolerance) {
    Bed bed;
    const NeighborView nb = bed.neighbors();
    StepSchedule sc;
    sc.plan(bed.particles(), nb, bed.s.runs.data(), bed.s.skin, 2);
    const int first = sc.chunk_end(0);

    const double balanced[] = {1.0, 1.01};  // within 1.02 of the mean: left as it is
    EXPECT_FALSE(sc.rebalance(nb, balanced, 1.02));
    EXPECT_EQ(sc.chunk_end(0), first);

    const double second_slower[] = {1.0, 3.0};  // the upper chunk must give particles away
    EXPECT_TRUE(sc.rebalance(nb, second_slower, 1.02));
    const int moved_up = sc.chunk_end(0);
    EXPECT_GT(moved_up, first);

    const double first_slower[] = {3.0, 1.0};
    EXPECT_TRUE(sc.rebalance(nb, first_slower, 1.02));
    EXPECT_LT(sc.chunk_end(0), moved_up);
}

}  // namespace
}  // namespace silo
