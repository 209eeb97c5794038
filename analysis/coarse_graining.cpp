// Axisymmetric coarse graining: see coarse_graining.hpp and docs/analysis-coarse-graining.md.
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

#include "analysis/coarse_graining.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <array>
#include <cmath>
#include <exception>
#include <functional>
#include <memory>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <utility>

namespace silo::analysis {

namespace {

constexpr double kPi = std::numbers::pi;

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
constexpr std::array<int, kParticleComponents> kParticleHarmonic = {
    0, 0, 0, 1, 1, 0, 0, 2, 0, 2, 1, 1, 0, 2, 0, 2, 1, 1};

// Pure components of the contact stress (a general tensor): A, B as above, C = (T_rt - T_tr) / 2
// (h0), D = (T_rt + T_tr) / 2 (h2), then T_rz, T_tz, T_zr, T_zt (h1), T_zz (h0). At the node
// rt = C + D, tr = D - C.
enum ContactComponent : int {
    kContactA, kContactB, kContactC, kContactD,
    kContactRZ, kContactTZ, kContactZR, kContactZT, kContactZZ,
    kContactComponents
};
constexpr std::array<int, kContactComponents> kContactHarmonic = {0, 2, 0, 2, 1, 1, 1, 1, 0};

// Local cylindrical basis at a point; on the axis any azimuth will do (there kappa = 0, so only
// h0 survives and the result does not depend on it).
struct CylFrame {
    double rho, z;
    Eigen::Vector3d e_rho, e_theta;
};

CylFrame cylindrical_frame(const Eigen::Vector3d& x) {
    const double rho = std::sqrt(x.x() * x.x() + x.y() * x.y());
    const double c = rho > 0.0 ? x.x() / rho : 1.0;
    const double s = rho > 0.0 ? x.y() / rho : 0.0;
    return {rho, x.z(), Eigen::Vector3d(c, s, 0.0), Eigen::Vector3d(-s, c, 0.0)};
}

Eigen::Vector3d to_cylindrical(const CylFrame& f, const Eigen::Vector3d& v) {
    return {f.e_rho.dot(v), f.e_theta.dot(v), v.z()};
}

// Writes the six pure components of a symmetric tensor (cylindrical components at the source).
void put_symmetric_tensor(const Eigen::Matrix3d& t, double* out) {
    out[0] = 0.5 * (t(0, 0) + t(1, 1));
    out[1] = 0.5 * (t(0, 0) - t(1, 1));
    out[2] = t(2, 2);
    out[3] = t(0, 1);
    out[4] = t(0, 2);
    out[5] = t(1, 2);
}

// Nodes k = 0..n-1 at x0 + (k + 1/2) h strictly within half_width of x (empty: first > last).
// Clamped before the conversion, so that far-away x cannot overflow an int.
std::pair<int, int> nodes_within(double x, double half_width, double x0, double h, int n) {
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

    AzimuthalKernel(const CgGrid& grid, double width, double cutoff)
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

// Branch of a contact: the kernel runs from x_i (s = 0) to x_i - b (s = 1), i.e. to the partner's
// centre (particle-particle) or to the contact point (wall).
struct Branch {
    Eigen::Vector3d start, b, force;
};

Branch contact_branch(const CgSnapshot& snapshot, const CgContact& c) {
    const int n = static_cast<int>(snapshot.particles.size());
    if (c.i < 0 || c.i >= n || c.j >= n) throw std::out_of_range("CgContact index out of range");
    const Eigen::Vector3d& xi = snapshot.particles[c.i].x;
    const Eigen::Vector3d end = c.j >= 0 ? snapshot.particles[c.j].x : c.point;
    return {xi, xi - end, c.force_on_i};
}

// The automatic rule keeps the pointwise error of the line integral below ~3e-5 of the kernel
// peak for branches up to 4 w (rods of L = 20 mm); one point fewer errs ~30 times more, which
// shows as ~3 % in the divergence of the stress.
int line_points_for(const CgOptions& options, double branch_length, double width) {
    if (options.line_points > 0) return options.line_points;
    const int n = 2 + static_cast<int>(std::ceil(branch_length / width));
    return std::clamp(n, 3, 8);
}

// sigma_c = -f b^T int_0^1 phi(r - x_i + s b) ds, by Gauss-Legendre along the branch.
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

// Symmetric tensor at a node from its pure components A, B, zz, rt, rz, tz.
Eigen::Matrix3d symmetric_tensor_from(const double* c) {
    Eigen::Matrix3d m;
    m << c[0] + c[1], c[3], c[4],
         c[3], c[0] - c[1], c[5],
         c[4], c[5], c[2];
    return m;
}

Eigen::Matrix3d contact_tensor_from(const double* c) {
    Eigen::Matrix3d m;
    m << c[kContactA] + c[kContactB], c[kContactD] + c[kContactC], c[kContactRZ],
         c[kContactD] - c[kContactC], c[kContactA] - c[kContactB], c[kContactTZ],
         c[kContactZR], c[kContactZT], c[kContactZZ];
    return m;
}

void resize_fields(CgFields& f) {
    const std::size_t n = f.grid.size();
    f.number_density.assign(n, 0.0);
    f.packing_fraction.assign(n, 0.0);
    f.density.assign(n, 0.0);
    f.momentum.assign(n, Eigen::Vector3d::Zero());
    f.momentum_flux.assign(n, Eigen::Matrix3d::Zero());
    f.orientation_sum.assign(n, Eigen::Matrix3d::Zero());
    f.contact_stress.assign(n, Eigen::Matrix3d::Zero());
    f.velocity.assign(n, Eigen::Vector3d::Zero());
    f.kinetic_stress.assign(n, Eigen::Matrix3d::Zero());
    f.orientation.assign(n, Eigen::Matrix3d::Zero());
    f.nematic_order.assign(n, 0.0);
}

// Fields from the stage-2 results ([node][pure component]).
void copy_sums(const std::vector<double>& particle, const std::vector<double>& contact,
               CgFields& f) {
    for (int n = 0; n < f.grid.size(); ++n) {
        const double* p = &particle[static_cast<std::size_t>(n) * kParticleComponents];
        f.number_density[n] = p[kNumber];
        f.packing_fraction[n] = p[kVolume];
        f.density[n] = p[kMass];
        f.momentum[n] = {p[kMomentumR], p[kMomentumT], p[kMomentumZ]};
        f.momentum_flux[n] = symmetric_tensor_from(p + kFluxA);
        f.orientation_sum[n] = symmetric_tensor_from(p + kOrientA);
        f.contact_stress[n] = contact_tensor_from(&contact[static_cast<std::size_t>(n) * kContactComponents]);
    }
}

// The additive sums, f += weight * g.
void add_sums(CgFields& f, const CgFields& g, double weight) {
    for (int n = 0; n < f.grid.size(); ++n) {
        f.number_density[n] += weight * g.number_density[n];
        f.packing_fraction[n] += weight * g.packing_fraction[n];
        f.density[n] += weight * g.density[n];
        f.momentum[n] += weight * g.momentum[n];
        f.momentum_flux[n] += weight * g.momentum_flux[n];
        f.orientation_sum[n] += weight * g.orientation_sum[n];
        f.contact_stress[n] += weight * g.contact_stress[n];
    }
}

// The grid of valid options; throws std::invalid_argument otherwise.
const CgGrid& checked_grid(const CgOptions& options) {
    const CgGrid& g = options.grid;
    if (g.nr <= 0 || g.nz <= 0 || !(g.r_max > 0.0) || !(g.z_max > g.z_min))
        throw std::invalid_argument("CgGrid: needs nr, nz > 0, r_max > 0, z_max > z_min");
    if (options.line_points < 0) throw std::invalid_argument("CgOptions: line_points < 0");
    return g;
}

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

// ---------------------------------------------------------------------------------------------

double CgOptions::kernel_width() const {
    const double w = width > 0.0 ? width : 0.5 * d_star;
    if (!(w > 0.0)) throw std::invalid_argument("CgOptions: set d_star or width");
    return w;
}

double CgOptions::cutoff_distance() const { return cutoff > 0.0 ? cutoff : 4.0 * kernel_width(); }

CgFields make_empty_fields(const CgOptions& options) {
    checked_grid(options);
    CgFields f;
    f.grid = options.grid;
    f.width = options.kernel_width();
    f.cutoff = options.cutoff_distance();
    resize_fields(f);
    return f;
}

void finalize_fields(CgFields& f) {
    for (int n = 0; n < f.grid.size(); ++n) {
        const double rho = f.density[n];
        if (rho > 0.0) {
            f.velocity[n] = f.momentum[n] / rho;
            // sum m (v - V)(v - V) phi = M - P V^T - V P^T + rho V V^T = M - P P^T / rho.
            f.kinetic_stress[n] = -(f.momentum_flux[n] - f.momentum[n] * f.momentum[n].transpose() / rho);
        } else {
            f.velocity[n].setZero();
            f.kinetic_stress[n].setZero();
        }
        if (f.number_density[n] > 0.0) {
            f.orientation[n] = f.orientation_sum[n] / f.number_density[n];
            const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(f.orientation[n],
                                                                     Eigen::EigenvaluesOnly);
            f.nematic_order[n] = eig.eigenvalues().maxCoeff();
        } else {
            f.orientation[n].setZero();
            f.nematic_order[n] = 0.0;
        }
    }
}

// The kernel tables and both lattices, kept between snapshots: allocating and first touching
// the ~5 MB of lattice for every snapshot would cost a third of the time.
struct CoarseGrainer::Workspace {
    explicit Workspace(const CgOptions& options)
        : options(options),
          grid(checked_grid(options)),
          width(options.kernel_width()),
          cutoff(options.cutoff_distance()),
          kernel(grid, width, cutoff),
          particle_lattice(kernel),
          contact_lattice(kernel) {
        for (int points = 1; points < static_cast<int>(rules.size()); ++points)
            rules[points] = detail::gauss_legendre_01(points);
    }

    const detail::LineRule& rule(int points) {
        if (points < static_cast<int>(rules.size())) return rules[points];
        extra_rule = detail::gauss_legendre_01(points);
        return extra_rule;
    }

    CgOptions options;
    CgGrid grid;  // the kernel refers to it
    double width, cutoff;
    AzimuthalKernel kernel;
    RadialLattice<kParticleComponents> particle_lattice;
    RadialLattice<kContactComponents> contact_lattice;
    std::array<detail::LineRule, 9> rules;  // Gauss-Legendre rules by number of points
    detail::LineRule extra_rule;            // for line_points > 8
    std::vector<double> particle_sums, contact_sums;  // stage-2 results, [node][component]
};

CoarseGrainer::CoarseGrainer(const CgOptions& options)
    : workspace_(std::make_unique<Workspace>(options)) {}

CoarseGrainer::~CoarseGrainer() = default;
CoarseGrainer::CoarseGrainer(CoarseGrainer&&) noexcept = default;
CoarseGrainer& CoarseGrainer::operator=(CoarseGrainer&&) noexcept = default;

CgFields CoarseGrainer::operator()(const CgSnapshot& snapshot) {
    CgFields fields;
    (*this)(snapshot, fields);
    return fields;
}

void CoarseGrainer::operator()(const CgSnapshot& snapshot, CgFields& fields) {
    Workspace& ws = *workspace_;
    ws.particle_lattice.clear();
    for (const CgParticle& p : snapshot.particles) deposit_particle(ws.particle_lattice, p);

    ws.contact_lattice.clear();
    for (const CgContact& c : snapshot.contacts) {
        const Branch br = contact_branch(snapshot, c);
        const int points = line_points_for(ws.options, br.b.norm(), ws.width);
        deposit_contact(ws.contact_lattice, br, ws.rule(points));
    }

    ws.particle_lattice.convolve(kParticleHarmonic, ws.particle_sums);
    ws.contact_lattice.convolve(kContactHarmonic, ws.contact_sums);
    fields.grid = ws.grid;
    fields.width = ws.width;
    fields.cutoff = ws.cutoff;
    resize_fields(fields);
    copy_sums(ws.particle_sums, ws.contact_sums, fields);
    fields.snapshot_count = 1;
    fields.time = fields.time_first = fields.time_last = snapshot.time;
    finalize_fields(fields);
}

CgFields coarse_grain(const CgSnapshot& snapshot, const CgOptions& options) {
    // Setting a workspace up costs about as much as a snapshot (mostly the first touch of its
    // memory), so each thread keeps the last one and reuses it while the options stay the same.
    thread_local std::optional<std::pair<CgOptions, CoarseGrainer>> cache;
    if (!cache || !(cache->first == options)) cache.emplace(options, CoarseGrainer(options));
    return cache->second(snapshot);
}

CgAverager::CgAverager(const CgOptions& options) : sum_(make_empty_fields(options)) {}

void CgAverager::add(const CgFields& fields) {
    if (fields.grid != sum_.grid) throw std::invalid_argument("CgAverager: grid differs");
    const int weight = fields.snapshot_count;
    if (weight <= 0) return;
    add_sums(sum_, fields, weight);
    time_sum_ += weight * fields.time;
    if (sum_.snapshot_count == 0) {
        sum_.time_first = fields.time_first;
        sum_.time_last = fields.time_last;
    } else {
        sum_.time_first = std::min(sum_.time_first, fields.time_first);
        sum_.time_last = std::max(sum_.time_last, fields.time_last);
    }
    sum_.snapshot_count += weight;
}

CgFields CgAverager::result() const {
    if (sum_.snapshot_count == 0) throw std::logic_error("CgAverager: no snapshot added");
    CgFields mean = sum_;
    resize_fields(mean);
    add_sums(mean, sum_, 1.0 / sum_.snapshot_count);
    mean.time = time_sum_ / sum_.snapshot_count;
    finalize_fields(mean);
    return mean;
}

CgFields coarse_grain_average(std::span<const CgSnapshot> snapshots, const CgOptions& options) {
    CgAverager averager(options);  // validates the options
    // Blocks bound the memory held; inside a block the snapshots run in parallel (one workspace
    // per thread), and they are added in order afterwards, so the sum is the same for any thread
    // count. An exception cannot leave an OpenMP region: the first is kept and rethrown.
    constexpr std::size_t kBlock = 16;
    std::vector<CgFields> block(kBlock);
    std::exception_ptr error;
#pragma omp parallel
    {
        std::optional<CoarseGrainer> grain;
        detail::capture_exception(error, [&] { grain.emplace(options); });
        for (std::size_t start = 0; start < snapshots.size(); start += kBlock) {
            const long count = static_cast<long>(std::min(kBlock, snapshots.size() - start));
#pragma omp for schedule(dynamic, 1)
            for (long k = 0; k < count; ++k)
                if (grain) detail::capture_exception(error, [&] { (*grain)(snapshots[start + k], block[k]); });
#pragma omp single
            if (!error)
                for (long k = 0; k < count; ++k) averager.add(block[k]);
        }
    }
    if (error) std::rethrow_exception(error);
    return averager.result();
}

std::vector<std::size_t> snapshots_in_window(std::span<const CgSnapshot> snapshots,
                                             double t_begin, double t_end) {
    std::vector<std::size_t> selected;
    for (std::size_t k = 0; k < snapshots.size(); ++k)
        if (snapshots[k].time >= t_begin && snapshots[k].time < t_end) selected.push_back(k);
    return selected;
}

CgFields coarse_grain_window(std::span<const CgSnapshot> snapshots, double centre,
                             double half_width, const CgOptions& options) {
    const std::vector<std::size_t> selected =
        snapshots_in_window(snapshots, centre - half_width, centre + half_width);
    if (selected.empty()) throw std::invalid_argument("coarse_grain_window: no snapshot in window");
    // Contiguous when the snapshots are in time order; otherwise gather them.
    if (selected.back() - selected.front() + 1 == selected.size())
        return coarse_grain_average(snapshots.subspan(selected.front(), selected.size()), options);
    std::vector<CgSnapshot> gathered;
    for (std::size_t k : selected) gathered.push_back(snapshots[k]);
    return coarse_grain_average(gathered, options);
}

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

namespace detail {

void capture_exception(std::exception_ptr& first, const std::function<void()>& work) {
    try {
        work();
    } catch (...) {
#pragma omp critical(silo_cg_capture_exception)
        if (!first) first = std::current_exception();
    }
}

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
