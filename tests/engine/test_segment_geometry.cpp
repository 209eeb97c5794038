// Host-only checks of the geometry and material helpers against independent expectations:
//  - segment-segment closest points against brute-force sampling (random, near-parallel,
//    exactly parallel and zero-length segments);
//  - the closest point of a segment to the orifice rim against brute-force sampling;
//  - shape.hpp mass, volume, d* and inertia against PHYSICS.md's table, a slice quadrature and a
//    Monte-Carlo integral;
//  - contact coefficients against PHYSICS.md's table and the textbook damping formula.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <vector>

#include "engine/core/config.hpp"
#include "engine/physics/contact_params.hpp"
#include "engine/physics/segment_geometry.hpp"
#include "engine/physics/shape.hpp"

using namespace silo;

namespace {

// Exact distance from point p to the segment c + t e, t in [-h, h] (clamped projection).
double point_segment_distance(Vec3 p, Vec3 c, Vec3 e, double h) {
    const double t = std::clamp(dot(p - c, e), -h, h);
    return norm(p - (c + t * e));
}

// Brute force: sample segment 1 at `samples` equally spaced points and take the exact distance of
// each to segment 2. The distance from a point moving along a line to a convex set is convex and
// 1-Lipschitz in the arc length, so the true minimum lies in [brute - ds / 2, brute].
struct Brute {
    double min_dist;
    double min_s;
    double resolution;  // ds / 2
};

Brute brute_segment_distance(Vec3 c1, Vec3 e1, double h1, Vec3 c2, Vec3 e2, double h2,
                             int samples) {
    Brute b{point_segment_distance(c1, c2, e2, h2), 0.0, 0.0};
    if (h1 <= 0.0) return b;
    b.min_dist = 1e300;
    const double ds = 2.0 * h1 / (samples - 1);
    for (int k = 0; k < samples; ++k) {
        const double s = -h1 + k * ds;
        const double d = point_segment_distance(c1 + s * e1, c2, e2, h2);
        if (d < b.min_dist) {
            b.min_dist = d;
            b.min_s = s;
        }
    }
    b.resolution = 0.5 * ds;
    return b;
}

Vec3 random_unit(std::mt19937_64& rng) {
    std::normal_distribution<double> n(0.0, 1.0);
    for (;;) {
        const Vec3 v{n(rng), n(rng), n(rng)};
        const double l = norm(v);
        if (l > 1e-6) return (1.0 / l) * v;
    }
}

// Distance of segment point c + s e from the segment (parameter must be within [-h, h]).
bool on_segment(Vec3 p, Vec3 c, Vec3 e, double h, double tol) {
    const double s = dot(p - c, e);
    const Vec3 off = p - (c + s * e);
    return s >= -h - tol && s <= h + tol && norm(off) <= tol;
}

}  // namespace

// ---------------------------------------------------------------- segment-segment distance

TEST(SegmentGeometry, RandomPairsMatchBruteForce) {
    std::mt19937_64 rng(20240601);
    std::uniform_real_distribution<double> pos(-0.015, 0.015);
    std::uniform_real_distribution<double> half(0.0, 0.01);
    std::uniform_real_distribution<double> u01(0.0, 1.0);
    const int pairs = 4000;
    const int samples = 4001;
    double worst_excess = 0.0;   // code - brute (must be <= ~0)
    double worst_deficit = 0.0;  // brute - code, relative to the sampling bound (must be <= 1)
    for (int k = 0; k < pairs; ++k) {
        const Vec3 c1{pos(rng), pos(rng), pos(rng)};
        const Vec3 c2{pos(rng), pos(rng), pos(rng)};
        const Vec3 e1 = random_unit(rng);
        const Vec3 e2 = random_unit(rng);
        // A few zero-length segments mixed in (spheres use the same code).
        const double h1 = u01(rng) < 0.1 ? 0.0 : half(rng);
        const double h2 = u01(rng) < 0.1 ? 0.0 : half(rng);
        const ClosestPoints cp = closest_points_segments(c1, e1, h1, c2, e2, h2);
        ASSERT_TRUE(on_segment(cp.p1, c1, e1, h1, 1e-14)) << "pair " << k;
        ASSERT_TRUE(on_segment(cp.p2, c2, e2, h2, 1e-14)) << "pair " << k;
        const double code = norm(cp.p1 - cp.p2);
        const Brute b = brute_segment_distance(c1, e1, h1, c2, e2, h2, samples);
        worst_excess = std::max(worst_excess, code - b.min_dist);
        EXPECT_LE(code, b.min_dist + 1e-15) << "pair " << k << " h1=" << h1 << " h2=" << h2;
        EXPECT_GE(code, b.min_dist - b.resolution - 1e-15) << "pair " << k;
        if (b.resolution > 0)
            worst_deficit = std::max(worst_deficit, (b.min_dist - code) / b.resolution);
        // Symmetric in the two segments.
        const ClosestPoints rc = closest_points_segments(c2, e2, h2, c1, e1, h1);
        EXPECT_NEAR(norm(rc.p1 - rc.p2), code, 1e-15) << "pair " << k;
        // Reversing an axis describes the same segment.
        const ClosestPoints fc = closest_points_segments(c1, -e1, h1, c2, e2, h2);
        EXPECT_NEAR(norm(fc.p1 - fc.p2), code, 1e-15) << "pair " << k;
    }
    std::printf("random pairs: worst (code - brute) = %.3e m, worst (brute - code)/(ds/2) = %.3f\n",
                worst_excess, worst_deficit);
}

