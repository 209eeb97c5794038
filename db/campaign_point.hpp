// Where a run sits in a campaign's matrix: the shape (label and L/d), the orifice D, the
// rotation f and the seed. The campaign expansion, the database and the reports identify a task,
// a run and every average over seeds by it, and compare, group and sort by the functions here.
// It lives in db/ (header only) because db/ is the lowest module that stores it: campaign/ and
// reports/ both depend on db/, never the other way round.
#pragma once

#include <cmath>
#include <cstdint>
#include <string>
#include <tuple>

namespace silo {

struct CampaignPoint {
    std::string shape;          // shape label
    double aspect_ratio = 1.0;  // L/d of the shape, 1 for spheres
    double orifice_mm = 0.0;    // D; 0 for a fill (stored as NULL)
    double rotation_hz = 0.0;   // f; 0 for a fill (stored as NULL)
    int64_t seed = 0;           // 0 in an average over seeds (see over_seeds)

    // The point of the average over the seeds of this one.
    CampaignPoint over_seeds() const {
        CampaignPoint p = *this;
        p.seed = 0;
        return p;
    }
    // Same shape label, and D and f within the tolerance of same_value; the seed and L/d are
    // not compared (the label names the shape, and a lookup by (shape, D, f) means every seed).
    bool is_at(const std::string& shape_label, double D, double f) const;

    friend bool operator==(const CampaignPoint&, const CampaignPoint&) = default;
};

// D (mm) and f (Hz) compare with a tolerance of 1e-6: the reports round them to 1e-6 on reading
// (normalized_parameter), so that points of one parameter agree whatever arithmetic made them.
inline bool same_value(double a, double b) { return std::abs(a - b) < 1e-6; }

inline bool CampaignPoint::is_at(const std::string& shape_label, double D, double f) const {
    return shape == shape_label && same_value(orifice_mm, D) && same_value(rotation_hz, f);
}

// The order of the report's tables and figures: by L/d, then label (the order of the shapes),
// then D, f and seed.
inline bool operator<(const CampaignPoint& a, const CampaignPoint& b) {
    return std::tie(a.aspect_ratio, a.shape, a.orifice_mm, a.rotation_hz, a.seed) <
           std::tie(b.aspect_ratio, b.shape, b.orifice_mm, b.rotation_hz, b.seed);
}

}  // namespace silo
