#include "reports/statistics.hpp"

#include "analysis/sample_statistics.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>

namespace silo::reports {

namespace {

SeedMean invalid() { return {}; }

}  // namespace

SeedMean mean_over_seeds(std::span<const double> values, std::span<const std::optional<double>> run_errors) {
    SeedMean mean;
    const analysis::MeanAndError over_seeds = analysis::mean_and_standard_error(values);
    mean.n = static_cast<int>(over_seeds.n);
    if (mean.n == 0) return mean;
    mean.mean = over_seeds.mean;
    if (mean.n >= 2) {
        mean.error = over_seeds.standard_error;
    } else if (!run_errors.empty() && run_errors[0]) {
        mean.error = run_errors[0];
        mean.single_run_error = true;
    }
    return mean;
}

SeedMean ratio(const SeedMean& a, const SeedMean& b) {
    if (!a.valid() || !b.valid() || b.mean == 0.0) return invalid();
    SeedMean mean;
    mean.n = std::min(a.n, b.n);
    mean.mean = a.mean / b.mean;
    mean.single_run_error = a.single_run_error || b.single_run_error;
    if (a.error && b.error) {
        const double ra = a.mean != 0.0 ? *a.error / a.mean : 0.0;
        const double rb = *b.error / b.mean;
        mean.error = a.mean != 0.0 ? std::abs(mean.mean) * std::hypot(ra, rb) : *a.error / std::abs(b.mean);
    }
    return mean;
}

bool has_stationary_flow_rate(const RunData& run) {
    // A flow rate is stored only when its window held min_exits exits; a run that ended in a
    // permanent clog keeps the rate it flowed with before (its window closes at the last exit,
    // analysis/flow_rate.hpp), as the paper removes only the clogged intervals.
    if (!run.result.q_kg_s || !std::isfinite(*run.result.q_kg_s)) return false;
    return run.result.classification.value_or("") != "no_flow";
}

bool flowed_before_clog(const RunData& run) {
    return has_stationary_flow_rate(run) && run.result.classification.value_or("") == "permanent_clog";
}

std::vector<FlowPoint> flow_points(const CampaignData& data) {
    std::map<CampaignPoint, std::vector<const RunData*>> runs;
    for (const RunData& run : data.runs) runs[run.point.over_seeds()].push_back(&run);

    // planned_seeds is a map by CampaignPoint: the points come out in their order.
    std::vector<FlowPoint> points;
    for (const auto& [key, planned] : data.planned_seeds) {
        FlowPoint point;
        point.point = key;
        point.planned = planned;
        std::vector<double> q;
        std::vector<std::optional<double>> q_err;
        if (const auto it = runs.find(key); it != runs.end()) {
            for (const RunData* run : it->second) {
                ++point.finished;
                if (run->result.classification.value_or("") == "continuous") ++point.continuous;
                if (has_stationary_flow_rate(*run)) {
                    point.before_clog += flowed_before_clog(*run);
                    q.push_back(*run->result.q_kg_s);
                    q_err.push_back(run->result.q_err_kg_s);
                } else {
                    ++point.no_flow;
                }
            }
        }
        point.q_kg_s = mean_over_seeds(q, q_err);
        points.push_back(std::move(point));
    }
    return points;
}

std::vector<DropRise> drop_and_rise(const CampaignData& data, const std::vector<FlowPoint>& points) {
    std::vector<DropRise> curves;
    for (std::size_t begin = 0; begin < points.size();) {
        std::size_t end = begin;
        while (end < points.size() && points[end].point.shape == points[begin].point.shape &&
               points[end].point.orifice_mm == points[begin].point.orifice_mm)
            ++end;
        std::vector<const FlowPoint*> curve;
        for (std::size_t i = begin; i < end; ++i)
            if (points[i].q_kg_s.valid()) curve.push_back(&points[i]);
        const FlowPoint& first = points[begin];
        begin = end;
        if (curve.size() < 2 || !same_value(curve.front()->point.rotation_hz, 0.0)) continue;

        DropRise c;
        c.shape = first.point.shape;
        c.orifice_mm = first.point.orifice_mm;
        const ShapeInfo* shape = data.shape(c.shape);
        c.d_over_dstar = shape && shape->d_star_mm > 0 ? c.orifice_mm / shape->d_star_mm : 0.0;
        const FlowPoint* lowest = *std::min_element(curve.begin(), curve.end(), [](auto* a, auto* b) {
            return a->q_kg_s.mean < b->q_kg_s.mean;
        });
        c.f_min = lowest->point.rotation_hz;
        c.f_top = curve.back()->point.rotation_hz;
        c.q0 = curve.front()->q_kg_s;
        c.q_min = lowest->q_kg_s;
        c.q_top = curve.back()->q_kg_s;
        c.drop = ratio(c.q_min, c.q0);
        const bool minimum_located = lowest != curve.back() || curve.size() >= 3;
        if (minimum_located) c.rise = ratio(c.q_top, c.q_min);
        // A ratio of a point to itself is exactly 1: its errors are not independent.
        if (lowest == curve.front()) c.drop.error = 0.0;
        if (minimum_located && lowest == curve.back()) c.rise.error = 0.0;
        curves.push_back(std::move(c));
    }
    return curves;
}

std::vector<RatioAtRelativeOrifice> ratios_at_fixed_relative_orifice(const CampaignData& data,
                                                                     const std::vector<DropRise>& curves) {
    // Per shape, its curves by D/d*.
    std::vector<std::pair<const ShapeInfo*, std::vector<const DropRise*>>> by_shape;
    for (const ShapeInfo& shape : data.shapes) {
        std::vector<const DropRise*> list;
        for (const DropRise& c : curves)
            if (c.shape == shape.label && c.drop.valid() && c.rise.valid()) list.push_back(&c);
        std::sort(list.begin(), list.end(), [](auto* a, auto* b) { return a->d_over_dstar < b->d_over_dstar; });
        if (!list.empty()) by_shape.emplace_back(&shape, std::move(list));
    }
    std::map<int, int> coverage;  // target D/d* -> shapes whose range holds it
    for (const auto& [shape, list] : by_shape)
        for (int n = static_cast<int>(std::ceil(list.front()->d_over_dstar - 1e-9));
             n <= static_cast<int>(std::floor(list.back()->d_over_dstar + 1e-9)); ++n)
            ++coverage[n];

    const auto blend = [](const SeedMean& a, const SeedMean& b, double t) {
        SeedMean mean;
        mean.n = std::min(a.n, b.n);
        mean.mean = (1 - t) * a.mean + t * b.mean;
        if (a.error && b.error) mean.error = std::hypot((1 - t) * *a.error, t * *b.error);
        mean.single_run_error = a.single_run_error || b.single_run_error;
        return mean;
    };
    std::vector<RatioAtRelativeOrifice> out;
    for (const auto& [target, shapes] : coverage) {
        if (shapes < 2) continue;
        for (const auto& [shape, list] : by_shape) {
            const double x = target;
            for (std::size_t i = 0; i < list.size(); ++i) {
                RatioAtRelativeOrifice r{shape->label, shape->aspect_ratio, x, {}, {}, false};
                if (std::abs(list[i]->d_over_dstar - x) < 1e-6 * x) {
                    r.drop = list[i]->drop;
                    r.rise = list[i]->rise;
                } else if (i + 1 < list.size() && list[i]->d_over_dstar < x && x < list[i + 1]->d_over_dstar) {
                    const double t = (x - list[i]->d_over_dstar) / (list[i + 1]->d_over_dstar - list[i]->d_over_dstar);
                    r.drop = blend(list[i]->drop, list[i + 1]->drop, t);
                    r.rise = blend(list[i]->rise, list[i + 1]->rise, t);
                    r.interpolated = true;
                } else {
                    continue;
                }
                out.push_back(std::move(r));
                break;
            }
        }
    }
    return out;
}

std::vector<OrificePoint> orifice_points(const CampaignData& data) {
    std::vector<OrificePoint> out;
    std::map<CampaignPoint, std::map<std::string, std::pair<std::vector<double>, std::vector<std::optional<double>>>>> sums;
    std::vector<CampaignPoint> order;  // of the runs
    for (const RunData& run : data.runs) {
        if (run.orifice.empty()) continue;
        const CampaignPoint key = run.point.over_seeds();
        if (!sums.count(key)) order.push_back(key);
        for (const auto& [quantity, average] : run.orifice) {
            auto& [values, errors] = sums[key][quantity];
            values.push_back(average.value);
            errors.push_back(average.error);
        }
    }
    for (const CampaignPoint& key : order) {
        OrificePoint point;
        point.point = key;
        for (const auto& [quantity, samples] : sums[key])
            point.quantities[quantity] = mean_over_seeds(samples.first, samples.second);
        // The database holds <Tr sigma_k>, <= 0 with sigma_k = -sum m v' v' phi
        // (analysis/orifice_averages.hpp). The paper reads <p_k> as a granular temperature,
        // proportional to the velocity fluctuations squared: the report's <p_k> is its magnitude,
        // -<Tr sigma_k> = <sum m v'.v' phi> >= 0.
        if (auto it = point.quantities.find("p_k"); it != point.quantities.end()) it->second.mean = -it->second.mean;
        out.push_back(std::move(point));
    }
    return out;
}

double aeff_area(const std::vector<double>& z, const std::vector<double>& a) {
    double s = 0;
    for (std::size_t i = 1; i < z.size() && i < a.size(); ++i) s += 0.5 * (std::abs(a[i]) + std::abs(a[i - 1])) * (z[i] - z[i - 1]);
    return s;
}

std::string interval_text(double seconds) {
    char b[48];
    if (seconds < 0.1)
        std::snprintf(b, sizeof b, "%.4g ms", 1e3 * seconds);
    else
        std::snprintf(b, sizeof b, "%.4g s", seconds);
    return b;
}

std::vector<AeffCurve> aeff_curves(const CampaignData& data) {
    struct Bin {
        double weighted = 0.0, weight = 0.0, plain = 0.0;
        int entries = 0;
        std::vector<double> values;                 // one per seed
        std::vector<std::optional<double>> errors;  // its block error
    };
    std::map<CampaignPoint, std::pair<int, std::map<double, Bin>>> sums;
    std::map<CampaignPoint, std::vector<double>> areas;
    std::map<CampaignPoint, std::vector<std::optional<double>>> intervals;
    std::vector<CampaignPoint> order;  // of the runs
    for (const RunData& run : data.runs) {
        if (run.aeff.empty()) continue;
        const CampaignPoint key = run.point.over_seeds();
        if (!sums.count(key)) order.push_back(key);
        auto& [seeds, bins] = sums[key];
        ++seeds;
        std::vector<double> z, a;
        for (const db::AeffPoint& p : run.aeff) z.push_back(p.z_over_d), a.push_back(p.a_eff_over_g);
        areas[key].push_back(aeff_area(z, a));
        intervals[key].push_back(run.aeff_interval_s());
        for (std::size_t k = 0; k < run.aeff.size(); ++k) {
            const db::AeffPoint& p = run.aeff[k];
            Bin& b = bins[normalized_parameter(p.z_over_d)];
            b.values.push_back(p.a_eff_over_g);
            b.errors.push_back(k < run.aeff_error.size() ? run.aeff_error[k] : std::nullopt);
            b.weighted += p.a_eff_over_g * static_cast<double>(p.count);
            b.weight += static_cast<double>(p.count);
            b.plain += p.a_eff_over_g;
            ++b.entries;
        }
    }
    std::vector<AeffCurve> out;
    for (const CampaignPoint& key : order) {
        AeffCurve c;
        c.point = key;
        c.seeds = sums[key].first;
        for (const auto& [z, b] : sums[key].second) {
            c.z_over_d.push_back(z);
            // Weighted by samples; a profile that recorded no counts gets the plain mean.
            c.a_over_g.push_back(b.weight > 0 ? b.weighted / b.weight : b.plain / b.entries);
            c.a_error.push_back(mean_over_seeds(b.values, b.errors));
        }
        c.area = mean_over_seeds(areas[key], {});
        const auto& dts = intervals[key];
        if (std::all_of(dts.begin(), dts.end(),
                        [&](const auto& dt) { return dt && dts.front() && *dt == *dts.front(); }))
            c.interval_s = dts.front();
        out.push_back(std::move(c));
    }
    return out;
}

std::vector<double> distinct_orifices(const std::vector<FlowPoint>& points) {
    std::set<double> values;
    for (const FlowPoint& point : points) values.insert(point.point.orifice_mm);
    return {values.begin(), values.end()};
}

std::vector<double> distinct_frequencies(const std::vector<FlowPoint>& points) {
    std::set<double> values;
    for (const FlowPoint& point : points) values.insert(point.point.rotation_hz);
    return {values.begin(), values.end()};
}

const AeffCurve* resting_profile(const std::vector<AeffCurve>& curves, const std::string& shape, double D) {
    const AeffCurve* rest = nullptr;
    for (const AeffCurve& c : curves)
        if (c.point.shape == shape && c.point.orifice_mm == D && same_value(c.point.rotation_hz, 0.0)) rest = &c;
    return rest;
}

const AeffCurve* rotating_profile(const std::vector<AeffCurve>& curves, const std::string& shape, double D, double target,
                                  bool slowest) {
    const AeffCurve* best = nullptr;
    for (const AeffCurve& c : curves) {
        const CampaignPoint& p = c.point;
        if (p.shape != shape || p.orifice_mm != D || same_value(p.rotation_hz, 0.0)) continue;
        if (same_value(p.rotation_hz, target)) return &c;
        if (!best || (slowest ? p.rotation_hz < best->point.rotation_hz : p.rotation_hz > best->point.rotation_hz)) best = &c;
    }
    return best;
}

}  // namespace silo::reports