// Crossing segments (distance zero) and touching configurations of known distance.
TEST(SegmentGeometry, KnownConfigurations) {
    const double h = 0.007;
    // Perpendicular skew segments, common perpendicular along z at the two centres.
    {
        const ClosestPoints cp = closest_points_segments({0, 0, 0}, {1, 0, 0}, h, {0.002, 0, 0.003},
                                                         {0, 1, 0}, h);
        EXPECT_NEAR(norm(cp.p1 - cp.p2), 0.003, 1e-15);
        EXPECT_NEAR(cp.p1.x, 0.002, 1e-15);
        EXPECT_NEAR(cp.p2.y, 0.0, 1e-15);
    }
    // T configuration: the end of segment 2 closest to the middle of segment 1.
    {
        const ClosestPoints cp = closest_points_segments({0, 0, 0}, {1, 0, 0}, h,
                                                         {0.001, 0, h + 0.002}, {0, 0, 1}, h);
        EXPECT_NEAR(norm(cp.p1 - cp.p2), 0.002, 1e-15);
        EXPECT_NEAR(cp.p1.x, 0.001, 1e-15);
    }
    // Collinear, end to end with a gap of 1 mm.
    {
        const ClosestPoints cp = closest_points_segments({0, 0, 0}, {1, 0, 0}, h,
                                                         {2 * h + 0.001, 0, 0}, {1, 0, 0}, h);
        EXPECT_NEAR(norm(cp.p1 - cp.p2), 0.001, 1e-15);
        EXPECT_NEAR(cp.p1.x, h, 1e-15);
        EXPECT_NEAR(cp.p2.x, h + 0.001, 1e-15);
    }
    // Collinear and anti-parallel.
    {
        const ClosestPoints cp = closest_points_segments({0, 0, 0}, {1, 0, 0}, h,
                                                         {-2 * h - 0.001, 0, 0}, {-1, 0, 0}, h);
        EXPECT_NEAR(norm(cp.p1 - cp.p2), 0.001, 1e-15);
        EXPECT_NEAR(cp.p1.x, -h, 1e-15);
    }
}

