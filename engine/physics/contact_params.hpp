// Contact-law coefficients derived from the material parameters (PHYSICS.md, "Contact law").
#pragma once

#include <cmath>

#include "engine/physics/hd.hpp"

namespace silo {

struct ContactParams {
    double kn;       // normal stiffness (N/m)
    double gamma_n;  // normal damping (kg/s)
    double kt;       // tangential stiffness (N/m)
    double gamma_t;  // tangential damping (kg/s)
    double mu;       // Coulomb friction coefficient
};

// kn = kn_factor * m g / d;  gamma_n = sqrt(2 kn m / ((pi / ln e)^2 + 1)), i.e. restitution e
// for a head-on collision of two equal free particles (reduced mass m / 2).
SILO_HD ContactParams derive_contact_params(double mass, double d, double g, double kn_factor,
                                            double restitution, double kt_over_kn,
                                            double gammat_over_gamman, double mu) {
    ContactParams params{};
    params.kn = kn_factor * mass * g / d;
    const double pl = 3.14159265358979323846 / log(restitution);
    params.gamma_n = sqrt(2.0 * params.kn * mass / (pl * pl + 1.0));
    params.kt = kt_over_kn * params.kn;
    params.gamma_t = gammat_over_gamman * params.gamma_n;
    params.mu = mu;
    return params;
}

}  // namespace silo
