#include "reports/summary.hpp"

#include <algorithm>
#include <cmath>

namespace silo::reports {

namespace {

// Q(D) of one shape at one f: D in mm, Q in g/s with the seed errors (if every point has one).
DataSeries q_of_d(const std::vector<FlowPoint>& points, const std::string& shape, double f) {
    DataSeries s;
    bool all_errors = true;
    for (const FlowPoint& p : points) {
        if (p.point.shape != shape || !same_value(p.point.rotation_hz, f) || !p.q_kg_s.valid() || !(p.q_kg_s.mean > 0)) continue;
        s.x.push_back(p.point.orifice_mm);
        s.y.push_back(1e3 * p.q_kg_s.mean);
        all_errors = all_errors && p.q_kg_s.error && *p.q_kg_s.error > 0;
        s.sigma.push_back(p.q_kg_s.error ? 1e3 * *p.q_kg_s.error : 0.0);
    }
    if (!all_errors) s.sigma.clear();
    return s;
}

DataSeries slice(const DataSeries& s, std::size_t begin, std::size_t end) {
    DataSeries out;
    out.x.assign(s.x.begin() + begin, s.x.begin() + end);
    out.y.assign(s.y.begin() + begin, s.y.begin() + end);
    if (!s.sigma.empty()) out.sigma.assign(s.sigma.begin() + begin, s.sigma.begin() + end);
    return out;
}

DataSeries to_si(const DataSeries& s) {
    DataSeries out = s;
    for (double& x : out.x) x *= 1e-3;
    for (double& y : out.y) y *= 1e-3;
    for (double& e : out.sigma) e *= 1e-3;
    return out;
}

FitResult not_applicable(const std::string& model, const std::string& why) {
    FitResult r;
    r.model = model;
    r.message = why;
    return r;
}

}  // namespace

std::pair<std::size_t, std::size_t> small_large_split(std::size_t n) {
    const std::size_t half = std::max<std::size_t>(3, (n + 1) / 2);
    if (n < 3) return {0, n};
    return {std::min(half, n), n - std::min(half, n)};
}

const FlowPoint* CampaignSummary::point(const std::string& shape, double D, double f) const {
    for (const FlowPoint& p : points)
        if (p.point.is_at(shape, D, f)) return &p;
    return nullptr;
}

const ShapeFits* CampaignSummary::fit(const std::string& shape, double f) const {
    for (const ShapeFits& s : fits)
        if (s.shape == shape && same_value(s.rotation_hz, f)) return &s;
    return nullptr;
}

CampaignSummary summarize(CampaignData data, std::vector<ExperimentPoint> experiment, const SummaryOptions& options) {
    CampaignSummary s;
    s.data = std::move(data);
    s.options = options;
    s.experiment = std::move(experiment);
    s.points = flow_points(s.data);
    s.orifices = distinct_orifices(s.points);
    s.frequencies = distinct_frequencies(s.points);
    s.curves = drop_and_rise(s.data, s.points);
    s.relative = ratios_at_fixed_relative_orifice(s.data, s.curves);
    s.orifice = orifice_points(s.data);
    s.aeff = aeff_curves(s.data);

    for (const ShapeInfo& shape : s.data.shapes) {
        for (double f : s.frequencies) {
            const DataSeries series = q_of_d(s.points, shape.label, f);  // sorted by D already
            if (series.x.empty()) continue;
            ShapeFits fits;
            fits.shape = shape.label;
            fits.rotation_hz = f;
            fits.points = static_cast<int>(series.x.size());
            const auto [small, large_begin] = small_large_split(series.x.size());
            if (small >= 3) {
                fits.power_small = fit_power_law(slice(series, 0, small));
                fits.power_large = fit_power_law(slice(series, large_begin, series.x.size()));
            } else {
                fits.power_small = fits.power_large = fit_power_law(series);  // says: too few points
            }
            fits.exponential = shape.is_sphere ? not_applicable("exponential", "rods only")
                               : small >= 3    ? fit_exponential(slice(series, 0, small))
                                               : fit_exponential(series);
            const double rho_b = options.bulk_packing_fraction * shape.density;
            fits.beverloo = shape.is_sphere ? fit_beverloo(to_si(series), 1e-3 * shape.d_mm, rho_b, options.gravity)
                                            : not_applicable("Beverloo", "spheres only");
            fits.janda = fit_janda(series, shape.d_star_mm);
            s.fits.push_back(std::move(fits));
        }
    }
    return s;
}

}  // namespace silo::reports
