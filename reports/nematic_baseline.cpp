#include "reports/nematic_baseline.hpp"

#include <cmath>
#include <cstdint>
#include <map>
#include <mutex>
#include <tuple>

#include <Eigen/Eigenvalues>

namespace silo::reports {

namespace {

// splitmix64: a small generator whose sequence is the same on every platform and library
// (std::uniform_real_distribution is not specified bit for bit).
struct Generator {
    std::uint64_t state;
    double uniform() {
        std::uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
        z ^= z >> 31;
        return static_cast<double>(z >> 11) * 0x1.0p-53;
    }
    Eigen::Vector3d unit_vector() {
        const double cz = 2 * uniform() - 1, phi = 2 * M_PI * uniform(), sz = std::sqrt(1 - cz * cz);
        return {sz * std::cos(phi), sz * std::sin(phi), cz};
    }
};

double normal_cdf(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }

double largest_eigenvalue(const Eigen::Matrix3d& tensor) {
    return Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(tensor, Eigen::EigenvaluesOnly).eigenvalues()(2);
}

}  // namespace

double random_orientation_order(int grains, int samples) {
    if (grains <= 0) return 1.0;
    Generator g{0x5eedULL};
    double sum = 0;
    for (int s = 0; s < samples; ++s) {
        Eigen::Matrix3d t = Eigen::Matrix3d::Zero();
        for (int i = 0; i < grains; ++i) {
            const Eigen::Vector3d u = g.unit_vector();
            t += u * u.transpose();
        }
        sum += largest_eigenvalue(t / grains);
    }
    return sum / samples;
}

double random_orientation_order(double phi, double orifice_mm, const ShapeInfo& shape) {
    constexpr double height = 0.01;  // m, the paper's orifice region
    constexpr int samples = 400;
    const double d_star = 1e-3 * (shape.d_star_mm > 0 ? shape.d_star_mm : 9.9), w = d_star / 2, a = 0.5e-3 * orifice_mm;
    // Tables, figures and claims ask for the same points: each is computed once.
    static std::mutex guard;
    static std::map<std::tuple<double, double, double>, double> known;
    const std::tuple<double, double, double> key{phi, orifice_mm, d_star};
    {
        const std::lock_guard<std::mutex> lock(guard);
        if (const auto it = known.find(key); it != known.end()) return it->second;
    }
    // Grains beyond 3 w of the region add less than 0.2 % of a weight; the box of centres
    // reaches that far.
    const double R = a + 3 * w, z0 = -3 * w, z1 = height + 3 * w;
    const double volume = M_PI * R * R * (z1 - z0), grain = M_PI / 6 * d_star * d_star * d_star;
    const int n = static_cast<int>(std::lround(std::max(0.0, phi) * volume / grain));
    if (n <= 0) return 1.0;
    Generator g{0x5eedULL};
    double sum = 0;
    for (int s = 0; s < samples; ++s) {
        Eigen::Matrix3d t = Eigen::Matrix3d::Zero();
        double total = 0;
        for (int i = 0; i < n; ++i) {
            const double rho = R * std::sqrt(g.uniform()), z = z0 + (z1 - z0) * g.uniform();
            // The kernel's share inside the region: along z exactly, across r as for a straight edge.
            const double weight = (normal_cdf((height - z) / w) - normal_cdf(-z / w)) * normal_cdf((a - rho) / w);
            const Eigen::Vector3d u = g.unit_vector();
            t += weight * (u * u.transpose());
            total += weight;
        }
        sum += total > 0 ? largest_eigenvalue(t / total) : 1.0;
    }
    const std::lock_guard<std::mutex> lock(guard);
    return known[key] = sum / samples;
}

}  // namespace silo::reports