// Exactly parallel segments: every point of the overlap of the projections is closest; the
// contact point must be the middle of that overlap.
TEST(SegmentGeometry, ExactlyParallelGivesMiddleOfOverlap) {
    const double h1 = 0.007, h2 = 0.005, gap = 0.004;
    struct Case {
        double shift;  // centre of segment 2 along the axis
        double sign;   // +1 parallel, -1 anti-parallel
    };
    const Case cases[] = {{0.0, 1}, {0.001, 1}, {0.003, -1}, {0.009, 1}, {-0.010, -1}, {0.0115, 1}};
    for (const Case& cs : cases) {
        const Vec3 e1{1, 0, 0};
        const Vec3 e2{cs.sign, 0, 0};
        const Vec3 c2{cs.shift, gap, 0};
        const ClosestPoints cp = closest_points_segments({0, 0, 0}, e1, h1, c2, e2, h2);
        const double lo = std::max(-h1, cs.shift - h2);
        const double hi = std::min(h1, cs.shift + h2);
        ASSERT_LE(lo, hi);
        EXPECT_NEAR(cp.p1.x, 0.5 * (lo + hi), 1e-15) << "shift " << cs.shift;
        EXPECT_NEAR(cp.p2.x, 0.5 * (lo + hi), 1e-15) << "shift " << cs.shift;
        EXPECT_NEAR(norm(cp.p1 - cp.p2), gap, 1e-15) << "shift " << cs.shift;
    }
    // Projections do not overlap: the nearest ends.
    {
        const ClosestPoints cp =
            closest_points_segments({0, 0, 0}, {1, 0, 0}, h1, {h1 + h2 + 0.003, gap, 0}, {1, 0, 0}, h2);
        EXPECT_NEAR(cp.p1.x, h1, 1e-15);
        EXPECT_NEAR(cp.p2.x, h1 + 0.003, 1e-15);
        EXPECT_NEAR(norm(cp.p1 - cp.p2), std::hypot(0.003, gap), 1e-15);
    }
}

// Angle between two axes (as lines), accurate for small angles.
double line_angle(Vec3 e1, Vec3 e2) {
    const double c = std::fabs(dot(e1, e2));
    return std::atan2(norm(cross(e1, e2)), c);
}

