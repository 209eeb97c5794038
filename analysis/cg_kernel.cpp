// The kernel tables of the coarse graining and the deposit of particles and contacts on the
// radial lattice (stage 1; cg_internal.hpp explains the two stages), with the special functions
// and quadrature they use.
#include <stdexcept>

#include "analysis/cg_internal.hpp"

namespace silo::analysis {

namespace cg_internal {

AzimuthalKernel::AzimuthalKernel(const CgGrid& grid, double width, double cutoff)
    : grid(grid),
      cutoff(cutoff),
      step(width / kStepsPerWidth),
      lattice_size(static_cast<int>(std::ceil((grid.r_max + cutoff) / step)) + kGhost + 3),
      inv_w(1.0 / width),
      dz_over_w(grid.dz() / width),
      z_ratio_step(std::exp(-dz_over_w * dz_over_w)),
      radial_(static_cast<std::size_t>(grid.nr) * lattice_size * 3, 0.0),
      lattice_range_(grid.nr) {
    const double norm = std::pow(2.0 * kPi * width * width, -1.5);
    for (int ir = 0; ir < grid.nr; ++ir) {
        const double r = grid.r(ir);
        int first = lattice_size, last = -1;
        for (int m = 0; m < lattice_size; ++m) {
            const double rho = lattice_rho(m);
            if (std::abs(r - rho) >= cutoff) continue;
            first = std::min(first, m);
            last = std::max(last, m);
            // At rho < 0 R_n continues analytically: R_n(r, -rho) = (-1)^n R_n(r, rho).
            const double a = std::abs(rho);
            const double gauss = norm * std::exp(-0.5 * (r - a) * (r - a) * inv_w * inv_w);
            const detail::ScaledBessel h = detail::scaled_bessel_i012(r * a * inv_w * inv_w);
            double* v = &radial_[(static_cast<std::size_t>(ir) * lattice_size + m) * 3];
            v[0] = gauss * h.i0;
            v[1] = (rho < 0.0 ? -1.0 : 1.0) * gauss * h.i1;
            v[2] = gauss * h.i2;
        }
        lattice_range_[ir] = {first, last};
    }
}

void deposit_particle(RadialLattice<kParticleComponents>& lattice, const CgParticle& p) {
    const CylFrame f = cylindrical_frame(p.x);
    const Eigen::Vector3d v = to_cylindrical(f, p.v);
    const Eigen::Vector3d l = to_cylindrical(f, p.axis);
    std::array<double, kParticleComponents> pure;
    pure[kNumber] = 1.0;
    pure[kVolume] = p.volume;
    pure[kMass] = p.mass;
    pure[kMomentumR] = p.mass * v[0];
    pure[kMomentumT] = p.mass * v[1];
    pure[kMomentumZ] = p.mass * v[2];
    put_symmetric_tensor(p.mass * v * v.transpose(), &pure[kFluxA]);
    put_symmetric_tensor(l * l.transpose(), &pure[kOrientA]);
    lattice.add(f.rho, f.z, pure);
}

Branch contact_branch(const CgSnapshot& snapshot, const CgContact& c) {
    const int n = static_cast<int>(snapshot.particles.size());
    if (c.i < 0 || c.i >= n || c.j >= n) throw std::out_of_range("CgContact index out of range");
    const Eigen::Vector3d& xi = snapshot.particles[c.i].x;
    const Eigen::Vector3d end = c.j >= 0 ? snapshot.particles[c.j].x : c.point;
    return {xi, xi - end, c.force_on_i};
}

int line_points_for(const CgOptions& options, double branch_length, double width) {
    if (options.line_points > 0) return options.line_points;
    const int n = 2 + static_cast<int>(std::ceil(branch_length / width));
    return std::clamp(n, 3, 8);
}

void deposit_contact(RadialLattice<kContactComponents>& lattice, const Branch& br,
                     const detail::LineRule& rule) {
    for (std::size_t q = 0; q < rule.s.size(); ++q) {
        const Eigen::Vector3d point = br.start - rule.s[q] * br.b;
        const CylFrame f = cylindrical_frame(point);
        const Eigen::Vector3d fc = to_cylindrical(f, br.force);
        const Eigen::Vector3d bc = -rule.weight[q] * to_cylindrical(f, br.b);
        std::array<double, kContactComponents> pure;
        pure[kContactA] = 0.5 * (fc[0] * bc[0] + fc[1] * bc[1]);
        pure[kContactB] = 0.5 * (fc[0] * bc[0] - fc[1] * bc[1]);
        pure[kContactC] = 0.5 * (fc[0] * bc[1] - fc[1] * bc[0]);
        pure[kContactD] = 0.5 * (fc[0] * bc[1] + fc[1] * bc[0]);
        pure[kContactRZ] = fc[0] * bc[2];
        pure[kContactTZ] = fc[1] * bc[2];
        pure[kContactZR] = fc[2] * bc[0];
        pure[kContactZT] = fc[2] * bc[1];
        pure[kContactZZ] = fc[2] * bc[2];
        lattice.add(f.rho, f.z, pure);
    }
}

}  // namespace cg_internal

namespace detail {

using cg_internal::kPi;

ScaledBessel scaled_bessel_i012(double x) {
    ScaledBessel h{};
    if (x < 3.75) {
        // Power-series fits for I0 and I1 / x (A&S 9.8.1, 9.8.3), then the scaling.
        const double y = (x / 3.75) * (x / 3.75);
        const double i0 =
            1.0 + y * (3.5156229 + y * (3.0899424 + y * (1.2067492 + y * (0.2659732 +
                  y * (0.0360768 + y * 0.0045813)))));
        const double i1_over_x =
            0.5 + y * (0.87890594 + y * (0.51498869 + y * (0.15084934 + y * (0.02658733 +
                  y * (0.00301532 + y * 0.00032411)))));
        const double scale = std::exp(-x);
        h.i0 = i0 * scale;
        h.i1 = x * i1_over_x * scale;
        h.i2 = (i0 - 2.0 * i1_over_x) * scale;  // recurrence I2 = I0 - 2 I1 / x
    } else {
        // Asymptotic fits for sqrt(x) e^{-x} I_n (A&S 9.8.2, 9.8.4): no overflow for large x.
        const double u = 3.75 / x;
        const double s0 =
            0.39894228 + u * (0.01328592 + u * (0.00225319 + u * (-0.00157565 + u * (0.00916281 +
            u * (-0.02057706 + u * (0.02635537 + u * (-0.01647633 + u * 0.00392377)))))));
        const double s1 =
            0.39894228 + u * (-0.03988024 + u * (-0.00362018 + u * (0.00163801 + u * (-0.01031555 +
            u * (0.02282967 + u * (-0.02895312 + u * (0.01787654 + u * -0.00420059)))))));
        const double inv_sqrt = 1.0 / std::sqrt(x);
        h.i0 = s0 * inv_sqrt;
        h.i1 = s1 * inv_sqrt;
        h.i2 = h.i0 - 2.0 * h.i1 / x;
    }
    return h;
}

LineRule gauss_legendre_01(int points) {
    if (points <= 0) throw std::invalid_argument("gauss_legendre_01: points must be > 0");
    LineRule rule;
    // P_n(x) and its derivative by the three-term recurrence.
    const auto legendre = [points](double x) {
        double p0 = 1.0, p1 = x;
        for (int m = 2; m <= points; ++m) {
            const double p2 = ((2 * m - 1) * x * p1 - (m - 1) * p0) / m;
            p0 = p1;
            p1 = p2;
        }
        return std::pair{p1, points * (x * p1 - p0) / (x * x - 1.0)};
    };
    for (int k = 0; k < points; ++k) {
        // Newton iteration from the usual first guess; converges in a few steps.
        double x = std::cos(kPi * (k + 0.75) / (points + 0.5));
        for (int iteration = 0; iteration < 50; ++iteration) {
            const auto [p, dp] = legendre(x);
            const double step = p / dp;
            x -= step;
            if (std::abs(step) < 1e-15) break;
        }
        const double derivative = legendre(x).second;
        // Map [-1, 1] -> [0, 1]; the weight 2 / ((1 - x^2) P_n'^2) halves with the interval.
        rule.s.push_back(0.5 * (1.0 - x));
        rule.weight.push_back(1.0 / ((1.0 - x * x) * derivative * derivative));
    }
    return rule;
}

}  // namespace detail

}  // namespace silo::analysis
