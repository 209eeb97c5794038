// The CPU backend's pass over a chunk (engine/cpu/cpu_step.hpp): its incoming cross slots, then
// its particles in ascending order, spheres in blocks (engine/cpu/sphere_block.hpp), rods one by
// one.
#pragma once

#include "engine/cpu/cpu_step.hpp"
#include "engine/cpu/sphere_block.hpp"

namespace silo {

// A chunk's incoming slots `first` ... `last` - 1 (StepSchedule; history[c]: the chunk's copies),
// their reactions added to the partners' sums in that order: sphere runs in lanes, rods one by one.
inline void cpu_incoming_range(const ParticleView& particles, const NeighborView& lists, const FusedStep& step,
                               const int* owners, const int* slots, Vec3* history, int first, int last,
                               SphereBlockScratch& scratch) {
    for (int c = first; c < last;) {
        const int run = particles.run[owners[c]];
        int c1 = c + 1;
        while (c1 < last && particles.run[owners[c1]] == run) ++c1;
        if (step.runs[run].shape.half_axis == 0.0) {
            if (step.vectors == CpuVectors::kAvx2)
                cpu_sphere_incoming_avx2(particles, lists, step, owners, slots, history, c, c1, scratch);
            else
                cpu_sphere_incoming(particles, lists, step, owners, slots, history, c, c1, scratch);
        } else {
            for (int k = c; k < c1; ++k) {
                if (k + kCrossAhead < c1) __builtin_prefetch(&other_chunk_body(step, owners[k + kCrossAhead]));
                add_incoming(particles, lists, step, owners[k], slots[k], history[k]);
            }
        }
        c = c1;
    }
}

// The fused steps of particles begin ... end - 1 of a chunk ending at chunk_end, in ascending
// order: spheres in blocks of one run (cpu_sphere_block), rods one by one (cpu_rod_step). The
// scratch holds kBlockOwners particles' slots. Returns the largest squared end displacement.
inline double cpu_fused_range(const ParticleView& particles, const NeighborView& lists, const FusedStep& step,
                              int begin, int end, int chunk_end, SphereBlockScratch& scratch) {
    double worst = 0.0;
    for (int i = begin; i < end;) {
        const int run = particles.run[i];
        const bool sphere = step.run_shape == RunShape::kSpheres ||
                            (step.run_shape == RunShape::kAny && step.runs[run].shape.half_axis == 0.0);
        double d2;
        if (sphere) {
            int i1 = i + 1;
            while (i1 < end && i1 - i < kBlockOwners && particles.run[i1] == run) ++i1;
            d2 = cpu_sphere_block_of(particles, lists, step, i, i1, chunk_end, scratch);
            i = i1;
        } else {
            d2 = cpu_rod_step(particles, lists, step, i, chunk_end);
            ++i;
        }
        worst = worst < d2 ? d2 : worst;
    }
    return worst;
}

}  // namespace silo