// Segment 2 turns through parallel about the common normal (the gap direction). The exact
// closest point jumps at angle 0 when the segments overlap only partly (for any nonzero angle it
// is the end of segment 1, at angle 0 every point of the overlap is closest); the code blends
// the parallel answer (middle of the overlap) into the general one for sin^2 between
// kParallelSin2Low and kParallelSin2High, so that the contact point is continuous. Checked:
//  - at angle 0 the point is the middle of the overlap;
//  - between neighbouring angles of a fine sweep the point moves no more than the blend's slope
//    times the step plus a rounding floor. The floor is the conditioning of near-parallel closest
//    points: an O(eps) error in the axes moves the unconstrained closest point by
//    ~eps |w| / sin^2, i.e. ~eps |w| / kParallelSin2High inside the band (a few um here);
//    without the blend the jump would be (hi - lo) / 2 = mm;
//  - the distance stays within the documented blend error (h1 + h2) * angle of brute force;
//  - outside the band the point is the exact general answer (up to the same floor).
// Done for the plain configuration and for randomly rotated copies (rounded inputs).
TEST(SegmentGeometry, NearParallelContinuousContactPoint) {
    const double eps = std::numeric_limits<double>::epsilon();
    const double gap = 0.005;
    struct Case {
        double h1, h2, shift;
    };
    const Case cases[] = {{0.007, 0.004, 0.002},   // segment 2 inside segment 1's span
                          {0.007, 0.007, 0.010}};  // partial overlap: exact answer jumps
    std::mt19937_64 rng(31);
    std::normal_distribution<double> nd(0.0, 1.0);
    for (const Case& cs : cases) {
        const double lo = std::max(-cs.h1, cs.shift - cs.h2), hi = std::min(cs.h1, cs.shift + cs.h2);
        const double mid = 0.5 * (lo + hi);
        // The exact answer for any nonzero angle: line 2 crosses over line 1 at x = shift.
        const double general = std::clamp(cs.shift, -cs.h1, cs.h1);
        const double floor_jump = 4.0 * eps * std::hypot(cs.shift, gap) / kParallelSin2High;
        for (int rep = 0; rep < 4; ++rep) {
            const Quat q = rep == 0 ? Quat{1, 0, 0, 0}
                                    : normalized(Quat{nd(rng), nd(rng), nd(rng), nd(rng)});
            const Vec3 c1{0, 0, 0};
            const Vec3 e1 = rotate(q, Vec3{1, 0, 0});
            const Vec3 c2 = rotate(q, Vec3{cs.shift, 0, gap});
            const double step = 1e-10;
            double prev_s = 0.0, prev_a = 0.0, max_jump = 0.0, max_excess_jump = 0.0;
            for (int k = -20000; k <= 20000; ++k) {
                const double a = k * step;
                const Vec3 e2 = rotate(q, Vec3{std::cos(a), std::sin(a), 0.0});
                const ClosestPoints cp = closest_points_segments(c1, e1, cs.h1, c2, e2, cs.h2);
                const double s = dot(0.5 * (cp.p1 + cp.p2) - c1, e1);  // contact point along axis 1
                if (k > -20000) {
                    // Largest slope of the blend between prev_a and a.
                    const double amax = std::max(std::fabs(a), std::fabs(prev_a));
                    const double slope = std::fabs(general - mid) * 2.0 * amax /
                                         (kParallelSin2High - kParallelSin2Low);
                    const double jump = std::fabs(s - prev_s);
                    max_jump = std::max(max_jump, jump);
                    max_excess_jump = std::max(max_excess_jump, jump - slope * step);
                    EXPECT_LE(jump, slope * step + floor_jump)
                        << "shift " << cs.shift << " rep " << rep << " angle " << a;
                }
                prev_s = s;
                prev_a = a;
                if (k == 0) {
                    EXPECT_NEAR(s, mid, rep == 0 ? 1e-15 : 1e-12) << "shift " << cs.shift;
                    EXPECT_NEAR(norm(cp.p1 - cp.p2), gap, 1e-15);
                }
                const double ang = line_angle(e1, e2);
                if (std::sin(ang) > 1.01 * std::sqrt(kParallelSin2High)) {
                    EXPECT_NEAR(s, general, floor_jump) << "angle " << a;
                }
                if (k % 10 == 0) {
                    const Brute b = brute_segment_distance(c1, e1, cs.h1, c2, e2, cs.h2, 2001);
                    const double code = norm(cp.p1 - cp.p2);
                    EXPECT_LE(code, b.min_dist + (cs.h1 + cs.h2) * ang + 1e-15) << "angle " << a;
                    EXPECT_GE(code, b.min_dist - b.resolution - 1e-15) << "angle " << a;
                }
            }
            std::printf("near-parallel shift %.3f rep %d: largest contact-point move between angles "
                        "1e-10 rad apart %.3e m (beyond the blend slope: %.3e m; floor %.1e m)\n",
                        cs.shift, rep, max_jump, max_excess_jump, floor_jump);
        }
        // Log-spaced angles up to 0.5 rad, both signs: distance against brute force; exact
        // outside the blend band.
        for (double a = 1e-9; a < 0.5; a *= 1.7) {
            for (double sgn : {1.0, -1.0}) {
                const Vec3 e1{1, 0, 0};
                const Vec3 e2{std::cos(sgn * a), std::sin(sgn * a), 0.0};
                const Vec3 c2{cs.shift, 0, gap};
                const ClosestPoints cp = closest_points_segments({0, 0, 0}, e1, cs.h1, c2, e2, cs.h2);
                const Brute b = brute_segment_distance({0, 0, 0}, e1, cs.h1, c2, e2, cs.h2, 4001);
                const double code = norm(cp.p1 - cp.p2);
                const double allow = a * a < kParallelSin2High ? (cs.h1 + cs.h2) * a : 0.0;
                EXPECT_LE(code, b.min_dist + allow + 1e-15) << "angle " << sgn * a;
                EXPECT_GE(code, b.min_dist - b.resolution - 1e-15) << "angle " << sgn * a;
            }
        }
    }
}

