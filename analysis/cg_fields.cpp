// Coarse-grained fields from the kernel sums: sizing, the derived fields, options, the
// streaming average, time windows.
#include <Eigen/Eigenvalues>

#include <stdexcept>

#include "analysis/cg_internal.hpp"

namespace silo::analysis {

namespace cg_internal {

namespace {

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

}  // namespace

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

}  // namespace cg_internal

using namespace cg_internal;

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

void CgAverager::merge(const CgAverager& other) {
    if (other.sum_.grid != sum_.grid) throw std::invalid_argument("CgAverager: grid differs");
    if (other.count() == 0) return;
    add_sums(sum_, other.sum_, 1.0);
    time_sum_ += other.time_sum_;
    if (sum_.snapshot_count == 0) {
        sum_.time_first = other.sum_.time_first;
        sum_.time_last = other.sum_.time_last;
    } else {
        sum_.time_first = std::min(sum_.time_first, other.sum_.time_first);
        sum_.time_last = std::max(sum_.time_last, other.sum_.time_last);
    }
    sum_.snapshot_count += other.sum_.snapshot_count;
}

void CgAverager::restore(CgFields sums, double time_sum) {
    if (sums.grid != sum_.grid || sums.packing_fraction.size() != sum_.packing_fraction.size())
        throw std::invalid_argument("CgAverager::restore: grid differs");
    sum_ = std::move(sums);
    time_sum_ = time_sum;
}

CgOptions column_cg_options(double d_star, double silo_diameter, double column_top, double half_axis,
                            double radius, int nr, int nz) {
    CgOptions cg;
    cg.d_star = d_star;
    cg.grid.nr = nr;
    cg.grid.nz = nz;
    cg.grid.r_max = 0.5 * silo_diameter;
    cg.grid.z_min = 0.0;
    cg.grid.z_max = column_top + half_axis + radius + 2.0 * d_star;
    return cg;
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

}  // namespace silo::analysis
