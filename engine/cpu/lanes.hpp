// Lanes: kLanes doubles operated on together, the R with which the lane-generic physics (Vec3T,
// contact_force, touching_contact) computes several contacts at once on the CPU. Each lane gets
// exactly the operations one double would: + - * / and sqrt are correctly rounded in every lane
// as in a scalar register, the build contracts no multiply-add (-ffp-contract=off), and the
// physics' conditions are choices (choose, any_lane, all_lanes), so a contact computed in a lane
// has the bits of the same contact computed alone (and on the GPU).
//
// GCC's vector extension: the compiler splits the four lanes into the registers the target has
// (two SSE registers at the x86-64-v2 baseline, one AVX register where built for it).
#pragma once

#if defined(__SSE2__)
#include <immintrin.h>
#endif

#include <cmath>

#include "engine/physics/hd.hpp"
#include "engine/physics/vec3.hpp"

#if !defined(__GNUC__)
#error "engine/cpu/lanes.hpp needs GCC's or Clang's vector extension"
#endif

namespace silo {

constexpr int kLanes = 4;

typedef double LaneDoubles __attribute__((vector_size(8 * kLanes)));
typedef long long LaneBits __attribute__((vector_size(8 * kLanes)));

// The result of comparing lanes: all ones in a lane where true.
struct LaneMask {
    LaneBits bits;
};

struct Lanes {
    LaneDoubles v;
    Lanes() = default;
    // A constant of the physics (0.5, the dt, a contact coefficient) in every lane.
    Lanes(double s) : v{s, s, s, s} {}  // NOLINT: implicit, as a double constant in the physics
    explicit Lanes(LaneDoubles d) : v(d) {}
};

SILO_HD_INLINE Lanes operator+(Lanes a, Lanes b) { return Lanes(a.v + b.v); }
SILO_HD_INLINE Lanes operator-(Lanes a, Lanes b) { return Lanes(a.v - b.v); }
SILO_HD_INLINE Lanes operator*(Lanes a, Lanes b) { return Lanes(a.v * b.v); }
SILO_HD_INLINE Lanes operator/(Lanes a, Lanes b) { return Lanes(a.v / b.v); }
SILO_HD_INLINE Lanes operator-(Lanes a) { return Lanes(-a.v); }
SILO_HD_INLINE Lanes& operator+=(Lanes& a, Lanes b) { a.v += b.v; return a; }
SILO_HD_INLINE Lanes& operator-=(Lanes& a, Lanes b) { a.v -= b.v; return a; }
SILO_HD_INLINE LaneMask operator<(Lanes a, Lanes b) { return {a.v < b.v}; }
SILO_HD_INLINE LaneMask operator>(Lanes a, Lanes b) { return {a.v > b.v}; }
SILO_HD_INLINE LaneMask operator>=(Lanes a, Lanes b) { return {a.v >= b.v}; }
SILO_HD_INLINE LaneMask operator!(LaneMask mask) { return {~mask.bits}; }

SILO_HD_INLINE Lanes choose(LaneMask mask, Lanes if_true, Lanes if_false) {
    return Lanes(mask.bits ? if_true.v : if_false.v);
}
SILO_HD_INLINE Vec3T<Lanes> choose(LaneMask mask, Vec3T<Lanes> if_true, Vec3T<Lanes> if_false) {
    return {choose(mask, if_true.x, if_false.x), choose(mask, if_true.y, if_false.y),
            choose(mask, if_true.z, if_false.z)};
}
SILO_HD_INLINE bool any_lane(LaneMask mask) {
    bool any = false;
    for (int l = 0; l < kLanes; ++l) any |= mask.bits[l] != 0;
    return any;
}
SILO_HD_INLINE bool all_lanes(LaneMask mask) {
    bool all = true;
    for (int l = 0; l < kLanes; ++l) all &= mask.bits[l] != 0;
    return all;
}

// The square root of each lane, correctly rounded as the scalar sqrt.
SILO_HD_INLINE Lanes sqrt(Lanes a) {
#if defined(__AVX__)
    return Lanes(LaneDoubles(_mm256_sqrt_pd(__m256d(a.v))));
#elif defined(__SSE2__)
    const __m128d lo = _mm_sqrt_pd(_mm_set_pd(a.v[1], a.v[0]));
    const __m128d hi = _mm_sqrt_pd(_mm_set_pd(a.v[3], a.v[2]));
    return Lanes(LaneDoubles{lo[0], lo[1], hi[0], hi[1]});
#else
    LaneDoubles r;
    for (int l = 0; l < kLanes; ++l) r[l] = std::sqrt(a.v[l]);
    return Lanes(r);
#endif
}

// kLanes consecutive doubles (any alignment) as lanes, and back.
SILO_HD_INLINE Lanes load_lanes(const double* from) {
    LaneDoubles v;
    __builtin_memcpy(&v, from, sizeof v);
    return Lanes(v);
}
SILO_HD_INLINE void store_lanes(double* to, Lanes a) { __builtin_memcpy(to, &a.v, sizeof a.v); }

}  // namespace silo