// Random near-parallel pairs (any offsets, in-plane and skew): distances against brute force.
// Inside the blend band (sin^2 < kParallelSin2High) the code trades up to (h1 + h2) * angle of
// distance for continuity (segment_geometry.hpp); outside it the distance must be exact.
TEST(SegmentGeometry, NearParallelRandomPairs) {
    std::mt19937_64 rng(77);
    std::uniform_real_distribution<double> pos(-0.01, 0.01);
    std::uniform_real_distribution<double> half(0.001, 0.01);
    std::uniform_real_distribution<double> lg(-12.0, -1.0);
    double worst_in_band = 0.0, worst_in_band_rel = 0.0, worst_outside = 0.0;
    for (int k = 0; k < 3000; ++k) {
        const Vec3 e1 = random_unit(rng);
        const Vec3 perturb = random_unit(rng);
        const double size = std::pow(10.0, lg(rng));
        Vec3 e2 = e1 + size * (perturb - dot(perturb, e1) * e1);
        e2 = (1.0 / norm(e2)) * e2;
        if (k % 2) e2 = -e2;
        const Vec3 c1{pos(rng), pos(rng), pos(rng)};
        const Vec3 c2{pos(rng), pos(rng), pos(rng)};
        const double h1 = half(rng), h2 = half(rng);
        const ClosestPoints cp = closest_points_segments(c1, e1, h1, c2, e2, h2);
        ASSERT_TRUE(on_segment(cp.p1, c1, e1, h1, 1e-14));
        ASSERT_TRUE(on_segment(cp.p2, c2, e2, h2, 1e-14));
        const Brute b = brute_segment_distance(c1, e1, h1, c2, e2, h2, 4001);
        const double code = norm(cp.p1 - cp.p2);
        const double ang = line_angle(e1, e2);
        const bool in_band = norm2(cross(e1, e2)) < 1.01 * kParallelSin2High;
        const double allow = in_band ? (h1 + h2) * ang : 0.0;
        EXPECT_LE(code, b.min_dist + allow + 1e-15) << "pair " << k << " angle " << ang;
        EXPECT_GE(code, b.min_dist - b.resolution - 1e-15) << "pair " << k;
        if (in_band) {
            worst_in_band = std::max(worst_in_band, code - b.min_dist);
            if (ang > 0) worst_in_band_rel = std::max(worst_in_band_rel, (code - b.min_dist) / ((h1 + h2) * ang));
        } else {
            worst_outside = std::max(worst_outside, code - b.min_dist);
        }
    }
    std::printf("near-parallel random: distance excess in blend band worst %.3e m (%.3f of "
                "(h1+h2)*angle), outside %.3e m\n", worst_in_band, worst_in_band_rel, worst_outside);
}

// Zero-length segments: point-segment and point-point.
TEST(SegmentGeometry, ZeroLengthSegments) {
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> pos(-0.01, 0.01);
    std::uniform_real_distribution<double> half(0.0, 0.01);
    for (int k = 0; k < 2000; ++k) {
        const Vec3 p{pos(rng), pos(rng), pos(rng)};
        const Vec3 c{pos(rng), pos(rng), pos(rng)};
        const Vec3 e = random_unit(rng);
        const double h = half(rng);
        const double expect = point_segment_distance(p, c, e, h);
        // The point's own "axis" must not matter.
        const Vec3 ep = random_unit(rng);
        const ClosestPoints a = closest_points_segments(p, ep, 0.0, c, e, h);
        EXPECT_NEAR(norm(a.p1 - a.p2), expect, 1e-15);
        EXPECT_NEAR(norm(a.p1 - p), 0.0, 1e-18);
        const ClosestPoints b = closest_points_segments(c, e, h, p, ep, 0.0);
        EXPECT_NEAR(norm(b.p1 - b.p2), expect, 1e-15);
        EXPECT_NEAR(norm(b.p2 - p), 0.0, 1e-18);
        // Point-point.
        const ClosestPoints pp = closest_points_segments(p, ep, 0.0, c, e, 0.0);
        EXPECT_NEAR(norm(pp.p1 - pp.p2), norm(p - c), 1e-18);
        // Point exactly on the segment's axis line, beyond and within it.
        const ClosestPoints on = closest_points_segments(c + (0.5 * h) * e, ep, 0.0, c, e, h);
        EXPECT_NEAR(norm(on.p1 - on.p2), 0.0, 1e-15);
    }
}

// ---------------------------------------------------------------- segment to orifice rim

