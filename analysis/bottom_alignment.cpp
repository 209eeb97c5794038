#include "analysis/bottom_alignment.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "analysis/run_snapshots.hpp"

namespace silo::analysis {

void BottomAlignmentSums::add(std::span<const CgParticle> particles) {
    const BottomLayerOptions& o = options_;
    if (!(o.half_axis > 0)) return;
    const double to_deg = 180.0 / std::numbers::pi;
    const double min_horizontal = std::cos(o.max_tilt_deg / to_deg);
    for (const CgParticle& p : particles) {
        const Eigen::Vector3d a = p.axis.normalized();
        const double lowest = p.x.z() - o.half_axis * std::abs(a.z()) - o.radius;
        if (lowest > o.contact_tolerance * o.radius || p.x.z() < 0) continue;
        const double rho = std::hypot(p.x.x(), p.x.y());
        if (rho <= 0.5 * o.orifice_diameter) continue;
        const double horizontal = std::hypot(a.x(), a.y());
        if (horizontal < min_horizontal) continue;
        // e_theta = (-y, x) / rho: the direction in which the bottom moves under the rod.
        const double along = std::abs(-p.x.y() * a.x() + p.x.x() * a.y()) / (rho * horizontal);
        const double theta = std::acos(std::min(1.0, along)) * to_deg;
        ++n_;
        sum_ += theta;
        sum2_ += theta * theta;
    }
}

void BottomAlignmentSums::add(const BottomAlignmentSums& other) {
    n_ += other.n_;
    sum_ += other.sum_;
    sum2_ += other.sum2_;
}

void BottomAlignmentSums::restore(int count, double sum, double sum_of_squares) {
    n_ = count;
    sum_ = sum;
    sum2_ = sum_of_squares;
}

std::vector<std::size_t> alignment_instants(std::span<const double> times, double t0, double t1, int count) {
    std::vector<std::size_t> in_window;
    for (std::size_t k = 0; k < times.size(); ++k)
        if (times[k] >= t0 && times[k] <= t1) in_window.push_back(k);
    const std::size_t take = std::min<std::size_t>(in_window.size(), static_cast<std::size_t>(std::max(1, count)));
    std::vector<std::size_t> picked;
    for (std::size_t i = 0; i < take; ++i) picked.push_back(in_window[i * in_window.size() / take]);
    return picked;
}

BottomAlignment BottomAlignmentSums::finish() const {
    BottomAlignment b;
    b.rods = n_;
    if (n_ == 0) return b;
    b.mean_angle_deg = sum_ / n_;
    if (n_ > 1) {
        const double var = std::max(0.0, (sum2_ - n_ * b.mean_angle_deg * b.mean_angle_deg) / (n_ - 1));
        b.angle_stderr_deg = std::sqrt(var / n_);
    }
    return b;
}

BottomAlignment measure_bottom_alignment(RunFileReader& reader, double orifice_diameter, double t0, double t1,
                                         int snapshots) {
    const ParticleAttributes particle = reader.particle();
    BottomLayerOptions o;
    o.radius = particle.radius;
    o.half_axis = particle.half_axis;
    o.orifice_diameter = orifice_diameter;
    BottomAlignmentSums sums(o);
    for (const std::size_t k : alignment_instants(reader.snapshot_times(), t0, t1, snapshots))
        sums.add(to_cg_snapshot(reader.snapshot(static_cast<std::int64_t>(k)), particle, false).particles);
    return sums.finish();
}

}  // namespace silo::analysis
