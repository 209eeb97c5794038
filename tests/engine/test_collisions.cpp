// Binary collisions of two free, equal particles (head-on spheres, rods side-on and end-on),
// spheres at two speeds, and a sphere against the side wall and the bottom, against the linear
// spring-dashpot theory: the checks of validation/collisions.hpp (their header states the
// theory and the tolerances), the same rows that `silo selftest` prints.
#include "tests/common/expect_rows.hpp"
#include "tests/engine/backend_param.hpp"
#include "validation/collisions.hpp"

using namespace silo;
using namespace silo::test;
using namespace silo::validation;

namespace {
class Collisions : public ::testing::TestWithParam<std::string> {};
}  // namespace

TEST_P(Collisions, HeadOnSpheres) {
    SILO_BACKEND_OR_SKIP(backend, GetParam());
    expect_all_pass(pair_collision(*backend, PairGeometry::kSpheresHeadOn));
}

TEST_P(Collisions, RodsSideOn) {
    SILO_BACKEND_OR_SKIP(backend, GetParam());
    expect_all_pass(pair_collision(*backend, PairGeometry::kRodsSideOn));
}

TEST_P(Collisions, RodsEndOn) {
    SILO_BACKEND_OR_SKIP(backend, GetParam());
    expect_all_pass(pair_collision(*backend, PairGeometry::kRodsEndOn));
}

// Slow and fast impacts: a linear contact restitutes the same e at every speed.
TEST_P(Collisions, RestitutionIndependentOfSpeed) {
    SILO_BACKEND_OR_SKIP(backend, GetParam());
    expect_all_pass(restitution_independent_of_speed(*backend));
}

TEST_P(Collisions, SphereBouncesOffTheSideWall) {
    SILO_BACKEND_OR_SKIP(backend, GetParam());
    expect_all_pass(wall_bounce(*backend, WallKind::kSide));
}

TEST_P(Collisions, SphereBouncesOnTheBottomFromAbove) {
    SILO_BACKEND_OR_SKIP(backend, GetParam());
    expect_all_pass(wall_bounce(*backend, WallKind::kBottom));
}

INSTANTIATE_TEST_SUITE_P(Backends, Collisions, ::testing::ValuesIn(silo::test::all_backends()), silo::test::backend_name);
