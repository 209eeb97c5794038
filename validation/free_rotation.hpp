// A free symmetric top (rod L/d = 3.3, no gravity, no contacts) against Euler's equations.
// Body frame (e1, e2, e3 = symmetry axis), I1 = I2 = I_perp, I3 = I_par:
//   I1 w1' = (I1 - I3) w2 w3,  I1 w2' = (I3 - I1) w3 w1,  w3 = const,
// so (w1, w2) turns about e3 at Omega_b = w3 (I3 - I1) / I1 (negative for a rod: I3 < I1).
// In space L is constant and the axis precesses about it at |L| / I1 at a fixed angle.
// Also: |L| and the kinetic energy 1/2 omega . L conserved, omega consistent with de/dt.
#pragma once

#include <cstdint>

#include "engine/core/backend.hpp"
#include "validation/check_row.hpp"

namespace silo::validation {

// Body angular velocity (30, -20, 50) rad/s from a generic orientation, for `steps` steps of dt
// (1e-6 s: 100000 steps; 1e-4 s: 2000 steps).
Rows symmetric_top(Backend& backend, double dt, std::int64_t steps, const Tamper& tamper = {});

// A free sphere (I_par = I_perp) keeps its angular velocity and angular momentum over 0.1 s.
// (Its orientation enters no force and the engine does not integrate it for spheres, so only
// omega, L and the position are checked.)
Rows free_sphere(Backend& backend, const Tamper& tamper = {});

}  // namespace silo::validation
