// Closest points between two line segments (the cores of two spherocylinders) and between a
// segment and a circle (the orifice rim). Segments are given as centre c, unit axis e and half
// length h, i.e. the points c + s e with s in [-h, h]; h = 0 is a sphere and uses the same code.
#pragma once

#include "engine/physics/hd.hpp"
#include "engine/physics/vec3.hpp"

namespace silo {

SILO_HD double clampd(double v, double lo, double hi) { return v < lo ? lo : (v > hi ? hi : v); }

struct SegmentPair {
    double s;  // parameter on segment 1
    double t;  // parameter on segment 2
};

// Squared sine of the angle below which the axes count as parallel. Between the two thresholds
// the parallel answer (middle of the overlap) and the general answer are blended, so that the
// contact point moves continuously as two rods turn through parallel. The band is narrow enough
// that the distance error it allows (h * angle) stays far below realistic contact overlaps.
constexpr double kParallelSin2Low = 1e-14;
constexpr double kParallelSin2High = 1e-12;

SILO_HD SegmentPair closest_segment_params(Vec3 c1, Vec3 e1, double h1, Vec3 c2, Vec3 e2,
                                           double h2) {
    const Vec3 w = c1 - c2;
    const double b = dot(e1, e2);
    const double d1 = dot(e1, w);
    const double d2 = dot(e2, w);
    const double sin2 = 1.0 - b * b;

    // Parallel answer: the middle of the overlap of segment 2's projection with segment 1.
    const double ab = b < 0.0 ? -b : b;
    const double lo = fmax(-h1, -d1 - ab * h2);
    const double hi = fmin(h1, -d1 + ab * h2);
    double s_par = lo <= hi ? 0.5 * (lo + hi) : clampd(-d1, -h1, h1);

    double s;
    if (sin2 <= kParallelSin2Low) {
        s = s_par;
    } else {
        double s_gen = clampd((b * d2 - d1) / sin2, -h1, h1);
        if (sin2 < kParallelSin2High) {
            const double wgt = (sin2 - kParallelSin2Low) / (kParallelSin2High - kParallelSin2Low);
            s = wgt * s_gen + (1.0 - wgt) * s_par;
        } else {
            s = s_gen;
        }
    }
    // Two clamping passes: the best t for this s, then the best s for that t.
    const double t = clampd(d2 + s * b, -h2, h2);
    s = clampd(t * b - d1, -h1, h1);
    return {s, t};
}

// Closest points of the two segments.
struct ClosestPoints {
    Vec3 p1, p2;
};

SILO_HD ClosestPoints closest_points_segments(Vec3 c1, Vec3 e1, double h1, Vec3 c2, Vec3 e2,
                                              double h2) {
    const SegmentPair st = closest_segment_params(c1, e1, h1, c2, e2, h2);
    return {c1 + st.s * e1, c2 + st.t * e2};
}

// Distance from point p to the horizontal circle of radius R centred on the z axis at height 0,
// and the closest point on the circle. For p on the axis every rim point is equally close; the
// +x direction is taken.
struct RimPoint {
    Vec3 q;
    double dist2;
};

SILO_HD RimPoint closest_rim_point(Vec3 p, double R) {
    const double rho = sqrt(p.x * p.x + p.y * p.y);
    Vec3 q;
    if (rho > 0.0) {
        q = {R * p.x / rho, R * p.y / rho, 0.0};
    } else {
        q = {R, 0.0, 0.0};
    }
    const double dr = rho - R;
    return {q, dr * dr + p.z * p.z};
}

// Parameter s in [-h, h] of the point of segment c + s e closest to the rim circle. The squared
// distance is not convex along a segment in general, so it is sampled on a fixed grid and the best
// bracket is refined by golden-section search (fixed iteration count: deterministic on every
// backend).
SILO_HD double closest_segment_param_to_rim(Vec3 c, Vec3 e, double h, double R) {
    if (h <= 0.0) return 0.0;
    constexpr int kSamples = 9;
    double best_s = -h;
    double best_d = closest_rim_point(c + (-h) * e, R).dist2;
    const double ds = 2.0 * h / (kSamples - 1);
    for (int k = 1; k < kSamples; ++k) {
        const double s = -h + k * ds;
        const double d = closest_rim_point(c + s * e, R).dist2;
        if (d < best_d) {
            best_d = d;
            best_s = s;
        }
    }
    double a = fmax(-h, best_s - ds);
    double b = fmin(h, best_s + ds);
    constexpr double kInvPhi = 0.6180339887498949;
    double x1 = b - kInvPhi * (b - a);
    double x2 = a + kInvPhi * (b - a);
    double f1 = closest_rim_point(c + x1 * e, R).dist2;
    double f2 = closest_rim_point(c + x2 * e, R).dist2;
    for (int it = 0; it < 40; ++it) {
        if (f1 < f2) {
            b = x2;
            x2 = x1;
            f2 = f1;
            x1 = b - kInvPhi * (b - a);
            f1 = closest_rim_point(c + x1 * e, R).dist2;
        } else {
            a = x1;
            x1 = x2;
            f1 = f2;
            x2 = a + kInvPhi * (b - a);
            f2 = closest_rim_point(c + x2 * e, R).dist2;
        }
    }
    const double s = 0.5 * (a + b);
    // The refined point must not be worse than the best sample (a bracket edge can win).
    return closest_rim_point(c + s * e, R).dist2 <= best_d ? s : best_s;
}

}  // namespace silo
