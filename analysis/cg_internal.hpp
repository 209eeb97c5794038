// The kernel of the coarse graining (coarse_graining.hpp), shared by its sources: cg_kernel.cpp
// (kernel tables, deposit of particles and contacts), coarse_graining.cpp (snapshots and their
// averages), cg_fields.cpp (fields from the sums), cg_reference.cpp (the brute-force reference).
// Internal to analysis/.
//
// Why the azimuthal average is analytic: the 3-D Gaussian of a source at cylindrical (rho, theta_s,
// z_s), seen from a node at (r, theta, z), is
//   N exp(-(z - z_s)^2 / 2w^2) exp(-(r - rho)^2 / 2w^2) exp(-kappa (1 - cos(theta - theta_s))),
// kappa = r rho / w^2, N = (2 pi w^2)^(-3/2). Its average over theta, weighted by cos(n (theta -
// theta_s)), is the same product with the last factor replaced by h_n = I_n(kappa) e^{-kappa}.
// The cylindrical components of a vector or tensor at the node are cosines and sines of
// (theta - theta_s) times its components at the source, so every azimuthally averaged component
// is a sum of "pure" source components, each multiplying one harmonic h_0, h_1 or h_2 (the sine
// terms cancel: the kernel is even in theta - theta_s).
//
// Why two stages: the kernel factorises into a z part, exp(-(z - z_s)^2 / 2w^2), and a radial part
// R_n(r, rho) = N exp(-(r - rho)^2 / 2w^2) h_n(r rho / w^2). Stage 1 spreads each source over the
// four nearest points rho_m of a fine radial lattice (step w / 8) with cubic Lagrange weights,
// carrying its exact z profile on the grid rows; stage 2 gives each grid column r the lattice
// points within the cutoff weighted by the exact R_n(r, rho_m). The only approximation is the
// cubic interpolation of R_n in rho (error ~1e-5 of the peak); it makes the cost per source
// 4 x (z nodes) instead of (r nodes) x (z nodes), with the 30k contacts of a snapshot needing
// ~4 sources (line points) each.
#pragma once

#include <Eigen/Dense>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <numbers>
#include <utility>
#include <vector>

#include "analysis/coarse_graining.hpp"

namespace silo::analysis::cg_internal {

inline constexpr double kPi = std::numbers::pi;

// Pure components deposited by a particle, and the harmonic each one multiplies. A symmetric
// tensor T (components at the source) enters as A = (T_rr + T_tt) / 2 (h0), B = (T_rr - T_tt) / 2
// (h2), T_zz (h0), T_rt (h2), T_rz (h1), T_tz (h1): at the node, rr = A + B, tt = A - B.
enum ParticleComponent : int {
    kNumber, kVolume, kMass,
    kMomentumR, kMomentumT, kMomentumZ,
    kFluxA, kFluxB, kFluxZZ, kFluxRT, kFluxRZ, kFluxTZ,
    kOrientA, kOrientB, kOrientZZ, kOrientRT, kOrientRZ, kOrientTZ,
    kParticleComponents
};
inline constexpr std::array<int, kParticleComponents> kParticleHarmonic = {
    0, 0, 0, 1, 1, 0, 0, 2, 0, 2, 1, 1, 0, 2, 0, 2, 1, 1};

// Pure components of the contact stress (a general tensor): A, B as above, C = (T_rt - T_tr) / 2
// (h0), D = (T_rt + T_tr) / 2 (h2), then T_rz, T_tz, T_zr, T_zt (h1), T_zz (h0). At the node
// rt = C + D, tr = D - C.
enum ContactComponent : int {
    kContactA, kContactB, kContactC, kContactD,
    kContactRZ, kContactTZ, kContactZR, kContactZT, kContactZZ,
    kContactComponents
};
inline constexpr std::array<int, kContactComponents> kContactHarmonic = {0, 2, 0, 2, 1, 1, 1, 1, 0};

// Local cylindrical basis at a point; on the axis any azimuth will do (there kappa = 0, so only
// h0 survives and the result does not depend on it).
struct CylFrame {
    double rho, z;
    Eigen::Vector3d e_rho, e_theta;
};

inline CylFrame cylindrical_frame(const Eigen::Vector3d& x) {
    const double rho = std::sqrt(x.x() * x.x() + x.y() * x.y());
    const double c = rho > 0.0 ? x.x() / rho : 1.0;
    const double s = rho > 0.0 ? x.y() / rho : 0.0;
    return {rho, x.z(), Eigen::Vector3d(c, s, 0.0), Eigen::Vector3d(-s, c, 0.0)};
}

inline Eigen::Vector3d to_cylindrical(const CylFrame& f, const Eigen::Vector3d& v) {
    return {f.e_rho.dot(v), f.e_theta.dot(v), v.z()};
}

// Writes the six pure components of a symmetric tensor (cylindrical components at the source).
inline void put_symmetric_tensor(const Eigen::Matrix3d& t, double* out) {
    out[0] = 0.5 * (t(0, 0) + t(1, 1));
    out[1] = 0.5 * (t(0, 0) - t(1, 1));
    out[2] = t(2, 2);
    out[3] = t(0, 1);
    out[4] = t(0, 2);
    out[5] = t(1, 2);
}

// Nodes k = 0..n-1 at x0 + (k + 1/2) h strictly within half_width of x (empty: first > last).
// Clamped before the conversion, so that far-away x cannot overflow an int.
inline std::pair<int, int> nodes_within(double x, double half_width, double x0, double h, int n) {
    const double first = std::floor((x - half_width - x0) / h - 0.5) + 1.0;
    const double last = std::ceil((x + half_width - x0) / h - 0.5) - 1.0;
    return {static_cast<int>(std::clamp(first, 0.0, static_cast<double>(n))),
            static_cast<int>(std::clamp(last, -1.0, n - 1.0))};
}

// What both stages share for one grid and kernel: the radial lattice, the exact radial kernel
// R_n(r_i, rho_m) between grid columns and lattice points, and the z recurrence constants.
class AzimuthalKernel {
public:
    static constexpr int kGhost = 2;               // lattice points at rho < 0 (axis stencil)
    static constexpr double kStepsPerWidth = 8.0;  // lattice step w / 8

