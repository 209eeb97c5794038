// A free symmetric top (rod L/d = 3.3) against Euler's equations, and a free sphere keeping its
// angular velocity: the checks of validation/free_rotation.hpp (its header states the theory),
// the same rows that `silo selftest` prints. Below them, the small-angle sine and cosine and the
// cube root the step uses instead of the library's.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "tests/common/expect_rows.hpp"
#include "tests/engine/backend_param.hpp"
#include "validation/free_rotation.hpp"

using namespace silo;
using namespace silo::test;
using namespace silo::validation;

namespace {
class Rotation : public ::testing::TestWithParam<std::string> {};
}  // namespace

TEST_P(Rotation, FreeSymmetricTop) {
    SILO_BACKEND_OR_SKIP(backend, GetParam());
    expect_all_pass(symmetric_top(*backend, 1e-6, 100000));  // 0.1 s
    expect_all_pass(symmetric_top(*backend, 1e-4, 2000));    // 0.2 s
}

TEST_P(Rotation, FreeSphereKeepsOmega) {
    SILO_BACKEND_OR_SKIP(backend, GetParam());
    expect_all_pass(free_sphere(*backend));
}

// The small-angle sine and cosine of a time step's rotation (plain + and *, the same bits on
// every backend) against the C library's, over the whole range where the series is used: within
// 1 ulp, and equal where the library is exact (sin 0 = 0, cos 0 = 1, odd and even symmetry).
TEST(SmallAngle, SeriesSinCosAgreeWithTheLibraryToAnUlp) {
    int checked = 0;
    for (double h = -0.00999; h < 0.01; h += 1.37e-5) {
        double s, c;
        sin_cos(h, s, c);
        const double ulp_s = std::nextafter(std::fabs(std::sin(h)), 1.0) - std::fabs(std::sin(h));
        const double ulp_c = std::nextafter(std::cos(h), 2.0) - std::cos(h);
        ASSERT_LE(std::fabs(s - std::sin(h)), ulp_s) << "h = " << h;
        ASSERT_LE(std::fabs(c - std::cos(h)), ulp_c) << "h = " << h;
        double s2, c2;
        sin_cos(-h, s2, c2);
        ASSERT_EQ(s2, -s);
        ASSERT_EQ(c2, c);
        ++checked;
    }
    EXPECT_GT(checked, 1000);
    double s, c;
    sin_cos(0.0, s, c);
    EXPECT_EQ(s, 0.0);
    EXPECT_EQ(c, 1.0);
    sin_cos(0.5, s, c);  // beyond the series: the library's
    EXPECT_EQ(s, std::sin(0.5));
    EXPECT_EQ(c, std::cos(0.5));
}

TEST(CubeRoot, WithinTwoUlpOfTheExtendedPrecisionRootOverEveryMagnitude) {
    int checked = 0;
    double worst = 0.0;
    for (double x = 1e-300; x < 1e300; x *= 1.0137) {
        // The 80-bit library root, rounded: glibc's double cbrt itself is up to 3 ulp off.
        const double want = static_cast<double>(std::cbrt(static_cast<long double>(x)));
        const double ulp = std::nextafter(want, 2.0 * want) - want;
        worst = std::max(worst, std::fabs(silo::cube_root(x) - want) / ulp);
        ++checked;
    }
    EXPECT_GT(checked, 90000);
    EXPECT_LE(worst, 2.0);
    // Exact cubes come out exact; zero stays zero.
    EXPECT_EQ(silo::cube_root(8.0), 2.0);
    EXPECT_EQ(silo::cube_root(27.0), 3.0);
    EXPECT_EQ(silo::cube_root(1e-9), 1e-3);
    EXPECT_EQ(silo::cube_root(0.0), 0.0);
}

INSTANTIATE_TEST_SUITE_P(Backends, Rotation, ::testing::ValuesIn(silo::test::all_backends()), silo::test::backend_name);
