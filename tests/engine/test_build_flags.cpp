// The bit-identity the docs promise (CPU = GPU, one thread = many, resumed = uninterrupted) needs
// every build type to round a * b + c twice: no fused multiply-add contracted by the compiler.
// x = 1 + 2^-30: x * x = 1 + 2^-29 + 2^-60, whose last term a double cannot hold, so x * x - (1 +
// 2^-29) is 0 with two roundings and 2^-60 fused. The function is compiled for a CPU with FMA, so
// without -ffp-contract=off the compiler would fuse it; the test then fails.
#include <gtest/gtest.h>

#include <cmath>

namespace {

__attribute__((target("fma"), noinline)) double multiply_add(double a, double b, double c) { return a * b + c; }

TEST(BuildFlags, MultiplyAddIsRoundedTwiceInEveryBuildType) {
    if (!__builtin_cpu_supports("fma")) GTEST_SKIP() << "this CPU has no FMA: nothing could be fused";
    const double x = 1.0 + std::ldexp(1.0, -30);
    const double c = -(1.0 + std::ldexp(1.0, -29));
    EXPECT_EQ(std::fma(x, x, c), std::ldexp(1.0, -60)) << "the fused reference";
    volatile double a = x, b = x, cc = c;  // not folded at compile time
    EXPECT_EQ(multiply_add(a, b, cc), 0.0) << "a * b + c was contracted into a fused multiply-add";
}

}  // namespace