    AzimuthalKernel(const CgGrid& grid, double width, double cutoff);

    double lattice_rho(int m) const { return (m - kGhost) * step; }

    // Four lattice points around rho and their cubic Lagrange weights; false when the source is
    // too far from the axis to reach any grid column.
    bool stencil(double rho, int& first, double weight[4]) const {
        const double u = rho / step + kGhost;
        if (!(u < lattice_size - 2)) return false;  // also rejects NaN
        const int m = static_cast<int>(u);          // u >= kGhost > 0: truncation is floor
        const double t = u - m;  // position within [rho_m, rho_m+1)
        first = m - 1;
        weight[0] = -t * (t - 1.0) * (t - 2.0) / 6.0;
        weight[1] = (t + 1.0) * (t - 1.0) * (t - 2.0) / 2.0;
        weight[2] = -(t + 1.0) * t * (t - 2.0) / 2.0;
        weight[3] = (t + 1.0) * t * (t - 1.0) / 6.0;
        return true;
    }

    // exp(-(z_j - z)^2 / 2w^2) on the rows z_first..z_last by the exact recurrence
    // g_{j+1} = g_j a_j, a_{j+1} = a_j exp(-(dz/w)^2) (two exponentials per source).
    void z_profile(double z, int z_first, int z_last, double* g_out) const {
        const double u = (grid.z(z_first) - z) * inv_w;
        double g = std::exp(-0.5 * u * u);
        double ratio = std::exp(-u * dz_over_w - 0.5 * dz_over_w * dz_over_w);
        for (int iz = z_first; iz <= z_last; ++iz) {
            g_out[iz - z_first] = g;
            g *= ratio;
            ratio *= z_ratio_step;
        }
    }

    // R_n(r_ir, rho_m), n = 0, 1, 2; zero beyond the cutoff.
    const double* radial(int ir, int m) const {
        return &radial_[(static_cast<std::size_t>(ir) * lattice_size + m) * 3];
    }
    std::pair<int, int> lattice_range(int ir) const { return lattice_range_[ir]; }

    const CgGrid& grid;
    const double cutoff;
    const double step;
    const int lattice_size;

private:
    double inv_w, dz_over_w, z_ratio_step;
    std::vector<double> radial_;                      // [column][lattice point][n]
    std::vector<std::pair<int, int>> lattice_range_;  // lattice points within the cutoff
};

// Stage 1 accumulator for K pure components: [lattice point][grid row][component].
template <int K>
class RadialLattice {
public:
    explicit RadialLattice(const AzimuthalKernel& kernel)
        : kernel_(kernel),
          row_size_(static_cast<std::size_t>(kernel.grid.nz) * K),
          sums_(kernel.lattice_size * row_size_, 0.0),
          g_(kernel.grid.nz) {}

