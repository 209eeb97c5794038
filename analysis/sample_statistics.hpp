#pragma once
// Small statistics of samples that the analysis, the reports and the validation checks share:
// the mean over seeds with its standard error, and the least-squares straight line. Header-only, so that the validation checks (which link the
// engine, not the analysis) use the same operations in the same order.

#include <cmath>
#include <cstddef>
#include <limits>
#include <span>
#include <vector>

namespace silo::analysis {

// The mean of n values and its standard error, the sample standard deviation / sqrt(n): over
// seeds, the scatter includes the different initial packings. NaN mean with no value, NaN
// error with fewer than two.
struct MeanAndError {
    std::size_t n = 0;
    double mean = std::numeric_limits<double>::quiet_NaN();
    double standard_error = std::numeric_limits<double>::quiet_NaN();
};

inline MeanAndError mean_and_standard_error(std::span<const double> values) {
    MeanAndError m;
    m.n = values.size();
    if (m.n == 0) return m;
    double sum = 0.0;
    for (double v : values) sum += v;
    const double n = static_cast<double>(m.n);
    m.mean = sum / n;
    if (m.n < 2) return m;
    double squares = 0.0;
    for (double v : values) squares += (v - m.mean) * (v - m.mean);
    m.standard_error = std::sqrt(squares / (n - 1.0) / n);
    return m;
}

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