// The point of a rod's core closest to the orifice rim, for the paper's rod shapes and small to
// large orifices: random segments within reach of the rim (any orientation), nearly horizontal
// segments near the rim plane (chords that pass the circle twice: two wells), nearly vertical
// ones, and segments over the middle of the hole. Brute force: 4001 samples refined by ternary
// search around the best one. The code must never be worse than that (1e-12 m).
TEST(SegmentGeometry, ClosestParamToRimMatchesBruteForce) {
    std::mt19937_64 rng(99);
    std::uniform_real_distribution<double> u01(0.0, 1.0);
    struct Rod {
        double r, h;
    };
    const Rod rods[] = {{0.004, 0.006}, {0.0030303, 0.0069697}, {0.0025, 0.0075}};
    const int per_case = 1000;
    const int samples = 4001;
    int missed = 0, missed_contact = 0, contacts = 0;
    double worst_miss = 0.0;
    for (double R : {0.006, 0.01, 0.03}) {
        for (const Rod& rod : rods) {
            const double r = rod.r;
            for (int k = 0; k < per_case; ++k) {
                const double h = k % 16 == 0 ? 0.0 : rod.h;
                const double phi = 2 * kPi * u01(rng);
                const Vec3 q{R * std::cos(phi), R * std::sin(phi), 0.0};
                const Vec3 off = ((h + 2 * r) * std::cbrt(u01(rng))) * random_unit(rng);
                Vec3 c = q + off;
                Vec3 e = random_unit(rng);
                switch (k % 4) {
                    case 1:  // nearly horizontal, near the rim plane
                        e = Vec3{e.x, e.y, 0.05 * e.z};
                        c.z = r * (2.0 * u01(rng) - 1.0);
                        break;
                    case 2:  // nearly vertical
                        e = Vec3{0.02 * e.x, 0.02 * e.y, e.z};
                        break;
                    case 3:
                        if (k % 8 == 3)  // over the middle of the hole
                            c = Vec3{0.3 * R * (2 * u01(rng) - 1), 0.3 * R * (2 * u01(rng) - 1),
                                     r * (2 * u01(rng) - 1)};
                        break;
                    default:
                        break;
                }
                e = (1.0 / norm(e)) * e;
                const double s = closest_segment_param_to_rim(c, e, h, R);
                ASSERT_GE(s, -h);
                ASSERT_LE(s, h);
                auto dist = [&](double t) {
                    const Vec3 p = c + t * e;
                    return std::hypot(std::hypot(p.x, p.y) - R, p.z);
                };
                const double code = dist(s);
                double brute = dist(0.0);
                if (h > 0) {
                    const double ds = 2 * h / (samples - 1);
                    double best_t = -h;
                    brute = 1e300;
                    for (int m = 0; m < samples; ++m) {
                        const double t = -h + m * ds;
                        const double d = dist(t);
                        if (d < brute) {
                            brute = d;
                            best_t = t;
                        }
                    }
                    double a = std::max(-h, best_t - ds), b = std::min(h, best_t + ds);
                    for (int it = 0; it < 100; ++it) {
                        const double m1 = a + (b - a) / 3, m2 = b - (b - a) / 3;
                        if (dist(m1) < dist(m2)) b = m2; else a = m1;
                    }
                    brute = std::min(brute, dist(0.5 * (a + b)));
                }
                const bool contact = brute < r;
                contacts += contact;
                if (code > brute + 1e-12) {
                    ++missed;
                    missed_contact += contact;
                    worst_miss = std::max(worst_miss, code - brute);
                    ADD_FAILURE() << "R = " << R << " r = " << r << " h = " << h << ": rim distance "
                                  << code << " at s = " << s << ", brute force " << brute
                                  << " (overlap " << r - brute << " vs code " << r - code << ")";
                }
            }
        }
    }
    std::printf("rim: %d cases worse than brute force (%d of %d contacts), worst by %.3e m\n",
                missed, missed_contact, contacts, worst_miss);
}

// ---------------------------------------------------------------- shapes and mass properties

namespace {

struct TableRow {
    const char* name;
    bool sphere;
    double aspect;
    double d, a, volume, mass, dstar, kn, gamma_n, tc;  // SI
};

// PHYSICS.md's table (mm, mm^3, g, us converted to SI).
const TableRow kTable[] = {
    {"sphere", true, 0.0, 9.900e-3, 0.0, 508.0e-9, 0.3150e-3, 9.90e-3, 6.236e4, 0.2101, 158.0e-6},
    {"L/d=2.5", false, 2.5, 8.000e-3, 12.00e-3, 871.3e-9, 0.5402e-3, 11.85e-3, 1.323e5, 0.4008, 142.0e-6},
    {"L/d=3.3", false, 3.3, 6.061e-3, 13.94e-3, 518.7e-9, 0.3216e-3, 9.97e-3, 1.040e5, 0.2741, 123.6e-6},
    {"L/d=4.0", false, 4.0, 5.000e-3, 15.00e-3, 360.0e-9, 0.2232e-3, 8.83e-3, 8.749e4, 0.2095, 112.3e-6},
};

RunParams params_of(const TableRow& row) {
    RunConfig c;
    c.particles.shape = row.sphere ? ShapeKind::kSphere : ShapeKind::kSpherocylinder;
    if (!row.sphere) c.particles.aspect_ratio = row.aspect;
    return make_run_params(c);
}

// Half the printed last digit, relative: the table's rounding.
double rounding(double printed, double unit) { return 0.5 * unit / printed; }

}  // namespace

