// Starting states of the two protocols (PHYSICS.md, "Silo"):
//  - fill: a dilute gas of non-overlapping particles with random orientations in the closed silo;
//  - discharge: the final state of a fill, with the orifice opened and the bottom rotating.
#pragma once

#include <cstdint>

#include "engine/core/config.hpp"
#include "engine/core/sim_state.hpp"

namespace silo {

// Portable seeded generator (xoshiro256**, seeded by splitmix64): the same numbers on every
// platform and compiler, unlike the standard distributions.
class Rng {
public:
    explicit Rng(std::uint64_t seed);
    std::uint64_t next();
    double uniform();  // [0, 1)

private:
    std::uint64_t s_[4];
};

// Particles on a lattice of spacing lattice_spacing_ratio * L inside the cylinder, stacked
// upwards from the bottom, each jittered inside its cell and randomly oriented (uniform on the
// sphere), at rest. Bounding spheres of diameter L never overlap.
SimState make_fill_gas(const RunConfig& config);

// Loads the final state of a fill (its final_state.ckpt), checks that the particles are the
// ones this config describes, opens the orifice, starts the rotation, resets the clock and numbers
// the particles of a bed wider than tall by vertical slabs (engine/protocols/particle_order.hpp).
SimState make_discharge_start(const RunConfig& config);

// Packing fraction of the settled bed (particle volume of centres in a central slab over the
// slab volume) and the column height (top of the highest particles).
struct PackingReport {
    double column_height;
    double packing_fraction;
};
PackingReport measure_packing(const SimState& state);

}  // namespace silo
