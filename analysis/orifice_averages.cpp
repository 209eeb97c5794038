// Orifice averages and the a_eff profile: see orifice_averages.hpp.

#include "analysis/orifice_averages.hpp"

#include <Eigen/Eigenvalues>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <exception>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <unordered_map>

namespace silo::analysis {

namespace {

// Volume of the intersection of grid cell (ir, iz) with the region.
double cell_volume_in_region(const CgGrid& grid, int ir, int iz, const OrificeRegion& region) {
    const double radius = 0.5 * region.diameter;
    const double r_lo = std::min(ir * grid.dr(), radius);
    const double r_hi = std::min((ir + 1) * grid.dr(), radius);
    const double z_lo = std::max(grid.z_min + iz * grid.dz(), 0.0);
    const double z_hi = std::min(grid.z_min + (iz + 1) * grid.dz(), region.height);
    if (r_hi <= r_lo || z_hi <= z_lo) return 0.0;
    return std::numbers::pi * (r_hi * r_hi - r_lo * r_lo) * (z_hi - z_lo);
}

void check_region(const CgGrid& grid, const OrificeRegion& region) {
    if (!(region.diameter > 0.0) || !(region.height > 0.0))
        throw std::invalid_argument("OrificeRegion: diameter and height must be > 0");
    if (grid.r_max < 0.5 * region.diameter || grid.z_min > 0.0 || grid.z_max < region.height)
        throw std::invalid_argument("orifice region not covered by the grid");
}

}  // namespace

CgOptions orifice_cg_options(double d_star, const OrificeRegion& region) {
    CgOptions cg;
    cg.d_star = d_star;
    const double cell = 0.25 * d_star;
    cg.grid.r_max = 0.5 * region.diameter;
    cg.grid.nr = std::max(4, static_cast<int>(std::ceil(cg.grid.r_max / cell)));
    cg.grid.z_min = 0.0;
    cg.grid.z_max = region.height;
    cg.grid.nz = std::max(4, static_cast<int>(std::ceil(region.height / cell)));
    return cg;
}

OrificeAverages orifice_average(const CgFields& fields, const OrificeRegion& region) {
    const CgGrid& grid = fields.grid;
    check_region(grid, region);
    double volume = 0.0, weight = 0.0, phi2 = 0.0, v_z = 0.0, p_k = 0.0;
    Eigen::Matrix3d orientation = Eigen::Matrix3d::Zero();
    for (int ir = 0; ir < grid.nr; ++ir) {
        for (int iz = 0; iz < grid.nz; ++iz) {
            const double dv = cell_volume_in_region(grid, ir, iz, region);
            if (dv == 0.0) continue;
            const int n = grid.index(ir, iz);
            const double w = fields.packing_fraction[n] * dv;  // phi dV
            volume += dv;
            weight += w;
            phi2 += w * fields.packing_fraction[n];
            v_z += w * fields.velocity[n].z();
            p_k += w * fields.kinetic_stress[n].trace();
            orientation += w * fields.orientation[n];
        }
    }
    OrificeAverages a;
    if (!(weight > 0.0)) return a;  // no particle within reach: samples = 0
    orientation /= weight;
    a.phi = phi2 / weight;
    a.phi_volume_mean = weight / volume;
    a.v_z = v_z / weight;
    a.p_k = p_k / weight;
    a.O_rr = orientation(0, 0);
    a.O_tt = orientation(1, 1);
    a.O_zz = orientation(2, 2);
    a.S = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(orientation, Eigen::EigenvaluesOnly)
              .eigenvalues()
              .maxCoeff();
    a.samples = 1;
    return a;
}

namespace {

OrificeAverages mean_of(std::span<const OrificeAverages> samples) {
    OrificeAverages m;
    for (const OrificeAverages& a : samples) {
        if (a.samples == 0) continue;
        m.phi += a.phi;
        m.phi_volume_mean += a.phi_volume_mean;
        m.v_z += a.v_z;
        m.p_k += a.p_k;
        m.O_rr += a.O_rr;
        m.O_tt += a.O_tt;
        m.O_zz += a.O_zz;
        m.S += a.S;
        ++m.samples;
    }
    if (m.samples == 0) return m;
    const double inv = 1.0 / m.samples;
    for (double* x : {&m.phi, &m.phi_volume_mean, &m.v_z, &m.p_k, &m.O_rr, &m.O_tt, &m.O_zz, &m.S})
        *x *= inv;
    return m;
}

}  // namespace

OrificeAverages orifice_time_average(std::span<const CgFields> fields, const OrificeRegion& region) {
    std::vector<OrificeAverages> samples;
    samples.reserve(fields.size());
    for (const CgFields& f : fields) samples.push_back(orifice_average(f, region));
    return mean_of(samples);
}

OrificeAverages orifice_time_average(std::span<const CgSnapshot> snapshots,
                                     const CgOptions& options, const OrificeRegion& region) {
    check_region(options.grid, region);
    std::vector<OrificeAverages> samples(snapshots.size());
    const long n = static_cast<long>(snapshots.size());
    std::exception_ptr error;  // an exception cannot leave the OpenMP region
#pragma omp parallel
    {
        std::optional<CoarseGrainer> grain;
        detail::capture_exception(error, [&] { grain.emplace(options); });
        CgFields fields;
#pragma omp for schedule(dynamic, 1)
        for (long k = 0; k < n; ++k) {
            if (!grain) continue;
            detail::capture_exception(error, [&] {
                (*grain)(snapshots[k], fields);
                samples[k] = orifice_average(fields, region);
            });
        }
    }
    if (error) std::rethrow_exception(error);
    return mean_of(samples);  // in snapshot order: independent of the thread count
}

// ---------------------------------------------------------------------------------------------

namespace {

const AccelerationProfileOptions& checked(const AccelerationProfileOptions& o) {
    if (!(o.orifice_diameter > 0.0) || o.bins <= 0 || !(o.z_over_d_max > o.z_over_d_min) ||
        o.central_diameter < 0.0)
        throw std::invalid_argument("AccelerationProfileOptions: invalid");
    return o;
}

}  // namespace

void AccelerationBins::add(const AccelerationBins& other) {
    if (other.count.size() != count.size()) throw std::invalid_argument("AccelerationBins::add: other bins");
    for (std::size_t b = 0; b < count.size(); ++b) {
        sum[b] += other.sum[b];
        sum2[b] += other.sum2[b];
        count[b] += other.count[b];
    }
}

std::vector<CentralGrain> central_grains(const CgSnapshot& state, const AccelerationProfileOptions& o) {
    checked(o);
    const double d = o.orifice_diameter;
    const double central = o.central_diameter > 0.0 ? o.central_diameter : 0.5 * d;
    const double radius2 = 0.25 * central * central;
    const double bin_width = (o.z_over_d_max - o.z_over_d_min) / o.bins;
    std::vector<CentralGrain> out;
    for (const CgParticle& p : state.particles) {
        if (p.x.x() * p.x.x() + p.x.y() * p.x.y() >= radius2) continue;
        const double u = (p.x.z() / d - o.z_over_d_min) / bin_width;
        if (!(u >= 0.0) || u >= o.bins) continue;
        out.push_back({p.id, std::min(static_cast<int>(u), o.bins - 1), p.v.z()});
    }
    return out;
}

void add_accelerations(std::span<const CentralGrain> earlier, double t_earlier, const CgSnapshot& later,
                       std::span<const LeavingGrain> left, AccelerationBins& bins) {
    const double dt = later.time - t_earlier;
    if (!(dt > 0.0)) throw std::invalid_argument("acceleration profile: states not in time order");
    std::unordered_map<long, double> later_v_z;
    later_v_z.reserve(later.particles.size());
    for (const CgParticle& p : later.particles) later_v_z.emplace(p.id, p.v.z());
    std::unordered_map<long, const LeavingGrain*> exits;
    for (const LeavingGrain& g : left)
        if (g.time > t_earlier && g.time <= later.time) exits.emplace(g.id, &g);
    for (const CentralGrain& g : earlier) {
        double a = 0.0;
        if (const auto it = later_v_z.find(g.id); it != later_v_z.end()) {
            a = (it->second - g.v_z) / dt;
        } else if (const auto e = exits.find(g.id); e != exits.end()) {
            a = (e->second->v_z - g.v_z) / (e->second->time - t_earlier);
        } else {
            continue;  // removed in between for another reason (none in a discharge)
        }
        bins.sum[g.bin] += a;
        bins.sum2[g.bin] += a * a;
        ++bins.count[g.bin];
    }
}

AccelerationProfile profile_of(const AccelerationBins& bins, const AccelerationProfileOptions& options) {
    AccelerationProfile profile;
    const double bin_width = (options.z_over_d_max - options.z_over_d_min) / options.bins;
    for (int b = 0; b < options.bins; ++b) {
        const long n = bins.count[b];
        const double mean = n > 0 ? bins.sum[b] / n : 0.0;
        double error = 0.0;
        if (n > 1) {
            const double variance = std::max(bins.sum2[b] - n * mean * mean, 0.0) / (n - 1);
            error = std::sqrt(variance / n);
        }
        profile.z_over_d.push_back(options.z_over_d_min + (b + 0.5) * bin_width);
        profile.mean.push_back(mean);
        profile.standard_error.push_back(error);
        profile.count.push_back(n);
    }
    return profile;
}

AccelerationProfileBuilder::AccelerationProfileBuilder(const AccelerationProfileOptions& options)
    : options_(checked(options)), bins_(options.bins) {}

void AccelerationProfileBuilder::add_pair(const CgSnapshot& earlier, const CgSnapshot& later,
                                          std::span<const LeavingGrain> left) {
    if (!(later.time - earlier.time > 0.0))
        throw std::invalid_argument("acceleration profile: snapshots not in time order");
    add_accelerations(central_grains(earlier, options_), earlier.time, later, left, bins_);
}

AccelerationProfile AccelerationProfileBuilder::result() const { return profile_of(bins_, options_); }

AccelerationProfile acceleration_profile(std::span<const CgSnapshot> snapshots,
                                         const AccelerationProfileOptions& options,
                                         std::span<const LeavingGrain> left) {
    AccelerationProfileBuilder builder(options);
    for (std::size_t k = 1; k < snapshots.size(); ++k) builder.add_pair(snapshots[k - 1], snapshots[k], left);
    return builder.result();
}

std::string to_json(const OrificeAverages& a) {
    nlohmann::ordered_json j;
    j["phi"] = a.phi;
    j["phi_volume_mean"] = a.phi_volume_mean;
    j["v_z"] = a.v_z;
    j["p_k"] = a.p_k;
    j["O_rr"] = a.O_rr;
    j["O_tt"] = a.O_tt;
    j["O_zz"] = a.O_zz;
    j["S"] = a.S;
    j["samples"] = a.samples;
    return j.dump();
}

std::string to_json(const AccelerationProfile& p) {
    nlohmann::ordered_json j;
    j["z_over_d"] = p.z_over_d;
    j["mean"] = p.mean;
    j["standard_error"] = p.standard_error;
    j["count"] = p.count;
    return j.dump();
}

}  // namespace silo::analysis
