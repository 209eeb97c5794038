#pragma once
// Streamlines of an azimuthally averaged in-plane velocity field (v_r, v_z) on a regular (r, z)
// grid, as the paper draws them over its speed maps (Fig. 7). Each line is integrated with
// classical fourth-order Runge-Kutta in arc length (dx/ds = v / |v|, so that a line advances at
// the same pace through fast and slow regions) on the bilinearly interpolated field, from a seed
// both downstream and upstream. The axis r = 0 is a mirror: v_r is odd and v_z even in r there,
// so the interpolation between the first node column and its mirror image stays smooth.

#include <cstddef>
#include <span>
#include <vector>

namespace silo::analysis {

// Node positions are uniform: r[k] = r0 + k dr, z[k] = z0 + k dz. Values are [nz][nr] (z slowest),
// as in the CG files (analysis/cg_output.hpp).
struct PlaneField {
    std::span<const double> r, z;
    std::span<const double> v_r, v_z;
    // Optional: where mask < mask_min, a line stops (no material: packing fraction below a floor).
    std::span<const double> mask;
    double mask_min = 0.0;
};

struct StreamlineOptions {
    // Step in arc length, as a fraction of the smaller grid spacing.
    double step_fraction = 0.25;
    // A line stops where the speed falls below this fraction of the mean speed over the material
    // (the nodes the mask keeps; all nodes without a mask): in a stagnant zone the direction is
    // noise. The mean, not the largest speed: the jet at the orifice runs tens of times faster
    // than a bulk that descends as a column under rotation, and a floor set by the jet would
    // leave that bulk without lines.
    double speed_floor = 0.05;
    // Longest line, in units of the grid's larger extent (r or z), each direction.
    double max_length = 3.0;
};

struct Point2 {
    double r = 0.0, z = 0.0;
};
using Polyline = std::vector<Point2>;

// Bilinear value of (v_r, v_z) at (r, z); false outside the grid's node range in z or beyond its
// last node in r (r between 0 and the first node uses the mirror image).
bool interpolate_velocity(const PlaneField& field, double r, double z, double& v_r, double& v_z);

// The streamline through one seed: upstream part reversed, then downstream, as one polyline
// (at least the seed itself when the seed lies in the field).
Polyline trace_streamline(const PlaneField& field, Point2 seed, const StreamlineOptions& options = {});

// Lines through `count` seeds evenly spaced on the segment from `a` to `b` (ends included);
// seeds outside the field or in a stagnant or masked region give no line. Lines shorter than
// two points are dropped.
std::vector<Polyline> streamlines_from_line(const PlaneField& field, Point2 a, Point2 b, int count,
                                            const StreamlineOptions& options = {});

}  // namespace silo::analysis
