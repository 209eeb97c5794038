// What the nematic order S reads for grains that have no order at all. S is the largest
// eigenvalue of the phi-weighted mean of u u^T over a region (analysis/orifice_averages.hpp);
// for a finite number of grains with random axes it is well above the 1/3 of an infinite
// isotropic sample (the largest of three eigenvalues of a noisy tensor), about 0.4 at the
// orifice. Set beside a measured <S> it says how much of it is order.
#pragma once

#include "reports/campaign_data.hpp"

namespace silo::reports {

// The expected S of grains with isotropic random axes, placed uniformly at the packing fraction
// `phi` around the orifice region (the cylinder of diameter D and height 1 cm on the orifice)
// and weighted by the overlap of their Gaussian coarse-graining kernel (width d*/2, PHYSICS.md)
// with the region, as the coarse graining weights them. A fixed-seed Monte Carlo of 400
// samples (standard error about 0.001): the same inputs give the same value.
double random_orientation_order(double phi, double orifice_mm, const ShapeInfo& shape);

// The same for exactly n grains of equal weight (no kernel): the textbook case, for the tests.
double random_orientation_order(int grains, int samples = 400);

}  // namespace silo::reports
