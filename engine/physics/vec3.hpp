// Small fixed-size vector and quaternion types shared by both backends. Eigen is used on the host
// side (analysis, coarse graining); the physics kernels use these PODs so they compile unchanged
// under nvcc and stay trivially copyable into device memory.
#pragma once

#include <cmath>

#include "engine/physics/hd.hpp"

namespace silo {

// A 3-vector of R: of doubles (Vec3) everywhere, and of lanes of doubles where the CPU backend
// computes several contacts at once (engine/cpu/lanes.hpp) with the same functions, and so the
// same operations on each lane as on one double.
template <class R>
struct Vec3T {
    R x, y, z;
};
using Vec3 = Vec3T<double>;

// The scalar of a product deduced from the vector alone (a double constant times lanes).
template <class R>
struct ScalarOf {
    using type = R;
};
template <class R>
using ScalarOfT = typename ScalarOf<R>::type;

template <class R>
SILO_HD Vec3T<R> operator+(Vec3T<R> a, Vec3T<R> b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
template <class R>
SILO_HD Vec3T<R> operator-(Vec3T<R> a, Vec3T<R> b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
template <class R>
SILO_HD Vec3T<R> operator-(Vec3T<R> a) { return {-a.x, -a.y, -a.z}; }
template <class R>
SILO_HD Vec3T<R> operator*(ScalarOfT<R> s, Vec3T<R> a) { return {s * a.x, s * a.y, s * a.z}; }
template <class R>
SILO_HD Vec3T<R> operator*(Vec3T<R> a, ScalarOfT<R> s) { return {s * a.x, s * a.y, s * a.z}; }
template <class R>
SILO_HD Vec3T<R>& operator+=(Vec3T<R>& a, Vec3T<R> b) { a.x += b.x; a.y += b.y; a.z += b.z; return a; }
template <class R>
SILO_HD Vec3T<R>& operator-=(Vec3T<R>& a, Vec3T<R> b) { a.x -= b.x; a.y -= b.y; a.z -= b.z; return a; }
template <class R>
SILO_HD R dot(Vec3T<R> a, Vec3T<R> b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
template <class R>
SILO_HD Vec3T<R> cross(Vec3T<R> a, Vec3T<R> b) {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
template <class R>
SILO_HD R norm2(Vec3T<R> a) { return dot(a, a); }
template <class R>
SILO_HD R norm(Vec3T<R> a) { return sqrt(dot(a, a)); }

// What a comparison of two R gives: bool for doubles, a mask for lanes.
template <class R>
using MaskOf = decltype(R{} < R{});
// The branch-free forms of the lane-generic physics: for one double a plain choice, any_lane and
// all_lanes the condition itself (engine/cpu/lanes.hpp has the lanes' forms).
template <class T>
SILO_HD T choose(bool mask, T if_true, T if_false) {
    return mask ? if_true : if_false;
}
SILO_HD bool any_lane(bool mask) { return mask; }
SILO_HD bool all_lanes(bool mask) { return mask; }

SILO_HD Vec3 zero3() { return {0.0, 0.0, 0.0}; }
// max(a, b) inline: the host compiler makes fmax a library call (x86 has no max instruction with
// fmax's NaN rule) and the gather takes one per contact. Equal to fmax unless a is NaN.
SILO_HD double larger(double a, double b) { return a < b ? b : a; }

// Unit quaternion (w, x, y, z) rotating body-frame vectors into the space frame.
struct Quat {
    double w, x, y, z;
};

SILO_HD Quat operator*(Quat a, Quat b) {
    return {a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z,
            a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
            a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
            a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w};
}
SILO_HD Quat conj(Quat q) { return {q.w, -q.x, -q.y, -q.z}; }
SILO_HD Quat normalized(Quat q) {
    const double s = 1.0 / sqrt(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z);
    return {q.w * s, q.x * s, q.y * s, q.z * s};
}
// sin(h) and cos(h). A time step turns a grain by |omega| dt ~ 1e-4 rad: there the Taylor
// series (terms to h^9 and h^10, remainder below 1e-25 of the result for |h| < 0.01) is used,
// because it is plain + and * and so gives the same bits on the CPU and the GPU; the libraries'
// sin and cos differ between the two in the last bit, which made the rods of a CPU and a GPU
// run drift apart (1e-7 m after 2000 steps). Larger angles (set-up, tests) use sin and cos.
SILO_HD void sin_cos(double h, double& s, double& c) {
    if (fabs(h) < 0.01) {
        const double h2 = h * h;
        s = h * (1.0 - h2 * (1.0 / 6.0) * (1.0 - h2 * (1.0 / 20.0) * (1.0 - h2 * (1.0 / 42.0) * (1.0 - h2 * (1.0 / 72.0)))));
        c = 1.0 - h2 * 0.5 * (1.0 - h2 * (1.0 / 12.0) * (1.0 - h2 * (1.0 / 30.0) * (1.0 - h2 * (1.0 / 56.0) * (1.0 - h2 * (1.0 / 90.0)))));
        return;
    }
    s = sin(h);
    c = cos(h);
}
// Cube root of x >= 0 by Newton's method from a start taken from the exponent (frexp and
// ldexp are exact everywhere): plain arithmetic, hence the same bits on the CPU and the GPU,
// whose library cbrt differ in the last bit (a rod at the orifice rim then moved differently on
// the two). Within a few ulp of cbrt; 0, NaN and infinity are returned as they are.
SILO_HD double cube_root(double x) {
    if (!(x > 0.0) || x > 1.79e308) return x;
    int e = 0;
    const double m = frexp(x, &e);  // x = m 2^e, m in [0.5, 1)
    int q = e / 3, r = e % 3;
    if (r < 0) {
        r += 3;
        q -= 1;
    }
    // cbrt(x) = cbrt(a) 2^q with a = m 2^r in [0.5, 4): Newton on a, whose cube root lies in
    // [0.79, 1), [1, 1.26) or [1.26, 1.59): a start within 12%.
    const double a = ldexp(m, r);
    double y = r == 0 ? 0.9 : (r == 1 ? 1.13 : 1.42);
    for (int k = 0; k < 6; ++k) y -= (y * y * y - a) / (3.0 * y * y);
    y = ldexp(y, q);
    return y;
}
// Rotation by angle `angle` about unit axis `u`.
SILO_HD Quat axis_angle(Vec3 u, double angle) {
    double s, c;
    sin_cos(0.5 * angle, s, c);
    return {c, s * u.x, s * u.y, s * u.z};
}
// v' = q v q*, written out (Rodrigues form) to avoid two quaternion products.
SILO_HD Vec3 rotate(Quat q, Vec3 v) {
    const Vec3 u{q.x, q.y, q.z};
    const Vec3 t = 2.0 * cross(u, v);
    return v + q.w * t + cross(u, t);
}
SILO_HD Vec3 rotate_inverse(Quat q, Vec3 v) { return rotate(conj(q), v); }
// The body symmetry axis (body e_z) in the space frame.
SILO_HD Vec3 body_axis(Quat q) {
    return {2.0 * (q.x * q.z + q.w * q.y), 2.0 * (q.y * q.z - q.w * q.x),
            1.0 - 2.0 * (q.x * q.x + q.y * q.y)};
}

}  // namespace silo
