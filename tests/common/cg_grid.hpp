// The coarse-graining grid of the tests of field files: 3 x 4 nodes over r < 5 cm, 0 < z < 20 cm,
// d* = 1 cm (fields small enough to fill and check by hand).
#pragma once

#include "analysis/coarse_graining.hpp"

namespace silo::test {

inline analysis::CgOptions small_grid() {
    analysis::CgOptions options;
    options.d_star = 0.01;
    options.grid.nr = 3;
    options.grid.nz = 4;
    options.grid.r_max = 0.05;
    options.grid.z_min = 0.0;
    options.grid.z_max = 0.2;
    return options;
}

}  // namespace silo::test
