#include "reports/summary.hpp"

#include <algorithm>
#include <cmath>

namespace silo::reports {

namespace {

// Q(D) of one shape at one f: D in mm, Q in g/s with the seed errors (if every point has one).
DataSeries q_of_d(const std::vector<FlowPoint>& points, const std::string& shape, double f) {
    DataSeries series;
    bool all_errors = true;
    for (const FlowPoint& point : points) {
        if (point.point.shape != shape || !same_value(point.point.rotation_hz, f) || !point.q_kg_s.valid() ||
            !(point.q_kg_s.mean > 0))
            continue;
        series.x.push_back(point.point.orifice_mm);
        series.y.push_back(1e3 * point.q_kg_s.mean);
        all_errors = all_errors && point.q_kg_s.error && *point.q_kg_s.error > 0;
        series.sigma.push_back(point.q_kg_s.error ? 1e3 * *point.q_kg_s.error : 0.0);
    }
    if (!all_errors) series.sigma.clear();
    return series;
}

DataSeries slice(const DataSeries& series, std::size_t begin, std::size_t end) {
    DataSeries out;
    out.x.assign(series.x.begin() + begin, series.x.begin() + end);
    out.y.assign(series.y.begin() + begin, series.y.begin() + end);
    if (!series.sigma.empty()) out.sigma.assign(series.sigma.begin() + begin, series.sigma.begin() + end);
    return out;
}

DataSeries to_si(const DataSeries& series) {
    DataSeries out = series;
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
    for (const FlowPoint& point : points)
        if (point.point.is_at(shape, D, f)) return &point;
    return nullptr;
}

const ShapeFits* CampaignSummary::fit(const std::string& shape, double f) const {
    for (const ShapeFits& s : fits)
        if (s.shape == shape && same_value(s.rotation_hz, f)) return &s;
    return nullptr;
}

CampaignSummary summarize(CampaignData data, std::vector<ExperimentPoint> experiment, const SummaryOptions& options) {
    CampaignSummary summary;
    summary.data = std::move(data);
    summary.options = options;
    summary.experiment = std::move(experiment);
    summary.points = flow_points(summary.data);
    summary.orifices = distinct_orifices(summary.points);
    summary.frequencies = distinct_frequencies(summary.points);
    summary.curves = drop_and_rise(summary.data, summary.points);
    summary.relative = ratios_at_fixed_relative_orifice(summary.data, summary.curves);
    summary.orifice = orifice_points(summary.data);
    summary.aeff = aeff_curves(summary.data);

    for (const ShapeInfo& shape : summary.data.shapes) {
        for (double f : summary.frequencies) {
            const DataSeries series = q_of_d(summary.points, shape.label, f);  // sorted by D already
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
            summary.fits.push_back(std::move(fits));
        }
    }
    return summary;
}

}  // namespace silo::reports