TEST(Shape, MatchesPhysicsTable) {
    for (const TableRow& row : kTable) {
        const RunParams rp = params_of(row);
        const ShapeProperties& s = rp.shape;
        SCOPED_TRACE(row.name);
        EXPECT_NEAR(2 * s.radius, row.d, 0.5e-6);
        EXPECT_NEAR(2 * s.half_axis, row.a, 0.5e-5);
        EXPECT_NEAR(s.volume / row.volume, 1.0, rounding(row.volume * 1e9, 0.1) + 1e-12);
        EXPECT_NEAR(s.mass / row.mass, 1.0, rounding(row.mass * 1e3, 1e-4) + 1e-12);
        EXPECT_NEAR(s.equivalent_diameter, row.dstar, 0.5e-5 + 1e-12);
        // Independent of the code: V = pi r^2 a + 4/3 pi r^3, d* = (6 V / pi)^(1/3), m = rho V.
        const double r = s.radius, a = 2 * s.half_axis;
        const double V = kPi * r * r * a + 4.0 / 3.0 * kPi * r * r * r;
        EXPECT_NEAR(s.volume, V, 1e-15 * V);
        EXPECT_NEAR(s.mass, 620.0 * V, 1e-15 * s.mass);
        EXPECT_NEAR(s.equivalent_diameter, std::cbrt(6 * V / kPi), 1e-15);
        // End-to-end length is 20 mm for rods.
        if (!row.sphere) {
            EXPECT_NEAR(a + 2 * r, 0.020, 1e-15);
        }
    }
    // Sphere: I = 2/5 m r^2 about every axis.
    const RunParams sp = params_of(kTable[0]);
    const double I = 0.4 * sp.shape.mass * sp.shape.radius * sp.shape.radius;
    EXPECT_NEAR(sp.shape.inertia_parallel / I, 1.0, 1e-14);
    EXPECT_NEAR(sp.shape.inertia_perpendicular / I, 1.0, 1e-14);
}

// Inertia by slices along the axis: a slice at height z is a disc of radius rho(z); its moment
// about the axis is 1/2 rho^2 dm, about a perpendicular axis through the centre 1/4 rho^2 dm +
// z^2 dm. Composite Simpson with many slices is accurate to ~1e-10.
TEST(Shape, InertiaMatchesSliceQuadrature) {
    for (const TableRow& row : kTable) {
        const RunParams rp = params_of(row);
        const ShapeProperties& s = rp.shape;
        const double r = s.radius, h = s.half_axis, rho = 620.0;
        auto radius2_at = [&](double z) {
            const double over = std::fabs(z) - h;
            return over <= 0 ? r * r : std::max(0.0, r * r - over * over);
        };
        // Integrate separately over the cylinder and each cap (smooth pieces).
        auto simpson = [&](double z0, double z1, auto f) {
            const int n = 20000;
            const double dz = (z1 - z0) / n;
            double sum = f(z0) + f(z1);
            for (int k = 1; k < n; ++k) sum += (k % 2 ? 4.0 : 2.0) * f(z0 + k * dz);
            return sum * dz / 3.0;
        };
        auto integrate = [&](auto f) {
            double total = simpson(-h - r, -h, f) + simpson(h, h + r, f);
            if (h > 0) total += simpson(-h, h, f);
            return total;
        };
        const double mass = integrate([&](double z) { return rho * kPi * radius2_at(z); });
        const double ipar = integrate([&](double z) {
            const double r2 = radius2_at(z);
            return rho * kPi * r2 * 0.5 * r2;
        });
        const double iperp = integrate([&](double z) {
            const double r2 = radius2_at(z);
            return rho * kPi * r2 * (0.25 * r2 + z * z);
        });
        SCOPED_TRACE(row.name);
        EXPECT_NEAR(s.mass / mass, 1.0, 1e-9);
        EXPECT_NEAR(s.inertia_parallel / ipar, 1.0, 1e-9);
        EXPECT_NEAR(s.inertia_perpendicular / iperp, 1.0, 1e-9);
    }
}

