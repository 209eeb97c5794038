// The brute-force reference of the coarse graining, for validation (coarse_graining.hpp).
#include <cmath>
#include <stdexcept>

#include "analysis/cg_internal.hpp"

namespace silo::analysis {

using namespace cg_internal;

namespace {

// Exact line integral of the (untruncated) Gaussian: int_0^1 N exp(-|p + s b|^2 / 2w^2) ds with
// p = x - x_i, by completing the square in s.
double gaussian_line_integral(const Eigen::Vector3d& p, const Eigen::Vector3d& b, double w,
                              double norm) {
    const double b2 = b.squaredNorm();
    if (b2 == 0.0) return norm * std::exp(-p.squaredNorm() / (2.0 * w * w));
    const double beta = std::sqrt(b2);
    const double s0 = -p.dot(b) / b2;  // s of the point of the line closest to x
    const double perp2 = std::max(p.squaredNorm() - p.dot(b) * p.dot(b) / b2, 0.0);
    const double scale = beta / (std::sqrt(2.0) * w);
    return norm * std::exp(-perp2 / (2.0 * w * w)) * std::sqrt(kPi / 2.0) * (w / beta) *
           (std::erf(scale * (1.0 - s0)) - std::erf(-scale * s0));
}

}  // namespace

CgFields coarse_grain_reference(const CgSnapshot& snapshot, const CgOptions& options,
                                int azimuthal_points) {
    if (azimuthal_points <= 0) throw std::invalid_argument("azimuthal_points must be > 0");
    CgFields f = make_empty_fields(options);
    const double w = f.width;
    const double norm = std::pow(2.0 * kPi * w * w, -1.5);
    std::vector<Branch> branches;
    for (const CgContact& c : snapshot.contacts) branches.push_back(contact_branch(snapshot, c));

    for (int ir = 0; ir < f.grid.nr; ++ir) {
        for (int iz = 0; iz < f.grid.nz; ++iz) {
            const int n = f.grid.index(ir, iz);
            for (int k = 0; k < azimuthal_points; ++k) {
                const double theta = 2.0 * kPi * (k + 0.5) / azimuthal_points;
                const Eigen::Vector3d x(f.grid.r(ir) * std::cos(theta),
                                        f.grid.r(ir) * std::sin(theta), f.grid.z(iz));
                // Columns: the local cylindrical basis (e_r, e_t, e_z) at the sample point.
                Eigen::Matrix3d basis;
                basis << std::cos(theta), -std::sin(theta), 0.0,
                         std::sin(theta), std::cos(theta), 0.0,
                         0.0, 0.0, 1.0;
                double number = 0.0, volume = 0.0, mass = 0.0;
                Eigen::Vector3d momentum = Eigen::Vector3d::Zero();
                Eigen::Matrix3d flux = Eigen::Matrix3d::Zero(), orient = Eigen::Matrix3d::Zero(),
                                contact = Eigen::Matrix3d::Zero();
                for (const CgParticle& p : snapshot.particles) {
                    const double phi = norm * std::exp(-(x - p.x).squaredNorm() / (2.0 * w * w));
                    number += phi;
                    volume += p.volume * phi;
                    mass += p.mass * phi;
                    momentum += p.mass * phi * p.v;
                    flux += p.mass * phi * p.v * p.v.transpose();
                    orient += phi * p.axis * p.axis.transpose();
                }
                for (const Branch& br : branches)
                    contact -= gaussian_line_integral(x - br.start, br.b, w, norm) * br.force *
                               br.b.transpose();
                const double a = 1.0 / azimuthal_points;
                f.number_density[n] += a * number;
                f.packing_fraction[n] += a * volume;
                f.density[n] += a * mass;
                f.momentum[n] += a * basis.transpose() * momentum;
                f.momentum_flux[n] += a * basis.transpose() * flux * basis;
                f.orientation_sum[n] += a * basis.transpose() * orient * basis;
                f.contact_stress[n] += a * basis.transpose() * contact * basis;
            }
        }
    }
    f.snapshot_count = 1;
    f.time = f.time_first = f.time_last = snapshot.time;
    finalize_fields(f);
    return f;
}

}  // namespace silo::analysis
