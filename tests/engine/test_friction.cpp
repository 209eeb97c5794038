// Coulomb friction on an inclined plane (a rod sticking and sliding, a sphere rolling and
// slipping) against rigid-body theory with mu = 0.5: the checks of validation/incline.hpp (its
// header states the theory, incline.cpp why the springs are preloaded near the friction angle),
// at the angles `silo selftest` uses.
#include "tests/common/expect_rows.hpp"
#include "tests/engine/backend_param.hpp"
#include "validation/incline.hpp"

using namespace silo;
using namespace silo::test;
using namespace silo::validation;

namespace {
class Friction : public ::testing::TestWithParam<std::string> {};
}  // namespace

TEST_P(Friction, RodSticksBelowFrictionAngle) {
    SILO_BACKEND_OR_SKIP(backend, GetParam());
    for (double theta : kRodStickAngles) expect_all_pass(rod_sticks(*backend, theta));
}

TEST_P(Friction, RodSlidesAboveFrictionAngle) {
    SILO_BACKEND_OR_SKIP(backend, GetParam());
    for (double theta : kRodSlideAngles) expect_all_pass(rod_slides(*backend, theta));
}

TEST_P(Friction, SphereRollsWithFiveSevenths) {
    SILO_BACKEND_OR_SKIP(backend, GetParam());
    for (double theta : kSphereRollAngles) expect_all_pass(sphere_rolls(*backend, theta));
}

TEST_P(Friction, SphereSlipsAboveSevenHalvesMu) {
    SILO_BACKEND_OR_SKIP(backend, GetParam());
    for (double theta : kSphereSlipAngles) expect_all_pass(sphere_slips(*backend, theta));
}

INSTANTIATE_TEST_SUITE_P(Backends, Friction, ::testing::ValuesIn(silo::test::all_backends()), silo::test::backend_name);
