// Coulomb friction on the bottom plane with gravity tilted by theta (an inclined plane), against
// rigid-body theory with mu = 0.5:
//  - a rod lying flat with its axis along the slope cannot roll: it sticks for tan(theta) < mu
//    (displacement only the elastic stretch of the tangential springs, m g sin(theta) / (2 k_t),
//    and no creep) and above slides with a = g (sin(theta) - mu cos(theta));
//  - a sphere rolls without slipping for tan(theta) < 7/2 mu with a = 5/7 g sin(theta) and
//    omega = v / r; above it slips with a = g (sin(theta) - mu cos(theta)) and angular
//    acceleration 5 mu g cos(theta) / (2 r).
#pragma once

#include "engine/core/backend.hpp"
#include "validation/check_row.hpp"

namespace silo::validation {

// The angles (degrees) the self-test and the test suite check.
inline constexpr double kRodStickAngles[] = {10.0, 14.0, 20.0, 25.0, 26.3};
inline constexpr double kRodSlideAngles[] = {27.0, 30.0, 40.0};
inline constexpr double kSphereRollAngles[] = {10.0, 30.0, 55.0};
inline constexpr double kSphereSlipAngles[] = {65.0, 75.0};

// theta below atan(mu) = 26.57 degrees. Above 15 degrees the tangential springs start preloaded
// with their static stretch (as after a slow tilt): a sudden tilt overshoots the static friction
// by the springs' underdamped response (1.82 times for the rod), see incline.cpp.
Rows rod_sticks(Backend& backend, double theta_degrees, const Tamper& tamper = {});
// theta above atan(mu).
Rows rod_slides(Backend& backend, double theta_degrees, const Tamper& tamper = {});
// theta below atan(7/2 mu) = 60.3 degrees.
Rows sphere_rolls(Backend& backend, double theta_degrees, const Tamper& tamper = {});
// theta above atan(7/2 mu).
Rows sphere_slips(Backend& backend, double theta_degrees, const Tamper& tamper = {});

}  // namespace silo::validation
