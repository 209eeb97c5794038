// Coarse graining, orifice averages, a_eff and the HDF5 output, each against an expectation that
// does not come from the code under test (a closed form, a brute-force reference, a hand-built
// equilibrium).

#include "analysis/cg_output.hpp"
#include "analysis/coarse_graining.hpp"
#include "analysis/orifice_averages.hpp"

#include <gtest/gtest.h>
#include <hdf5.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace {

using namespace silo::analysis;
using Eigen::Matrix3d;
using Eigen::Vector3d;

constexpr double kPi = std::numbers::pi;
constexpr double kG = 9.8;
constexpr double kRhoP = 620.0;
constexpr double kD = 9.9e-3;  // sphere diameter (PHYSICS.md), d* = d
const double kSphereVolume = kPi * kD * kD * kD / 6.0;
const double kSphereMass = kRhoP * kSphereVolume;

CgParticle particle(long id, const Vector3d& x, const Vector3d& v = Vector3d::Zero(),
                    const Vector3d& axis = Vector3d::UnitZ()) {
    return {id, x, v, axis, kSphereVolume, kSphereMass};
}

CgOptions sphere_options(const CgGrid& grid) {
    CgOptions o;
    o.d_star = kD;
    o.grid = grid;
    return o;
}

// Simple cubic lattice of spacing a filling rho < radius, z in [z_lo, z_hi).
std::vector<Vector3d> lattice(double a, double radius, double z_lo, double z_hi) {
    std::vector<Vector3d> points;
    const int half = static_cast<int>(radius / a) + 1;
    for (double z = z_lo + 0.5 * a; z < z_hi; z += a)
        for (int i = -half; i <= half; ++i)
            for (int j = -half; j <= half; ++j)
                if (std::hypot(i * a, j * a) < radius) points.emplace_back(i * a, j * a, z);
    return points;
}

Vector3d random_unit(std::mt19937_64& rng) {
    std::normal_distribution<double> n(0.0, 1.0);
    return Vector3d(n(rng), n(rng), n(rng)).normalized();
}

// Integral of a node field over the grid volume, cell by cell (2 pi r dr dz).
double integrate(const CgGrid& g, const std::vector<double>& f) {
    double sum = 0.0;
    for (int ir = 0; ir < g.nr; ++ir) {
        const double ring = kPi * (std::pow((ir + 1) * g.dr(), 2) - std::pow(ir * g.dr(), 2));
        for (int iz = 0; iz < g.nz; ++iz) sum += f[g.index(ir, iz)] * ring * g.dz();
    }
    return sum;
}

// Calls f(n) for the nodes with r < r_hi and z in [z_lo, z_hi].
void for_nodes(const CgGrid& g, double r_hi, double z_lo, double z_hi,
               const std::function<void(int, int, int)>& f) {
    for (int ir = 0; ir < g.nr; ++ir)
        for (int iz = 0; iz < g.nz; ++iz)
            if (g.r(ir) < r_hi && g.z(iz) >= z_lo && g.z(iz) <= z_hi) f(g.index(ir, iz), ir, iz);
}

// ---------------------------------------------------------------------------------------------
// Building blocks.

TEST(CoarseGrainingDetail, ScaledBesselMatchesStandardLibrary) {
    for (double x = 0.0; x < 600.0; x = x < 10.0 ? x + 0.05 : x * 1.05) {
        const detail::ScaledBessel h = detail::scaled_bessel_i012(x);
        const double e = std::exp(-x);
        const double i0 = std::cyl_bessel_i(0.0, x) * e;
        EXPECT_NEAR(h.i0, i0, 6e-7 * i0) << x;
        EXPECT_NEAR(h.i1, std::cyl_bessel_i(1.0, x) * e, 6e-7 * i0) << x;
        EXPECT_NEAR(h.i2, std::cyl_bessel_i(2.0, x) * e, 6e-7 * i0) << x;
    }
}

