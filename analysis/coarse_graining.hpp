#pragma once
// Coarse graining (Goldhirsch / Babic, as in MercuryCG) of DEM snapshots onto an axisymmetric
// (r, z) grid: packing fraction, density, momentum, velocity, kinetic stress, contact stress
// (line integral along the branch vector), orientation tensor and nematic order, in cylindrical
// components and averaged over the azimuth. Method, conventions and options:
// docs/analysis-coarse-graining.md.
//
// Silo geometry: the cylinder axis is the z axis, the bottom is at z = 0. Cylindrical components
// are ordered (r, t, z) = (radial, azimuthal, vertical) in every vector and 3x3 tensor here.

#include <Eigen/Dense>

#include <cstddef>
#include <exception>
#include <functional>
#include <memory>
#include <span>
#include <vector>

namespace silo::analysis {

// ---------------------------------------------------------------------------------------------
// Input: one snapshot held in memory (filled by whoever reads the engine's output).

struct CgParticle {
    long id;               // stable across snapshots (used by the a_eff profile)
    Eigen::Vector3d x;     // centre of mass (m)
    Eigen::Vector3d v;     // velocity (m/s)
    Eigen::Vector3d axis;  // unit symmetry axis (sign irrelevant; any unit vector for a sphere)
    double volume;         // m^3
    double mass;           // kg
};

// Each contact is listed once. i, j index CgSnapshot::particles; j < 0 marks a wall contact
// (side wall, bottom or orifice rim), and then force_on_i is the wall's force on particle i.
struct CgContact {
    int i;
    int j;
    Eigen::Vector3d point;       // contact point (used for wall contacts: end of the branch)
    Eigen::Vector3d force_on_i;  // N, force exerted on i (by j, or by the wall)
};

struct CgSnapshot {
    double time;  // s
    std::vector<CgParticle> particles;
    std::vector<CgContact> contacts;
};

// ---------------------------------------------------------------------------------------------
// Grid and options.

// Nodes sit at the centres of nr x nz equal cells covering [0, r_max] x [z_min, z_max]; a field
// value at a node also stands for its cell (orifice averages integrate cell by cell).
struct CgGrid {
    int nr = 40;
    int nz = 120;
    double r_max = 0.095;  // silo radius R_c = D_c / 2 (PHYSICS.md)
    double z_min = 0.0;
    double z_max = 0.36;

    double dr() const { return r_max / nr; }
    double dz() const { return (z_max - z_min) / nz; }
    double r(int ir) const { return (ir + 0.5) * dr(); }
    double z(int iz) const { return z_min + (iz + 0.5) * dz(); }
    int size() const { return nr * nz; }
    // Node storage order: z runs fastest.
    int index(int ir, int iz) const { return ir * nz + iz; }

    bool operator==(const CgGrid&) const = default;
};

struct CgOptions {
    // Equivalent diameter d* of the particles (m); sets the default width.
    double d_star = 0.0;
    // Gaussian width w (m); 0 means d_star / 2 (PHYSICS.md).
    double width = 0.0;
    // Cutoff c (m): a particle (or a point of a branch) at (rho_i, z_i) contributes to the node
    // (r, z) only if |r - rho_i| < c and |z - z_i| < c (a box in the (r, z) plane, the whole
    // circle in the azimuth; the Gaussian mass left out is ~1.3e-4 at 4 w); 0 means 4 w.
    double cutoff = 0.0;
    // Gauss-Legendre points of the branch line integral of the contact stress; 0 means
    // 2 + ceil(|branch| / w), clamped to [3, 8] (pointwise error below ~3e-5 of the kernel peak
    // for branches up to 4 w).
    int line_points = 0;
    CgGrid grid;

    double kernel_width() const;     // w; throws std::invalid_argument when neither is set
    double cutoff_distance() const;  // c

    bool operator==(const CgOptions&) const = default;
};

// ---------------------------------------------------------------------------------------------
// Output fields. Node n = grid.index(ir, iz). Tensors are 3x3 in the cylindrical basis
// (r, t, z) at the node; the contact stress has the force component as row and the branch
// component as column (it need not be symmetric), the other tensors are symmetric.
// Sign convention (PHYSICS.md): stresses are negative in compression.

struct CgFields {
    CgGrid grid;
    double width = 0.0;
    double cutoff = 0.0;
    int snapshot_count = 0;  // snapshots averaged
    double time = 0.0;       // mean time of those snapshots
    double time_first = 0.0;
    double time_last = 0.0;

    // Additive kernel sums. Averaging over snapshots averages these, then the derived fields
    // are recomputed from the averages (finalize_fields).
    std::vector<double> number_density;            // sum phi_k (1/m^3)
    std::vector<double> packing_fraction;          // sum V_i phi_k
    std::vector<double> density;                   // sum m_i phi_k (kg/m^3)
    std::vector<Eigen::Vector3d> momentum;         // sum m_i v_i phi_k (kg/(m^2 s))
    std::vector<Eigen::Matrix3d> momentum_flux;    // sum m_i v_i v_i phi_k (Pa)
    std::vector<Eigen::Matrix3d> orientation_sum;  // sum l_i l_i phi_k (1/m^3)
    std::vector<Eigen::Matrix3d> contact_stress;   // -sum f b^T int phi_k ds (Pa)

    // Derived fields (finalize_fields). Where a denominator is 0 (no particle within reach) the
    // derived value is 0.
    std::vector<Eigen::Vector3d> velocity;        // V = P / rho
    std::vector<Eigen::Matrix3d> kinetic_stress;  // -sum m_i v'_i v'_i phi_k = -(M - rho V V)
    std::vector<Eigen::Matrix3d> orientation;     // O = sum l l phi_k / sum phi_k
    std::vector<double> nematic_order;            // S, largest eigenvalue of O

