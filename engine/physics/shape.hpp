// Spherocylinder geometry and mass properties (PHYSICS.md, "Particles"). A sphere is the a = 0 case.
#pragma once

#include "engine/physics/hd.hpp"

namespace silo {

constexpr double kPi = 3.14159265358979323846;

struct ShapeProperties {
    double radius;      // r = d / 2
    double half_axis;   // a / 2, half the length of the core segment
    double volume;
    double mass;
    double inertia_parallel;       // about the symmetry axis
    double inertia_perpendicular;  // about an axis through the centre, perpendicular to it
    double equivalent_diameter;    // d* = (6 V / pi)^(1/3)
};

// d: sphero-diameter, a: core segment length (L - d), rho: material density.
SILO_HD ShapeProperties spherocylinder_properties(double d, double a, double rho) {
    const double r = 0.5 * d;
    const double vc = 4.0 / 3.0 * kPi * r * r * r;
    const double va = kPi * r * r * a;
    ShapeProperties p{};
    p.radius = r;
    p.half_axis = 0.5 * a;
    p.volume = vc + va;
    p.mass = rho * p.volume;
    p.inertia_parallel = rho * (0.4 * vc * r * r + 0.5 * va * r * r);
    const double cap = 0.5 * a + 3.0 * r / 8.0;
    p.inertia_perpendicular =
        rho * (83.0 / 320.0 * vc * r * r + vc * cap * cap + va * (3.0 * r * r + a * a) / 12.0);
    p.equivalent_diameter = cbrt(6.0 * p.volume / kPi);
    return p;
}

}  // namespace silo