// Monte Carlo: uniform points in the bounding box, kept inside the capsule (distance to the core
// segment below r). Fixed seed; 4e6 points give ~0.1 % statistical error on each moment.
TEST(Shape, InertiaMatchesMonteCarlo) {
    std::mt19937_64 rng(12345);
    for (const TableRow& row : kTable) {
        const RunParams rp = params_of(row);
        const ShapeProperties& s = rp.shape;
        const double r = s.radius, h = s.half_axis, rho = 620.0;
        std::uniform_real_distribution<double> ux(-r, r), uz(-h - r, h + r);
        const int n = 4000000;
        double inside = 0, sxy = 0, sxz = 0;
        for (int k = 0; k < n; ++k) {
            const double x = ux(rng), y = ux(rng), z = uz(rng);
            const double zc = std::clamp(z, -h, h);
            if (x * x + y * y + (z - zc) * (z - zc) >= r * r) continue;
            inside += 1;
            sxy += x * x + y * y;
            sxz += x * x + z * z;
        }
        const double box = (2 * r) * (2 * r) * (2 * (h + r));
        const double vol = box * inside / n;
        const double ipar = rho * box * sxy / n;
        const double iperp = rho * box * sxz / n;
        SCOPED_TRACE(row.name);
        EXPECT_NEAR(s.volume / vol, 1.0, 0.005);
        EXPECT_NEAR(s.inertia_parallel / ipar, 1.0, 0.005);
        EXPECT_NEAR(s.inertia_perpendicular / iperp, 1.0, 0.005);
        std::printf("%s: MC/code  V %.5f  I_par %.5f  I_perp %.5f\n", row.name, vol / s.volume,
                    ipar / s.inertia_parallel, iperp / s.inertia_perpendicular);
    }
}

// ---------------------------------------------------------------- contact coefficients

TEST(ContactParams, MatchPhysicsTable) {
    for (const TableRow& row : kTable) {
        const RunParams rp = params_of(row);
        const ContactParams& c = rp.contact;
        const double m = rp.shape.mass, d = 2 * rp.shape.radius;
        SCOPED_TRACE(row.name);
        // Table (4 significant digits).
        EXPECT_NEAR(c.kn / row.kn, 1.0, 1e-3);
        EXPECT_NEAR(c.gamma_n / row.gamma_n, 1.0, 1e-3);
        EXPECT_NEAR(contact_time(rp) / row.tc, 1.0, 1e-3);
        // Definitions: k_n = 2e5 m g / d; gamma_n equals the textbook damping for e = 0.9 and
        // m_eff = m / 2; k_t = 2/7 k_n, gamma_t = gamma_n, mu = 0.5.
        EXPECT_NEAR(c.kn, 2e5 * m * 9.8 / d, 1e-12 * c.kn);
        const double le = std::log(0.9);
        const double textbook = 2 * std::sqrt(0.5 * m * c.kn) * std::fabs(le) / std::sqrt(kPi * kPi + le * le);
        EXPECT_NEAR(c.gamma_n, textbook, 1e-12 * textbook);
        EXPECT_NEAR(c.kt, 2.0 / 7.0 * c.kn, 1e-12 * c.kn);
        EXPECT_DOUBLE_EQ(c.gamma_t, c.gamma_n);
        EXPECT_DOUBLE_EQ(c.mu, 0.5);
        // The damped half period with m_eff = m / 2 restitutes exactly e = 0.9.
        const double meff = 0.5 * m;
        const double zeta = c.gamma_n / (2 * meff);
        const double wd = std::sqrt(c.kn / meff - zeta * zeta);
        EXPECT_NEAR(std::exp(-zeta * kPi / wd), 0.9, 1e-12);
    }
}
