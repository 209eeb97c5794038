// Least-squares fits that several engine tests use to read a rate off a time series: the
// validation checks' own (validation/setup.hpp).
#pragma once

#include "validation/setup.hpp"

namespace silo::test {

using validation::slope;

}  // namespace silo::test
