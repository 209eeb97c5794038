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

    double s;
    if (sin2 >= kParallelSin2High) {
        s = clampd((b * d2 - d1) / sin2, -h1, h1);
    } else {  // rare: only near-parallel axes need the parallel answer
        // Parallel answer: the middle of the overlap of segment 2's projection with segment 1.
        const double ab = b < 0.0 ? -b : b;
        const double lo = fmax(-h1, -d1 - ab * h2);
        const double hi = fmin(h1, -d1 + ab * h2);
        const double s_par = lo <= hi ? 0.5 * (lo + hi) : clampd(-d1, -h1, h1);
        if (sin2 <= kParallelSin2Low) {
            s = s_par;
        } else {
            const double s_gen = clampd((b * d2 - d1) / sin2, -h1, h1);
            const double wgt = (sin2 - kParallelSin2Low) / (kParallelSin2High - kParallelSin2Low);
            s = wgt * s_gen + (1.0 - wgt) * s_par;
        }
    }
    // Two clamping passes: the best t for this s, then the best s for that t.
    const double t = clampd(d2 + s * b, -h2, h2);
    s = clampd(t * b - d1, -h1, h1);
    return {s, t};
}

// Closest points of the two segments.
template <class R>
struct ClosestPointsT {
    Vec3T<R> p1, p2;
};
using ClosestPoints = ClosestPointsT<double>;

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

// Slope g = f' / 2 = p.e - R w / rho (w = p_x e_x + p_y e_y) of the squared rim distance f along
// c + s e (|e| = 1) and its derivative g' = 1 - R x^2 / rho^3 (x = p_x e_y - p_y e_x); NaN on
// the axis (a kink of f, only ever the end of a well).
struct RimSlope {
    double g, dg;
};

SILO_HD RimSlope rim_slope(Vec3 c, Vec3 e, double R, double s) {
    const Vec3 p = c + s * e;
    const double rho = sqrt(p.x * p.x + p.y * p.y);
    const double x = p.x * e.y - p.y * e.x;
    return {dot(p, e) - R * (p.x * e.x + p.y * e.y) / rho, 1.0 - R * x * x / (rho * rho * rho)};
}

// Minimum of f over a convex well [a, b]: the root of g by Newton's method. On the well right of
// the concave interval g is convex, on the left one concave, so Newton started at the far end
// (b, resp. a: `from_b`) approaches the root from one side without overshooting and converges
// quadratically: 4 to 8 steps, against the 48 of the golden section this replaces (the longest
// chain of a GPU contact pass in a discharge). The same operations on every backend: the same
// bits.
SILO_HD double convex_rim_param(Vec3 c, Vec3 e, double R, double a, double b, bool from_b) {
    if (rim_slope(c, e, R, a).g >= 0.0) return a;  // g rises over the well: the minimum is an end
    if (rim_slope(c, e, R, b).g <= 0.0) return b;
    double s = from_b ? b : a;
    for (int it = 0; it < 40; ++it) {
        const RimSlope d = rim_slope(c, e, R, s);
        if (!(d.dg > 0.0)) return s;  // only by rounding at the well's inner end
        const double next = s - d.g / d.dg;
        // Converged when a step no longer moves towards the root (rounding at the last ulps).
        if (from_b ? !(next < s) : !(next > s)) return s;
        s = next < a ? a : (next > b ? b : next);
    }
    return s;
}

// Parameter s in [-h, h] of the point of segment c + s e (|e| = 1) closest to the rim circle.
// The squared distance f(s) = |p|^2 - 2 R rho(s) + R^2 (rho: distance of p(s) from the axis) is
// not convex along a segment in general: a chord can pass the circle twice. But with s0 the
// parameter of the smallest rho0 and A = e_x^2 + e_y^2, rho'' = A rho0^2 / rho^3 falls as |s - s0|
// grows, so f'' = 2 - 2 R rho'' rises: f is concave where rho < rho* = (R A rho0^2)^(1/3) (an
// interval around s0, whose minimum is at its ends) and convex outside it (one well on each side,
// found by Newton's method from its far end). The best of those candidates is the global minimum.
SILO_HD double closest_segment_param_to_rim(Vec3 c, Vec3 e, double h, double R) {
    if (h <= 0.0) return 0.0;
    const double A = e.x * e.x + e.y * e.y;
    double lo = -h, hi = h;  // the concave interval, clamped to the segment
    if (A > 0.0) {
        const double s0 = -(c.x * e.x + c.y * e.y) / A;
        const double px = c.x + s0 * e.x, py = c.y + s0 * e.y;
        const double rho0_2 = px * px + py * py;
        const double rho_star = cube_root(R * A * rho0_2);
        const double u = sqrt(larger(rho_star * rho_star - rho0_2, 0.0) / A);
        lo = clampd(s0 - u, -h, h);
        hi = clampd(s0 + u, -h, h);
    } else {
        lo = hi = 0.0;  // vertical segment: rho is constant and f is convex
    }
    double cand[4] = {lo, hi, -h, h};
    if (lo > -h) cand[2] = convex_rim_param(c, e, R, -h, lo, false);
    if (hi < h) cand[3] = convex_rim_param(c, e, R, hi, h, true);
    double best_s = -h;
    double best_d = closest_rim_point(c + (-h) * e, R).dist2;
    for (int k = 0; k < 4; ++k) {
        const double d = closest_rim_point(c + cand[k] * e, R).dist2;
        if (d < best_d) {
            best_d = d;
            best_s = cand[k];
        }
    }
    const double dh = closest_rim_point(c + h * e, R).dist2;
    return dh < best_d ? h : best_s;
}

}  // namespace silo