TEST(CoarseGrainingDetail, GaussLegendreIsExactForPolynomialsOfDegree2nMinus1) {
    for (int n = 1; n <= 8; ++n) {
        const detail::LineRule rule = detail::gauss_legendre_01(n);
        for (int k = 0; k <= 2 * n - 1; ++k) {
            double q = 0.0;
            for (int i = 0; i < n; ++i) q += rule.weight[i] * std::pow(rule.s[i], k);
            EXPECT_NEAR(q, 1.0 / (k + 1), 1e-14) << "n " << n << " k " << k;
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Kernel normalisation and the azimuthal average.

TEST(CoarseGraining, IntegralOfPhiIsTheTotalParticleVolume) {
    std::mt19937_64 rng(1);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    CgSnapshot s{0.0, {}, {}};
    double volume = 0.0, mass = 0.0;
    for (int k = 0; k < 500; ++k) {  // far from the grid's edges: r < 50 mm, 100 < z < 200 mm
        const double rho = 0.05 * std::sqrt(u(rng)), theta = 2.0 * kPi * u(rng);
        CgParticle p = particle(k, {rho * std::cos(theta), rho * std::sin(theta), 0.1 + 0.1 * u(rng)});
        p.volume *= 0.5 + u(rng);  // unequal sizes
        p.mass *= 0.5 + u(rng);
        volume += p.volume;
        mass += p.mass;
        s.particles.push_back(p);
    }
    const CgFields f = coarse_grain(s, sphere_options({40, 120, 0.095, 0.0, 0.3}));
    EXPECT_NEAR(integrate(f.grid, f.packing_fraction), volume, 0.005 * volume);
    EXPECT_NEAR(integrate(f.grid, f.density), mass, 0.005 * mass);
    // Only the Gaussian mass beyond the cutoff box (|dr|, |dz| >= 4w) is missing: < 1e-3.
    EXPECT_NEAR(integrate(f.grid, f.packing_fraction), volume, 1e-3 * volume);
}

// A small random snapshot with every kind of input: particles on and near the axis and far out,
// random velocities and axes, particle-particle contacts of several branch lengths and wall
// contacts, with forces in all directions.
CgSnapshot random_snapshot() {
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    CgSnapshot s{0.5, {}, {}};
    s.particles.push_back(particle(0, {0.0, 0.0, 0.03}, {0.1, -0.2, -0.5}, random_unit(rng)));
    s.particles.push_back(particle(1, {0.001, 0.0005, 0.045}, {0.0, 0.3, -0.1}, random_unit(rng)));
    for (int k = 2; k < 40; ++k) {
        const double rho = 0.03 * std::abs(u(rng)), theta = kPi * u(rng);
        s.particles.push_back(particle(k, {rho * std::cos(theta), rho * std::sin(theta), 0.04 + 0.015 * u(rng)},
                                       {u(rng), u(rng), u(rng)}, random_unit(rng)));
    }
    // Contacts between particles closer than 4 w (at most the rods' length L = 20 mm).
    for (int i = 0; i < 40; ++i)
        for (int j = i + 1; j < 40; ++j)
            if ((s.particles[i].x - s.particles[j].x).norm() < 2.0 * kD && s.contacts.size() < 80)
                s.contacts.push_back({i, j, Vector3d::Zero(), {u(rng), u(rng), u(rng)}});
    for (int i = 0; i < 40; i += 5) {  // wall contacts: below (bottom) and beside (side wall)
        const Vector3d& x = s.particles[i].x;
        const Vector3d point = i % 2 ? Vector3d(x.x(), x.y(), x.z() - 0.5 * kD)
                                     : Vector3d(x.x() + 0.5 * kD, x.y(), x.z());
        s.contacts.push_back({i, -1, point, {u(rng), u(rng), 1.0 + u(rng)}});
    }
    return s;
}

// Every field of a against b, within tolerance times the largest |value| of b's field (over all
// components of a vector or tensor field: a component whose contributions cancel has no scale
// of its own).
void expect_fields_near(const CgFields& a, const CgFields& b, double tolerance) {
    const auto compare = [&](const char* name, const auto& x, const auto& y) {
        double scale = 0.0;
        for (const auto& v : y) scale = std::max(scale, Eigen::MatrixXd(v).cwiseAbs().maxCoeff());
        ASSERT_GT(scale, 0.0) << name;
        for (std::size_t n = 0; n < x.size(); ++n) {
            const double error = (Eigen::MatrixXd(x[n]) - Eigen::MatrixXd(y[n])).cwiseAbs().maxCoeff();
            ASSERT_LE(error, tolerance * scale) << name << " node " << n;
        }
    };
    const auto scalars = [](const std::vector<double>& f) {
        std::vector<Eigen::Matrix<double, 1, 1>> out;
        for (double v : f) out.push_back(Eigen::Matrix<double, 1, 1>(v));
        return out;
    };
    compare("number_density", scalars(a.number_density), scalars(b.number_density));
    compare("packing_fraction", scalars(a.packing_fraction), scalars(b.packing_fraction));
    compare("density", scalars(a.density), scalars(b.density));
    compare("momentum", a.momentum, b.momentum);
    compare("momentum_flux", a.momentum_flux, b.momentum_flux);
    compare("orientation_sum", a.orientation_sum, b.orientation_sum);
    compare("contact_stress", a.contact_stress, b.contact_stress);
}

TEST(CoarseGraining, AxisymmetricFieldsEqualTheAzimuthalAverageOfCartesianFields) {
    const CgSnapshot s = random_snapshot();
    CgOptions o = sphere_options({12, 16, 0.06, 0.0, 0.08});
    // Cartesian 3-D fields (untruncated Gaussian, exact line integral) at 256 angles per circle.
    const CgFields reference = coarse_grain_reference(s, o, 256);
    // With the cutoff at 8 w the kernels are the same to e^-32: what is left is the cubic
    // interpolation in rho and the line quadrature (measured: ~2e-6 and ~2e-5 of the largest
    // value).
    o.cutoff = 8.0 * o.kernel_width();
    o.line_points = 8;
    expect_fields_near(coarse_grain(s, o), reference, 5e-5);
    o.line_points = 0;  // the automatic line rule
    expect_fields_near(coarse_grain(s, o), reference, 5e-5);
    // The defaults: the 4 w cutoff leaves out ~1e-4 of the kernel (measured: up to 1e-4 of the
    // largest value).
    expect_fields_near(coarse_grain(s, sphere_options(o.grid)), reference, 5e-4);
}

// ---------------------------------------------------------------------------------------------
// Gases.

TEST(CoarseGraining, UniformRandomGasGivesAFlatPackingFraction) {
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const double radius = 0.095, height = 0.3;
    const int n = 200000;
    CgSnapshot s{0.0, {}, {}};
    for (int k = 0; k < n; ++k) {
        const double rho = radius * std::sqrt(u(rng)), theta = 2.0 * kPi * u(rng);
        s.particles.push_back(particle(k, {rho * std::cos(theta), rho * std::sin(theta), height * u(rng)}));
    }
    const double expected = n * kSphereVolume / (kPi * radius * radius * height);  // 0.57
    const CgFields f = coarse_grain(s, sphere_options({40, 120, radius, 0.0, height}));
    const double reach = 4.0 * 0.5 * kD;  // the kernel does not cross a wall
    // Mean over the bulk (~2e5 particles: sampling error ~0.3 %), then column by column (flat in
    // r, the axis included) and row by row (flat in z); a column holds ~60 nodes within ~25
    // independent kernel volumes of ~130 particles each: ~2 % sampling error.
    std::vector<double> column_sum(f.grid.nr, 0.0), row_sum(f.grid.nz, 0.0);
    std::vector<int> column_count(f.grid.nr, 0), row_count(f.grid.nz, 0);
    double sum = 0.0;
    int count = 0;
    for_nodes(f.grid, radius - reach, reach, height - reach, [&](int node, int ir, int iz) {
        sum += f.packing_fraction[node];
        ++count;
        column_sum[ir] += f.packing_fraction[node];
        ++column_count[ir];
        row_sum[iz] += f.packing_fraction[node];
        ++row_count[iz];
    });
    EXPECT_NEAR(sum / count, expected, 0.01 * expected);
    for (int ir = 0; ir < f.grid.nr; ++ir)
        if (column_count[ir] > 0) {
            EXPECT_NEAR(column_sum[ir] / column_count[ir], expected, 0.08 * expected) << ir;
        }
    for (int iz = 0; iz < f.grid.nz; ++iz)
        if (row_count[iz] > 0) {
            EXPECT_NEAR(row_sum[iz] / row_count[iz], expected, 0.05 * expected) << iz;
        }
}

// Lattice positions (spacing w: the kernel average of the positions is the node itself, up to
// e^-20), so that the velocity field is tested without position sampling noise.
TEST(CoarseGraining, PrescribedVelocityFieldIsReproduced) {
    const double omega = 2.0 * kPi * 0.32, v_z = -0.25;  // rigid rotation plus uniform descent
    CgSnapshot s{0.0, {}, {}};
    long id = 0;
    for (const Vector3d& x : lattice(0.5 * kD, 0.095, 0.0, 0.2))
        s.particles.push_back(particle(id++, x, Vector3d(-omega * x.y(), omega * x.x(), v_z)));
    const CgFields f = coarse_grain(s, sphere_options({40, 80, 0.095, 0.0, 0.2}));
    const double reach = 2.0 * kD;
    int checked = 0;
    // Up to the cubic interpolation of the radial kernel (~2e-5 of its peak).
    const double tolerance = 1e-4 * std::max(omega * 0.095, std::abs(v_z));
    for_nodes(f.grid, 0.095 - reach, reach, 0.2 - reach, [&](int node, int ir, int) {
        const Vector3d& v = f.velocity[node];
        EXPECT_NEAR(v[0], 0.0, tolerance);
        EXPECT_NEAR(v[1], omega * f.grid.r(ir), tolerance);
        EXPECT_NEAR(v[2], v_z, tolerance);
        ++checked;
    });
    EXPECT_GT(checked, 1000);
}

TEST(CoarseGraining, GaussianVelocityFluctuationsGiveKineticStressMinusRhoSSquared) {
    std::mt19937_64 rng(11);
    const double s_v = 0.2;  // m/s per component
    std::normal_distribution<double> n(0.0, s_v);
    CgSnapshot s{0.0, {}, {}};
    long id = 0;
    for (const Vector3d& x : lattice(0.25 * kD, 0.07, 0.0, 0.12))  // spacing w / 2
        s.particles.push_back(particle(id++, x, Vector3d(n(rng), n(rng), 0.5 + n(rng))));
    const CgFields f = coarse_grain(s, sphere_options({28, 48, 0.07, 0.0, 0.12}));
    const double reach = 2.0 * kD;
    Matrix3d sum = Matrix3d::Zero();
    double rho_sum = 0.0, trace_sum = 0.0;
    int count = 0;
    for_nodes(f.grid, 0.07 - reach, reach, 0.12 - reach, [&](int node, int, int) {
        sum += f.kinetic_stress[node] / f.density[node];
        rho_sum += f.density[node];
        trace_sum += f.kinetic_stress[node].trace();
        ++count;
    });
    // sigma_k / rho -> -s^2 I. The bulk holds ~4e4 particles: sampling error ~0.7 % of s^2; a
    // kernel holds ~350 of them, and the fluctuation about the local V is smaller by 1 - 1/350.
    const Matrix3d mean = sum / count;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            EXPECT_NEAR(mean(i, j), i == j ? -s_v * s_v : 0.0, 0.03 * s_v * s_v) << i << j;
    const double rho = rho_sum / count;
    EXPECT_NEAR(trace_sum / count, -3.0 * rho * s_v * s_v, 0.03 * 3.0 * rho * s_v * s_v);
}

// ---------------------------------------------------------------------------------------------
// Static momentum balance: vertical columns of spheres on a square lattice, each sphere resting
// on the one below, the bottom one on the wall. The contact forces follow by hand: the contact
// between spheres k and k + 1 (k = 0 at the bottom) of an n-sphere column carries the weight of
// the n - k - 1 spheres above it, the wall contact all n.

TEST(CoarseGraining, StaticColumnsSatisfyTheMomentumBalance) {
    const int layers = 20;
    const double weight = kSphereMass * kG;
    CgSnapshot s{0.0, {}, {}};
    const std::vector<Vector3d> base = lattice(kD, 0.07, 0.0, kD);  // one layer, z = d/2
    for (const Vector3d& b : base) {
        const int bottom = static_cast<int>(s.particles.size());
        for (int k = 0; k < layers; ++k) {
            s.particles.push_back(particle(bottom + k, b + Vector3d(0.0, 0.0, k * kD)));
            if (k > 0)  // force on the upper sphere from the lower one: upwards
                s.contacts.push_back({bottom + k, bottom + k - 1, b + Vector3d(0.0, 0.0, (k - 0.5) * kD),
                                      Vector3d(0.0, 0.0, (layers - k) * weight)});
        }
        s.contacts.push_back({bottom, -1, Vector3d(b.x(), b.y(), 0.0), Vector3d(0.0, 0.0, layers * weight)});
    }
    // The grid reaches below the bottom so that the kernel of the lowest layer is all on it.
    const double w = 0.5 * kD;
    const CgFields f = coarse_grain(s, sphere_options({30, 128, 0.09, -4.0 * w, layers * kD + 4.0 * w}));
    const CgGrid& g = f.grid;

    // Bulk: d sigma_zz / dz + (1/r) d(r sigma_zr)/dr = rho g (here sigma_zr = 0), by central
    // differences, away from the side of the lattice and from the bottom and top.
    double worst = 0.0;
    int checked = 0;
    for (int ir = 1; ir + 1 < g.nr; ++ir) {
        if (g.r(ir) > 0.07 - 4.0 * w) continue;
        for (int iz = 1; iz + 1 < g.nz; ++iz) {
            if (g.z(iz) < 4.0 * w || g.z(iz) > layers * kD - 4.0 * w) continue;
            const auto zz = [&](int r, int z) { return f.contact_stress[g.index(r, z)](2, 2); };
            const auto zr = [&](int r, int z) { return g.r(r) * f.contact_stress[g.index(r, z)](2, 0); };
            const double div_z = (zz(ir, iz + 1) - zz(ir, iz - 1)) / (2.0 * g.dz()) +
                                 (zr(ir + 1, iz) - zr(ir - 1, iz)) / (2.0 * g.dr() * g.r(ir));
            const double rho_g = f.density[g.index(ir, iz)] * kG;
            worst = std::max(worst, std::abs(div_z - rho_g) / rho_g);
            ++checked;
        }
    }
    EXPECT_GT(checked, 500);
    EXPECT_LT(worst, 0.01);

    // Bottom: the linear bulk profile of sigma_zz extrapolated to z = 0 is minus the weight per
    // area, both from the CG density above the same r (int rho g dz) and from the lattice
    // (n m g / d^2, the columns' areal density).
    for (int ir = 0; g.r(ir) < 0.07 - 4.0 * w; ir += 2) {
        double sz = 0, szz = 0, ss = 0, ssz = 0;
        int m = 0;
        for (int iz = 0; iz < g.nz; ++iz) {
            const double z = g.z(iz);
            if (z < 4.0 * w || z > layers * kD - 4.0 * w) continue;
            const double sigma = f.contact_stress[g.index(ir, iz)](2, 2);
            sz += z; szz += z * z; ss += sigma; ssz += sigma * z; ++m;
        }
        const double slope = (m * ssz - sz * ss) / (m * szz - sz * sz);
        const double at_bottom = (ss - slope * sz) / m;
        double column_weight = 0.0;
        for (int iz = 0; iz < g.nz; ++iz) column_weight += f.density[g.index(ir, iz)] * kG * g.dz();
        EXPECT_NEAR(-at_bottom, column_weight, 0.005 * column_weight) << ir;
        // Near the axis the azimuthal average does not wash out the lattice's areal-density
        // ripple (~3 % on a column, e^(-pi^2/2) per harmonic); from 2 spacings out it does.
        if (g.r(ir) < 2.0 * kD) continue;
        const double lattice_weight = layers * weight / (kD * kD);
        EXPECT_NEAR(-at_bottom, lattice_weight, 0.01 * lattice_weight) << ir;
    }
}

// ---------------------------------------------------------------------------------------------
// Orientation.

TEST(CoarseGraining, VerticalAxesGiveOzzOneAndSOne) {
    CgSnapshot s{0.0, {}, {}};
    long id = 0;
    for (const Vector3d& x : lattice(kD, 0.09, 0.0, 0.1)) s.particles.push_back(particle(id++, x));
    const CgFields f = coarse_grain(s, sphere_options({20, 20, 0.095, 0.0, 0.1}));
    for (int n = 0; n < f.grid.size(); ++n) {
        if (f.number_density[n] == 0.0) continue;
        EXPECT_NEAR(f.orientation[n](2, 2), 1.0, 1e-12);
        EXPECT_NEAR(f.orientation[n](0, 0) + f.orientation[n](1, 1), 0.0, 1e-12);
        EXPECT_NEAR(f.nematic_order[n], 1.0, 1e-12);
    }
}

TEST(CoarseGraining, IsotropicAxesGiveOneThird) {
    std::mt19937_64 rng(5);
    CgSnapshot s{0.0, {}, {}};
    long id = 0;
    for (const Vector3d& x : lattice(0.25 * kD, 0.07, 0.0, 0.12))  // spacing w / 2
        s.particles.push_back(particle(id++, x, Vector3d::Zero(), random_unit(rng)));
    const CgFields f = coarse_grain(s, sphere_options({28, 48, 0.07, 0.0, 0.12}));
    Matrix3d sum = Matrix3d::Zero();
    double s_sum = 0.0;
    int count = 0;
    for_nodes(f.grid, 0.07 - 2.0 * kD, 2.0 * kD, 0.12 - 2.0 * kD, [&](int node, int, int) {
        sum += f.orientation[node];
        s_sum += f.nematic_order[node];
        ++count;
        EXPECT_GT(f.nematic_order[node], 1.0 / 3.0);
        EXPECT_LT(f.nematic_order[node], 0.45);
    });
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(sum(i, i) / count, 1.0 / 3.0, 0.005);
    // A kernel holds ~350 axes: the largest eigenvalue of their tensor sits ~0.02 above 1/3.
    EXPECT_LT(s_sum / count, 1.0 / 3.0 + 0.04);
    // Averaged over a large region (~10^4 axes) the bias nearly vanishes.
    const OrificeAverages a = orifice_average(f, {0.12, 0.1});  // r < 60 mm, z < 100 mm
    EXPECT_NEAR(a.S, 1.0 / 3.0, 0.01);
    EXPECT_NEAR(a.O_rr, 1.0 / 3.0, 0.01);
    EXPECT_NEAR(a.O_tt, 1.0 / 3.0, 0.01);
    EXPECT_NEAR(a.O_zz, 1.0 / 3.0, 0.01);
}

// ---------------------------------------------------------------------------------------------
// Time windows.

TEST(CoarseGraining, WindowAveragesTheSumsThenDerivesTheFields) {
    // Same positions; velocities +u then -u; axes along z then radial.
    const double u = 0.3;
    std::vector<CgSnapshot> snapshots;
    for (int k = 0; k < 4; ++k) {
        CgSnapshot s{0.25 * k, {}, {}};
        long id = 0;
        for (const Vector3d& x : lattice(0.5 * kD, 0.05, 0.0, 0.08))
            s.particles.push_back(particle(id++, x, Vector3d(0.0, 0.0, k % 2 ? -u : u),
                                           k % 2 ? Vector3d(x.x(), x.y(), 0.0).normalized() : Vector3d::UnitZ()));
        snapshots.push_back(s);
    }
    const CgOptions o = sphere_options({10, 16, 0.05, 0.0, 0.08});
    EXPECT_EQ(snapshots_in_window(snapshots, 0.25, 0.75), (std::vector<std::size_t>{1, 2}));
    const CgFields one = coarse_grain(snapshots[1], o);  // descending, radial axes
    const CgFields window = coarse_grain_window(snapshots, 0.5, 0.5, o);  // t in [0, 1): all four
    EXPECT_EQ(window.snapshot_count, 4);
    EXPECT_DOUBLE_EQ(window.time, 0.375);
    const int n = o.grid.index(5, 8);  // r = 27.5 mm: no particle on the axis within reach
    EXPECT_NEAR(one.kinetic_stress[n](2, 2), 0.0, 1e-9 * one.density[n] * u * u);
    EXPECT_NEAR(window.velocity[n].z(), 0.0, 1e-12);
    // Fluctuations about the window's mean velocity: -rho u^2.
    EXPECT_NEAR(window.kinetic_stress[n](2, 2), -window.density[n] * u * u, 1e-9 * window.density[n] * u * u);
    // O of the averaged tensor: half along z, half in the plane, so S = 1/2, whereas S of each
    // snapshot is near 1 (exactly 1 for the vertical axes).
    EXPECT_NEAR(window.orientation[n](2, 2), 0.5, 1e-12);
    EXPECT_NEAR(window.orientation[n](0, 0) + window.orientation[n](1, 1), 0.5, 1e-12);
    EXPECT_NEAR(window.nematic_order[n], 0.5, 1e-12);
    EXPECT_NEAR(coarse_grain(snapshots[0], o).nematic_order[n], 1.0, 1e-12);
    EXPECT_GT(one.nematic_order[n], 0.95);  // radial axes diverge: O_rr = <cos^2> over the kernel
}

TEST(CoarseGraining, AverageIsTheSameForAnyNumberOfThreads) {
    std::vector<CgSnapshot> snapshots;
    for (int k = 0; k < 5; ++k) {
        CgSnapshot s = random_snapshot();
        s.time = k;
        for (CgParticle& p : s.particles) p.v *= 1.0 + 0.1 * k;
        snapshots.push_back(s);
    }
    const CgOptions o = sphere_options({12, 16, 0.06, 0.0, 0.08});
    const int threads = omp_get_max_threads();
    omp_set_num_threads(1);
    const CgFields serial = coarse_grain_average(snapshots, o);
    omp_set_num_threads(std::max(threads, 2));
    const CgFields parallel = coarse_grain_average(snapshots, o);
    omp_set_num_threads(threads);
    EXPECT_EQ(serial.packing_fraction, parallel.packing_fraction);
    for (int n = 0; n < o.grid.size(); ++n) {
        EXPECT_EQ(serial.kinetic_stress[n], parallel.kinetic_stress[n]);
        EXPECT_EQ(serial.contact_stress[n], parallel.contact_stress[n]);
    }
}

TEST(CoarseGraining, BadInputThrowsAlsoFromTheParallelAverage) {
    std::vector<CgSnapshot> snapshots(3, random_snapshot());
    snapshots[1].contacts.push_back({0, 99, Vector3d::Zero(), Vector3d::UnitZ()});  // no particle 99
    const CgOptions o = sphere_options({12, 16, 0.06, 0.0, 0.08});
    EXPECT_THROW(coarse_grain(snapshots[1], o), std::out_of_range);
    EXPECT_THROW(coarse_grain_average(snapshots, o), std::out_of_range);
    EXPECT_THROW(orifice_time_average(snapshots, o, {0.06, 0.01}), std::out_of_range);
    EXPECT_THROW(coarse_grain(snapshots[0], CgOptions{}), std::invalid_argument);  // no width
}

// ---------------------------------------------------------------------------------------------
// Orifice averages and a_eff.

CgFields uniform_fields(double phi, double v_z, double scale) {
    CgOptions o = sphere_options({33, 47, 0.095, -0.02, 0.3});  // cells not aligned with the region
    CgFields f = make_empty_fields(o);
    for (int n = 0; n < f.grid.size(); ++n) {
        f.packing_fraction[n] = phi;
        f.velocity[n] = Vector3d(0.01, 0.02, v_z);
        f.kinetic_stress[n] = scale * Matrix3d(Eigen::Vector3d(-1.0, -2.0, -3.0).asDiagonal());
        Matrix3d o_tensor;
        o_tensor << 0.2, 0.05, 0.0, 0.05, 0.3, 0.0, 0.0, 0.0, 0.5;
        f.orientation[n] = o_tensor;
    }
    f.snapshot_count = 1;
    return f;
}

TEST(OrificeAverages, UniformFieldGivesThatField) {
    const CgFields f = uniform_fields(0.6, -0.3, 1.0);
    const OrificeAverages a = orifice_average(f, {0.054, 0.01});
    EXPECT_EQ(a.samples, 1);
    EXPECT_NEAR(a.phi, 0.6, 1e-12);
    EXPECT_NEAR(a.phi_volume_mean, 0.6, 1e-12);
    EXPECT_NEAR(a.v_z, -0.3, 1e-12);
    EXPECT_NEAR(a.p_k, -6.0, 1e-12);
    EXPECT_NEAR(a.O_rr, 0.2, 1e-12);
    EXPECT_NEAR(a.O_tt, 0.3, 1e-12);
    EXPECT_NEAR(a.O_zz, 0.5, 1e-12);
    EXPECT_NEAR(a.S, 0.5, 1e-12);  // the z axis is an eigenvector, 0.5 > the in-plane ones
    const std::string json = to_json(a);
    EXPECT_NE(json.find("\"O_zz\":0.5"), std::string::npos) << json;
    EXPECT_NE(json.find("\"samples\":1"), std::string::npos) << json;
}

TEST(OrificeAverages, TimeAverageIsTheMeanOfTheSnapshotAverages) {
    const std::vector<CgFields> fields = {uniform_fields(0.5, -0.2, 1.0), uniform_fields(0.7, -0.4, 3.0)};
    const OrificeAverages a = orifice_time_average(fields, {0.06, 0.01});
    EXPECT_EQ(a.samples, 2);
    EXPECT_NEAR(a.phi, 0.6, 1e-12);
    EXPECT_NEAR(a.v_z, -0.3, 1e-12);
    EXPECT_NEAR(a.p_k, -12.0, 1e-12);
    EXPECT_THROW(orifice_average(fields[0], {0.3, 0.01}), std::invalid_argument);  // beyond r_max
}

TEST(OrificeAverages, CoarseGrainedSnapshotsAtTheOrifice) {
    // A descending plug: V_z = -0.4 m/s and phi flat across the whole orifice region.
    std::vector<CgSnapshot> snapshots;
    for (int k = 0; k < 3; ++k) {
        CgSnapshot s{0.05 * k, {}, {}};
        long id = 0;
        for (const Vector3d& x : lattice(0.5 * kD, 0.095, -0.05, 0.1))
            s.particles.push_back(particle(id++, x, Vector3d(0.0, 0.0, -0.4)));
        snapshots.push_back(s);
    }
    const CgOptions o = sphere_options({12, 10, 0.03, 0.0, 0.01});  // just the region
    const OrificeAverages a = orifice_time_average(snapshots, o, {0.06, 0.01});
    EXPECT_EQ(a.samples, 3);
    const double phi = kSphereVolume / std::pow(0.5 * kD, 3);
    EXPECT_NEAR(a.phi, phi, 5e-4 * phi);  // the kernel mass beyond the cutoff: ~1e-4
    EXPECT_NEAR(a.v_z, -0.4, 1e-9);
    EXPECT_NEAR(a.p_k, 0.0, 1e-9);
}

TEST(AccelerationProfile, FreeFallGivesMinusG) {
    const double dt = 0.05, d = 0.06;
    std::mt19937_64 rng(9);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    CgSnapshot before{1.0, {}, {}}, after{1.0 + dt, {}, {}};
    for (long id = 0; id < 2000; ++id) {
        const Vector3d x(0.02 * u(rng), 0.02 * u(rng), 0.15 + 0.15 * u(rng));
        const Vector3d v(0.1 * u(rng), 0.1 * u(rng), -1.0 + u(rng));
        before.particles.push_back(particle(id, x, v));
        if (id % 10 == 0) continue;  // these left in between
        after.particles.push_back(particle(id, x + v * dt - 0.5 * kG * dt * dt * Vector3d::UnitZ(),
                                           v - kG * dt * Vector3d::UnitZ()));
    }
    std::reverse(after.particles.begin(), after.particles.end());  // matched by id, not by order
    const AccelerationProfile p =
        acceleration_profile(std::vector<CgSnapshot>{before, after}, {d, 0.0, 0.0, 5.0, 10});
    long total = 0, expected = 0;
    for (const CgParticle& q : before.particles)
        if (q.id % 10 != 0 && std::hypot(q.x.x(), q.x.y()) < d / 4 && q.x.z() < 5 * d) ++expected;
    for (std::size_t b = 0; b < p.mean.size(); ++b) {
        EXPECT_NEAR(p.z_over_d[b], 0.25 + 0.5 * b, 1e-12);
        total += p.count[b];
        if (p.count[b] > 0) {
            EXPECT_NEAR(p.mean[b], -kG, 1e-9) << b;
        }
        if (p.count[b] > 1) {
            EXPECT_NEAR(p.standard_error[b], 0.0, 1e-6);
        }
    }
    EXPECT_EQ(total, expected);
    EXPECT_GT(total, 100);
}

// ---------------------------------------------------------------------------------------------
// Output.

std::vector<double> read_dataset(const std::string& file, const std::string& name, std::vector<hsize_t>& dims) {
    const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    const hid_t d = H5Dopen2(f, name.c_str(), H5P_DEFAULT);
    const hid_t space = H5Dget_space(d);
    dims.assign(H5Sget_simple_extent_ndims(space), 0);
    H5Sget_simple_extent_dims(space, dims.data(), nullptr);
    std::vector<double> values(H5Sget_simple_extent_npoints(space));
    H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data());
    H5Sclose(space);
    H5Dclose(d);
    H5Fclose(f);
    return values;
}

TEST(CgOutput, WritesEveryFieldAndAnXdmfSidecar) {
    const CgSnapshot s = random_snapshot();
    const CgOptions o = sphere_options({12, 16, 0.06, 0.0, 0.08});
    const std::vector<CgFields> frames = {coarse_grain(s, o), coarse_grain(s, o)};
    const std::filesystem::path dir = std::filesystem::temp_directory_path() / "silo_test_cg_output";
    std::filesystem::create_directories(dir);
    const std::filesystem::path h5 = dir / "fields.h5";
    write_cg_fields(h5, frames);

    std::vector<hsize_t> dims;
    const std::vector<double> r = read_dataset(h5.string(), "/grid/r", dims);
    ASSERT_EQ(dims, (std::vector<hsize_t>{12}));
    EXPECT_DOUBLE_EQ(r[3], o.grid.r(3));
    const std::vector<double> phi = read_dataset(h5.string(), "/frame_0001/packing_fraction", dims);
    ASSERT_EQ(dims, (std::vector<hsize_t>{16, 12}));  // [nz][nr]
    for (int ir = 0; ir < 12; ++ir)
        for (int iz = 0; iz < 16; ++iz)
            EXPECT_EQ(phi[iz * 12 + ir], frames[1].packing_fraction[o.grid.index(ir, iz)]);
    const std::vector<double> tr = read_dataset(h5.string(), "/frame_0000/contact_stress_tr", dims);
    EXPECT_EQ(tr[5 * 12 + 4], frames[0].contact_stress[o.grid.index(4, 5)](1, 0));
    const std::vector<double> v = read_dataset(h5.string(), "/frame_0000/velocity_rz", dims);
    ASSERT_EQ(dims, (std::vector<hsize_t>{16, 12, 3}));
    EXPECT_EQ(v[(5 * 12 + 4) * 3 + 1], frames[0].velocity[o.grid.index(4, 5)].z());

    std::ifstream x(xdmf_path_for(h5));
    std::stringstream text;
    text << x.rdbuf();
    for (const char* needle : {"2DRectMesh", "VXVY", "fields.h5:/grid/r", "fields.h5:/frame_0001/nematic_order",
                               "CollectionType=\"Temporal\"", "Dimensions=\"16 12 3\""})
        EXPECT_NE(text.str().find(needle), std::string::npos) << needle;
    std::filesystem::remove_all(dir);
}

}  // namespace
