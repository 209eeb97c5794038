// Turns one recorded step's per-slot results into the snapshot contact list. Shared by the
// backends once their arrays are on the host.
#pragma once

#include <vector>

#include "engine/core/contact_record.hpp"
#include "engine/physics/walls.hpp"

namespace silo {

inline int wall_code_of_slot(int slot) {
    if (slot == kSideEnd0 || slot == kSideEnd1) return kWallSide;
    if (slot == kBottomEnd0 || slot == kBottomEnd1) return kWallBottom;
    return kWallRim;
}

// Pair slots in contact (i < j, force on i) then the wall contacts of i, for i in order.
inline std::vector<ContactRecord> collect_contacts(int n, int capacity, const std::vector<int>& count,
                                                   const std::vector<int>& partner,
                                                   const std::vector<double>& pair_overlap,
                                                   const std::vector<Vec3>& pair_point,
                                                   const std::vector<Vec3>& pair_force,
                                                   const std::vector<double>& wall_overlap,
                                                   const std::vector<Vec3>& wall_point,
                                                   const std::vector<Vec3>& wall_force) {
    std::vector<ContactRecord> out;
    for (int i = 0; i < n; ++i) {
        const int base = i * capacity;
        for (int k = 0; k < count[i]; ++k)
            if (pair_overlap[base + k] > 0.0)
                out.push_back({i, partner[base + k], pair_point[base + k], pair_force[base + k]});
        for (int w = 0; w < kWallSlots; ++w) {
            const int slot = i * kWallSlots + w;
            if (wall_overlap[slot] > 0.0) out.push_back({i, wall_code_of_slot(w), wall_point[slot], wall_force[slot]});
        }
    }
    return out;
}

}  // namespace silo
