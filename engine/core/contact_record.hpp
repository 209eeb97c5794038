// One contact of a recorded step, as the backends report it and run.h5 stores it.
#pragma once

#include "engine/physics/vec3.hpp"

namespace silo {

// Partner codes of wall contacts in the snapshot contact list.
enum WallId : int { kWallSide = -1, kWallBottom = -2, kWallRim = -3 };

struct ContactRecord {
    int i;  // index into the snapshot's particle arrays
    int j;  // partner index, or a WallId
    Vec3 point;
    Vec3 force;  // on i
};

}  // namespace silo