    // Total stress, kinetic + contact, at node n.
    Eigen::Matrix3d stress(int n) const { return kinetic_stress[n] + contact_stress[n]; }
};

// Zero-filled fields on the grid of the options.
CgFields make_empty_fields(const CgOptions& options);

// Derived fields from the additive sums.
void finalize_fields(CgFields& fields);

// One snapshot, azimuthally averaged analytically (docs: modified Bessel functions). Each thread
// keeps the workspace (~10 MB) of its last options for the next call; a CoarseGrainer makes
// that explicit. Throws std::invalid_argument for invalid options and std::out_of_range for a
// contact index outside the particles.
CgFields coarse_grain(const CgSnapshot& snapshot, const CgOptions& options);

// The same with the kernel tables and work arrays kept between calls, for coarse graining many
// snapshots on one grid. Not thread safe: one per thread.
class CoarseGrainer {
public:
    explicit CoarseGrainer(const CgOptions& options);
    ~CoarseGrainer();
    CoarseGrainer(CoarseGrainer&&) noexcept;
    CoarseGrainer& operator=(CoarseGrainer&&) noexcept;
    CgFields operator()(const CgSnapshot& snapshot);
    // Into existing fields, reusing their storage.
    void operator()(const CgSnapshot& snapshot, CgFields& fields);

private:
    struct Workspace;
    std::unique_ptr<Workspace> workspace_;
};

// Time average of several snapshots: mean of the additive sums, then the derived fields (so the
// kinetic stress measures fluctuations about the window's mean velocity, and O, S come from the
// averaged tensor). Snapshots are coarse grained in parallel (OpenMP) and summed in their given
// order, so the result does not depend on the number of threads.
CgFields coarse_grain_average(std::span<const CgSnapshot> snapshots, const CgOptions& options);

// The snapshots with time in [t_begin, t_end) (half open, so that adjacent windows share none).
std::vector<std::size_t> snapshots_in_window(std::span<const CgSnapshot> snapshots,
                                             double t_begin, double t_end);

// The field at an instant: average of the snapshots within [centre - half_width,
// centre + half_width) (the paper's 1 s windows: half_width = 0.5 s). Throws
// std::invalid_argument when the window holds no snapshot.
CgFields coarse_grain_window(std::span<const CgSnapshot> snapshots, double centre,
                             double half_width, const CgOptions& options);

// Streaming time average, for snapshots read one at a time. add() takes the result of
// coarse_grain (or of another average, weighted by its snapshot count).
class CgAverager {
public:
    explicit CgAverager(const CgOptions& options);
    void add(const CgFields& fields);
    // Adds another average's sums (the same grid): the average of both sets of snapshots.
    void merge(const CgAverager& other);
    int count() const { return sum_.snapshot_count; }
    CgFields result() const;  // throws std::logic_error when nothing was added
    // The running sums (snapshot_count, time_first, time_last and the additive fields) and the
    // sum of the times, for saving an average under way; restore() takes what they returned.
    const CgFields& sums() const { return sum_; }
    double time_sum() const { return time_sum_; }
    void restore(CgFields sums, double time_sum);  // throws std::invalid_argument for another grid

private:
    CgFields sum_;
    double time_sum_ = 0.0;
};

// The grid of the (r, z) field maps of a discharge: nr x nz nodes over the silo radius and the
// column, from the bottom to the top of the bed (highest centre column_top) plus a particle's
// reach (half_axis + radius) and 2 d*. The one grid of the maps from snapshots
// (campaign/orifice_measurement.cpp) and from the in-run analysis.
CgOptions column_cg_options(double d_star, double silo_diameter, double column_top, double half_axis,
                            double radius, int nr, int nz);

// Whether the instant t belongs to the field window around `centre`: [centre - half,
// centre + half), its end closed (to 1e-12 s) when it is the run's only window, a frame over
// all of the run's snapshots.
inline bool in_field_window(double t, double centre, double half, bool only_window) {
    return t >= centre - half && t < centre + half + (only_window ? 1e-12 : 0);
}
// Whether an instant at t, and so every later one, lies past that window: its sums are final.
inline bool past_field_window(double t, double centre, double half, bool only_window) {
    return !(t < centre + half + (only_window ? 1e-12 : 0));
}

// Brute-force reference for validation: the 3-D Cartesian fields, with the Gaussian taken over
// all space (no cutoff) and the branch line integral done exactly (error function), evaluated at
// azimuthal_points equally spaced angles around each node's circle, turned into the local
// cylindrical components and averaged. O(particles x nodes x angles): small inputs only.
CgFields coarse_grain_reference(const CgSnapshot& snapshot, const CgOptions& options,
                                int azimuthal_points);

namespace detail {

// Exponentially scaled modified Bessel functions I_n(x) e^{-x}, n = 0, 1, 2, x >= 0
// (Abramowitz & Stegun 9.8.1-9.8.4, relative error below 6e-7).
struct ScaledBessel {
    double i0, i1, i2;
};
ScaledBessel scaled_bessel_i012(double x);

// Runs work(); if it throws, keeps the first exception in `first` (thread safe). Used inside
// OpenMP regions, which an exception must not leave.
void capture_exception(std::exception_ptr& first, const std::function<void()>& work);

// Gauss-Legendre rule on [0, 1]: nodes s_k and weights summing to 1.
struct LineRule {
    std::vector<double> s, weight;
};
LineRule gauss_legendre_01(int points);

}  // namespace detail

}  // namespace silo::analysis
