// BoundaryBodies::plan (engine/cpu/boundary_bodies.hpp): once per plan of the chunks, out of the
// step's translation unit.
#include "engine/cpu/boundary_bodies.hpp"

#include <algorithm>

namespace silo {

void BoundaryBodies::plan(const StepSchedule& sc, const int* partner, int n, bool spheres_only) {
    const int chunks = sc.chunks();
    spheres_only_ = spheres_only;
    chunks_.assign(chunks, Chunk{});
    const auto chunk_of = [&sc, chunks](int i) {
        int c = 0;
        while (c + 1 < chunks && i >= sc.chunk_end(c)) ++c;
        return c;
    };
    for (int u = 0; u < chunks; ++u)
        for (int c = sc.incoming_begin(u); c < sc.incoming_end(u); ++c) {
            const int owner = sc.incoming_owners()[c];  // in an earlier chunk
            const int mine = partner[sc.incoming_slot(c)];  // in chunk u
            chunks_[chunk_of(owner)].exports.push_back(owner);
            chunks_[u].imports.push_back(owner);
            chunks_[u].exports.push_back(mine);
            chunks_[chunk_of(owner)].imports.push_back(mine);
        }
    for (Chunk& ch : chunks_) {
        for (std::vector<int>* list : {&ch.exports, &ch.imports}) {
            std::sort(list->begin(), list->end());
            list->erase(std::unique(list->begin(), list->end()), list->end());
        }
        for (std::vector<PackedBody>& box : ch.outbox) box.resize(spheres_only ? 0 : ch.exports.size());
        for (std::vector<SphereMotion>& box : ch.motions) box.resize(spheres_only ? ch.exports.size() : 0);
        ch.ghosts.resize(ch.imports.size());
        ch.ghost_of.assign(n, -1);
        for (std::size_t q = 0; q < ch.imports.size(); ++q) ch.ghost_of[ch.imports[q]] = static_cast<int>(q);
    }
    for (Chunk& ch : chunks_)
        for (int i : ch.imports) {
            const Chunk& from = chunks_[chunk_of(i)];
            const auto at = std::lower_bound(from.exports.begin(), from.exports.end(), i);
            ch.source.push_back({chunk_of(i), static_cast<int>(at - from.exports.begin())});
        }
}

}  // namespace silo
