// Everything the step kernels need to know about one run (one silo). A batch of independent runs
// shares the particle arrays; each particle carries the index of its run.
#pragma once

#include "engine/physics/contact_params.hpp"
#include "engine/physics/integrator.hpp"
#include "engine/physics/shape.hpp"
#include "engine/physics/walls.hpp"

namespace silo {

struct RunParams {
    ShapeProperties shape;
    ContactParams contact;
    SiloGeometry silo;
    Vec3 gravity;          // acceleration of gravity, (0, 0, -g) in the silo
    double removal_depth;  // exited particles below z = -removal_depth are removed
    Vec3 grid_offset;      // where this run's silo sits in the shared cell grid of a batch
};

SILO_HD Inertia inertia_of(const RunParams& params) {
    return symmetric_top(params.shape.inertia_parallel, params.shape.inertia_perpendicular);
}

}  // namespace silo
