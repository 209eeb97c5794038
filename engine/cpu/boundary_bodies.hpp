// The bodies that one chunk of the CPU backend's pass (engine/cpu/cpu_step.hpp) reads from another:
// those of the cross slots' partners (for the owners' chunks) and of the incoming slots' owners
// (for the partners' chunks). They move between the threads the way a domain-decomposed code moves
// its ghost atoms, in one bulk copy a step, not contact by contact:
//   - at the end of its pass each chunk copies the bodies it exports (those of its particles that
//     begin the next step and another chunk reads) into its outbox, one contiguous array;
//   - at the start of its pass each chunk copies the bodies it imports from the other chunks'
//     outboxes into its own ghost array, and its contacts read them there.
// So no chunk ever reads the packed bodies another chunk writes, and no line of those is shared
// between cores: only the outboxes cross, whole, once a step. Read where they lay (each contact
// waiting for a line the other core had written, and each line then taken back for the owner's
// next write), the same bodies made the particles near a chunk's bound take about twice as long
// as the others (docs/decisions/cpu-backend-speed.md). The outboxes alternate by step (the parity)
// so that no chunk writes the one another is still copying from. When every run is of spheres only
// what a sphere's step changes crosses (centre, velocity, angular velocity, activity: 80 bytes, not
// the 128 of a packed body); the rest of a ghost (axis, radius, half axis, never changed by a
// sphere's step) is set when the outboxes are primed. Either way the contacts see the same values,
// so the same bits.
#pragma once

#include <array>
#include <utility>
#include <vector>

#include "engine/cpu/cpu_step.hpp"
#include "engine/cpu/step_schedule.hpp"

namespace silo {

class BoundaryBodies {
public:
    // Which bodies each chunk exports and imports, from the schedule's cross slots (after each
    // plan or rebalance); `partner` is the lists' partner array, n the particle count;
    // `spheres_only`: every run is of spheres. The outboxes are then empty until prime().
    void plan(const StepSchedule& schedule, const int* partner, int n, bool spheres_only);

    // Fills the outboxes of `parity` from `bodies` (those of the step about to be computed), where
    // no chunk's last pass has: after a plan, and when the step's bodies were packed anew.
    void prime(const PackedBody* bodies, int parity) {
        for (Chunk& ch : chunks_) {
            if (spheres_only_) {
                for (std::size_t q = 0; q < ch.imports.size(); ++q) ch.ghosts[q] = bodies[ch.imports[q]];
                for (std::size_t k = 0; k < ch.exports.size(); ++k)
                    ch.motions[parity][k] = motion_of(bodies[ch.exports[k]]);
            } else {
                for (std::size_t k = 0; k < ch.exports.size(); ++k) ch.outbox[parity][k] = bodies[ch.exports[k]];
            }
        }
    }

    // At the start of the pass of `chunk`: its ghost copies from the outboxes of `parity`.
    void gather(int chunk, int parity) {
        Chunk& ch = chunks_[chunk];
        if (spheres_only_) {
            for (std::size_t q = 0; q < ch.source.size(); ++q) {
                const SphereMotion& m = chunks_[ch.source[q].first].motions[parity][ch.source[q].second];
                PackedBody& ghost = ch.ghosts[q];
                ghost.body.x = m.x;
                ghost.body.v = m.v;
                ghost.body.omega = m.omega;
                ghost.active = m.active;
            }
        } else {
            for (std::size_t q = 0; q < ch.source.size(); ++q)
                ch.ghosts[q] = chunks_[ch.source[q].first].outbox[parity][ch.source[q].second];
        }
    }

    // At the end of the pass of `chunk`: the bodies it exports, of the step it began (next_bodies),
    // into its outbox of `parity` (the next step's).
    void publish(int chunk, const PackedBody* next_bodies, int parity) {
        Chunk& ch = chunks_[chunk];
        if (spheres_only_) {
            for (std::size_t k = 0; k < ch.exports.size(); ++k)
                ch.motions[parity][k] = motion_of(next_bodies[ch.exports[k]]);
        } else {
            for (std::size_t k = 0; k < ch.exports.size(); ++k) ch.outbox[parity][k] = next_bodies[ch.exports[k]];
        }
    }

    // The ghost copies of `chunk` and, by particle, where a particle of another chunk lies among them.
    const PackedBody* ghosts(int chunk) const { return chunks_[chunk].ghosts.data(); }
    const int* ghost_of(int chunk) const { return chunks_[chunk].ghost_of.data(); }

private:
    // What a sphere's step changes of its packed body.
    struct SphereMotion {
        Vec3 x, v, omega;
        int active;
    };
    static SphereMotion motion_of(const PackedBody& b) { return {b.body.x, b.body.v, b.body.omega, b.active}; }

    struct Chunk {
        std::vector<int> exports, imports;         // particle indices, ascending
        std::vector<std::pair<int, int>> source;   // per import: the exporting chunk, the place in its outbox
        // Per parity, by export: whole bodies, or with spheres only their motions.
        std::array<std::vector<PackedBody>, 2> outbox;
        std::array<std::vector<SphereMotion>, 2> motions;
        std::vector<PackedBody> ghosts;            // by import
        std::vector<int> ghost_of;                 // by particle: its import's index, -1 if none
    };
    std::vector<Chunk> chunks_;
    bool spheres_only_ = false;
};

}  // namespace silo