    void clear() { std::fill(sums_.begin(), sums_.end(), 0.0); }

    // A point source at (rho, z) with pure components `pure` (the kernel normalisation and
    // harmonics come in stage 2).
    void add(double rho, double z, const std::array<double, K>& pure) {
        if (!std::isfinite(z)) return;
        const CgGrid& grid = kernel_.grid;
        const auto [z_first, z_last] = nodes_within(z, kernel_.cutoff, grid.z_min, grid.dz(), grid.nz);
        int m_first;
        double weight[4];
        if (z_first > z_last || !kernel_.stencil(rho, m_first, weight)) return;
        kernel_.z_profile(z, z_first, z_last, g_.data());
        // The four lattice rows are row_size_ apart; within each, nodes z_first.. are contiguous.
        double* __restrict out0 = sums_.data() + m_first * row_size_ + z_first * K;
        double* __restrict out1 = out0 + row_size_;
        double* __restrict out2 = out1 + row_size_;
        double* __restrict out3 = out2 + row_size_;
        for (int j = 0; j <= z_last - z_first; ++j, out0 += K, out1 += K, out2 += K, out3 += K) {
            const double c0 = weight[0] * g_[j], c1 = weight[1] * g_[j];
            const double c2 = weight[2] * g_[j], c3 = weight[3] * g_[j];
#pragma omp simd
            for (int k = 0; k < K; ++k) {
                out0[k] += c0 * pure[k];
                out1[k] += c1 * pure[k];
                out2[k] += c2 * pure[k];
                out3[k] += c3 * pure[k];
            }
        }
    }

    // Stage 2: out [node][component] = sum over lattice points within the cutoff of
    // R_{n(k)}(r, rho_m) times the lattice sums.
    void convolve(const std::array<int, K>& harmonic, std::vector<double>& out) const {
        const CgGrid& grid = kernel_.grid;
        out.assign(static_cast<std::size_t>(grid.size()) * K, 0.0);
        for (int ir = 0; ir < grid.nr; ++ir) {
            double* __restrict column = out.data() + static_cast<std::size_t>(grid.index(ir, 0)) * K;
            const auto [m_first, m_last] = kernel_.lattice_range(ir);
            for (int m = m_first; m <= m_last; ++m) {
                const double* radial = kernel_.radial(ir, m);
                double weight[K];
                for (int k = 0; k < K; ++k) weight[k] = radial[harmonic[k]];
                const double* __restrict in = sums_.data() + m * row_size_;
                for (int iz = 0; iz < grid.nz; ++iz) {
#pragma omp simd
                    for (int k = 0; k < K; ++k) column[iz * K + k] += weight[k] * in[iz * K + k];
                }
            }
        }
    }

private:
    const AzimuthalKernel& kernel_;
    std::size_t row_size_;
    std::vector<double> sums_;
    std::vector<double> g_;  // z profile of the current source
};

void deposit_particle(RadialLattice<kParticleComponents>& lattice, const CgParticle& p);

// Branch of a contact: the kernel runs from x_i (s = 0) to x_i - b (s = 1), i.e. to the partner's
// centre (particle-particle) or to the contact point (wall).
struct Branch {
    Eigen::Vector3d start, b, force;
};

// Throws std::out_of_range for a contact index outside the particles.
Branch contact_branch(const CgSnapshot& snapshot, const CgContact& c);

// The automatic rule keeps the pointwise error of the line integral below ~3e-5 of the kernel
// peak for branches up to 4 w (rods of L = 20 mm); one point fewer errs ~30 times more, which
// shows as ~3 % in the divergence of the stress.
int line_points_for(const CgOptions& options, double branch_length, double width);

// sigma_c = -f b^T int_0^1 phi(r - x_i + s b) ds, by Gauss-Legendre along the branch.
void deposit_contact(RadialLattice<kContactComponents>& lattice, const Branch& br,
                     const detail::LineRule& rule);

// ---- Fields from the sums (cg_fields.cpp) ------------------------------------------------------

// Every field of f sized to its grid, zero.
void resize_fields(CgFields& f);

// Fields from the stage-2 results ([node][pure component]).
void copy_sums(const std::vector<double>& particle, const std::vector<double>& contact,
               CgFields& f);

// The additive sums, f += weight * g.
void add_sums(CgFields& f, const CgFields& g, double weight);

// The grid of valid options; throws std::invalid_argument otherwise.
const CgGrid& checked_grid(const CgOptions& options);

}  // namespace silo::analysis::cg_internal
