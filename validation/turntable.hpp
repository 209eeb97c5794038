// A sphere set down at rest on the rotating bottom (a turntable) first slips, then rolls without
// slipping; rolling on a turntable, its centre obeys dv/dt = (2/7) Omega e_z x v (friction is
// the only horizontal force, I = 2/5 m r^2), i.e. it runs on a circle at the angular rate
// (2/7) Omega with its contact point moving with the wall. The circle follows from the slipping
// phase, integrated here as a rigid sphere with Coulomb friction (an ODE independent of the
// engine).
#pragma once

#include "engine/core/backend.hpp"
#include "validation/check_row.hpp"

namespace silo::validation {

struct TurntableCircle {
    double cx, cy, radius;  // of the rolling motion (m)
    double t_stick;         // when slipping ends (s)
};

// Rigid sphere set down at rest at (R, 0) on a turntable of angular velocity Omega.
TurntableCircle turntable_ode(double R, double Omega, double mu, double g);

// The sphere at R = 5 cm on a bottom at 0.5 Hz, sampled from 30 ms to 230 ms.
Rows sphere_on_turntable(Backend& backend, const Tamper& tamper = {});

}  // namespace silo::validation
