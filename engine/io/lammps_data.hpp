// A silo state as a LAMMPS data file for `atom_style sphere` (read by LAMMPS's read_data, SI
// units): the box, one atom type, Atoms (id type diameter density x y z) and Velocities
// (id vx vy vz wx wy wz). Only spheres can be written: LAMMPS's sphere style has no elongated
// particle with the same contact geometry as a spherocylinder.
#pragma once

#include <stdexcept>
#include <string>

#include "engine/core/sim_state.hpp"

namespace silo {

// The state cannot be written as asked (a spherocylinder, a batch, no particle left).
class LammpsExportError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

struct LammpsDataSummary {
    int atoms = 0;          // particles written: active and not yet exited
    int skipped = 0;        // particles of the state left out (exited or removed)
    double diameter = 0.0;  // m
    double density = 0.0;   // kg/m^3
    double box_lo[3] = {0.0, 0.0, 0.0};
    double box_hi[3] = {0.0, 0.0, 0.0};
};

// The data file's text. Atom ids are 1, 2, ... in the order of the state's particles (the
// n-th written particle gets id n). Numbers are written with 17 significant digits, so they
// read back as the same doubles. The box spans the silo's cross-section and, in z, from
// depth_below_in_diameters particle diameters under the bottom plate (room for particles
// leaving the orifice) to a diameter above the highest particle.
std::string lammps_data_text(const SimState& s, const std::string& title, LammpsDataSummary* summary = nullptr,
                             double depth_below_in_diameters = 10.0);

}  // namespace silo
