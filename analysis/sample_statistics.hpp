#pragma once
// Small statistics of samples that the analysis, the reports and the validation checks share:
// the least-squares straight line. Header-only, so that the validation checks (which link the
// engine, not the analysis) use the same operations in the same order.

#include <cstddef>
#include <limits>
#include <vector>

namespace silo::analysis {

// y = intercept + slope x by ordinary least squares. Where all x are equal (or there are none)
// no slope is determined: `determined` is false, `slope` NaN and `intercept` the mean of y.
struct StraightLine {
    double intercept = std::numeric_limits<double>::quiet_NaN();
    double slope = std::numeric_limits<double>::quiet_NaN();
    bool determined = false;
};

inline StraightLine least_squares_line(const std::vector<double>& x, const std::vector<double>& y) {
    const double n = static_cast<double>(x.size());
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (std::size_t i = 0; i < x.size(); ++i) {
        sx += x[i];
        sy += y[i];
        sxx += x[i] * x[i];
        sxy += x[i] * y[i];
    }
    const double denominator = n * sxx - sx * sx;
    StraightLine line;
    line.determined = denominator != 0;
    const double b = line.determined ? (n * sxy - sx * sy) / denominator : 0.0;
    line.intercept = (sy - b * sx) / n;
    if (line.determined) line.slope = b;
    return line;
}

}  // namespace silo::analysis
