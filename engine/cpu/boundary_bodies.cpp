// BoundaryBodies::plan (engine/cpu/boundary_bodies.hpp): once per plan of the chunks, out of the
// step's translation unit.
#include "engine/cpu/boundary_bodies.hpp"

namespace silo {

void BoundaryBodies::plan(const StepSchedule& schedule, const int* partner, int n, bool spheres_only) {
    const int chunks = schedule.chunks();
    spheres_only_ = spheres_only;
    // Marks instead of sorted lists: a re-split every few dozen steps replans this on one thread
    // while the others wait, so it is kept to a few passes over the particles. The chunks' arrays
    // are reused (cleared, not freed), so their pages are not faulted in anew.
    chunks_.resize(chunks);
    constexpr int kMarked = -2;  // exported (place) or imported (ghost_of), its index not yet given
    std::vector<int> chunk_of(n), place(n, -1);  // a particle's chunk; its place in its chunk's outbox
    for (int c = 0; c < chunks; ++c)
        for (int i = schedule.chunk_begin(c); i < schedule.chunk_end(c); ++i) chunk_of[i] = c;
    for (Chunk& ch : chunks_) ch.ghost_of.assign(n, -1);  // -1: not imported
    for (int u = 0; u < chunks; ++u)
        for (int c = schedule.incoming_begin(u); c < schedule.incoming_end(u); ++c) {
            const int owner = schedule.incoming_owners()[c];      // in an earlier chunk
            const int mine = partner[schedule.incoming_slot(c)];  // in chunk u
            place[owner] = place[mine] = kMarked;           // both exported by their chunks
            chunks_[u].ghost_of[owner] = kMarked;
            chunks_[chunk_of[owner]].ghost_of[mine] = kMarked;
        }
    for (int c = 0; c < chunks; ++c) {
        Chunk& ch = chunks_[c];
        ch.exports.clear();
        for (int i = schedule.chunk_begin(c); i < schedule.chunk_end(c); ++i)
            if (place[i] == kMarked) {
                place[i] = static_cast<int>(ch.exports.size());
                ch.exports.push_back(i);
            }
    }
    for (Chunk& ch : chunks_) {
        ch.imports.clear();
        ch.source.clear();
        for (int i = 0; i < n; ++i)
            if (ch.ghost_of[i] == kMarked) {
                ch.ghost_of[i] = static_cast<int>(ch.imports.size());
                ch.imports.push_back(i);
                ch.source.push_back({chunk_of[i], place[i]});
            }
        for (std::vector<PackedBody>& box : ch.outbox) box.resize(spheres_only ? 0 : ch.exports.size());
        for (std::vector<SphereMotion>& box : ch.motions) box.resize(spheres_only ? ch.exports.size() : 0);
        ch.ghosts.resize(ch.imports.size());
    }
}

}  // namespace silo
