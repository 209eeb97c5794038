// Least-squares fits that several engine tests use to read a rate off a time series.
#pragma once

#include <cstddef>
#include <vector>

namespace silo::test {

// Slope of the least-squares line through (t[i], y[i]).
inline double slope(const std::vector<double>& t, const std::vector<double>& y) {
    double st = 0, sy = 0, stt = 0, sty = 0;
    const double n = static_cast<double>(t.size());
    for (std::size_t i = 0; i < t.size(); ++i) {
        st += t[i];
        sy += y[i];
        stt += t[i] * t[i];
        sty += t[i] * y[i];
    }
    return (n * sty - st * sy) / (n * stt - st * st);
}

}  // namespace silo::test
