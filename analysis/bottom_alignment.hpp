#pragma once
// Orientation of the rods lying on the rotating bottom (To et al., PRE 103, 062905 (2021): the
// pegs at the bottom align at a mean angle <theta> of about 15 degrees to the bottom's motion).
// theta is the angle, in the horizontal plane, between a rod's projected axis and the local
// direction of the bottom's motion e_theta (the azimuth); an axis has no sign, so theta lies in
// [0, 90] degrees. Rods in random orientation give a mean of 45 degrees.

#include <span>
#include <vector>

#include "analysis/coarse_graining.hpp"
#include "engine/io/run_file.hpp"

namespace silo::analysis {

struct BottomLayerOptions {
    double radius = 0.0;           // r of the spherocylinder (m)
    double half_axis = 0.0;        // half the segment length a / 2 (m)
    double orifice_diameter = 0.0; // rods above the orifice touch no bottom: left out
    // A rod touches the bottom when its lowest point is within this fraction of r of z = 0.
    double contact_tolerance = 0.1;
    // Rods steeper than this (degrees from the horizontal) have no meaningful in-plane angle.
    double max_tilt_deg = 30.0;
};

struct BottomAlignment {
    int rods = 0;                  // rods counted (over all snapshots given)
    double mean_angle_deg = 0.0;   // <theta>
    double angle_stderr_deg = 0.0; // sample std / sqrt(rods) (rods within a snapshot are correlated: a floor)
};

// Adds the rods of one snapshot that touch the bottom to `sums` (call once per snapshot, then
// finish()). Spheres (half_axis 0) have no axis: nothing is counted.
class BottomAlignmentSums {
public:
    explicit BottomAlignmentSums(const BottomLayerOptions& options) : options_(options) {}
    void add(std::span<const CgParticle> particles);
    // Another's sums (of other snapshots) added to these: the in-run series keeps one per instant.
    void add(const BottomAlignmentSums& other);
    BottomAlignment finish() const;
    int count() const { return n_; }
    double sum() const { return sum_; }
    double sum_of_squares() const { return sum2_; }
    void restore(int count, double sum, double sum_of_squares);

private:
    BottomLayerOptions options_;
    int n_ = 0;
    double sum_ = 0.0, sum2_ = 0.0;
};

// The instants (indices into times) the alignment takes: up to `count` picked evenly from those
// in [t0, t1]. The one rule of the snapshots and of the in-run series.
std::vector<std::size_t> alignment_instants(std::span<const double> times, double t0, double t1, int count = 20);

// The alignment over up to `snapshots` snapshots of a run file, picked evenly from those in
// [t0, t1] (the flow-rate window: the stationary flow). Measured where the run finishes and stored
// with its result, so a campaign moved without its run files still has it.
BottomAlignment measure_bottom_alignment(RunFileReader& reader, double orifice_diameter, double t0, double t1,
                                         int snapshots = 20);

}  // namespace silo::analysis
