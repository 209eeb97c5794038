// Bitwise equality of orifice averages member by member (the struct has padding, whose bytes
// a memcmp would compare too).
#pragma once

#include <cstring>
#include <vector>

#include "analysis/orifice_averages.hpp"

namespace silo::test {

inline bool same_bits(const analysis::OrificeAverages& a, const analysis::OrificeAverages& b) {
    for (const analysis::OrificeQuantity& q : analysis::kOrificeQuantities)
        if (std::memcmp(&(a.*q.member), &(b.*q.member), sizeof(double)) != 0) return false;
    return a.samples == b.samples;
}

inline bool same_orifice_rows(const std::vector<analysis::OrificeAverages>& a,
                              const std::vector<analysis::OrificeAverages>& b) {
    if (a.size() != b.size()) return false;
    for (std::size_t k = 0; k < a.size(); ++k)
        if (!same_bits(a[k], b[k])) return false;
    return true;
}

}  // namespace silo::test
