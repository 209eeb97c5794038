#include "reports/figures.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>

#include "reports/text_escape.hpp"

namespace silo::reports {

namespace {

constexpr const char* kFLabel = "{/:Italic f} (Hz)";

// ---- Fig. 2 ------------------------------------------------------------------------------------

// One colour per D across all panels, so that one key serves the figure; the orifices drawn.
struct OrificeColours {
    std::map<double, int> style_of_d;
    std::set<double> drawn_d;
};

OrificeColours orifice_colours(const CampaignSummary& summary) {
    OrificeColours colours;
    for (double D : summary.orifices) colours.style_of_d[D] = line_style(colours.style_of_d.size());
    for (const FlowPoint& point : summary.points)
        if (point.q_kg_s.valid()) colours.drawn_d.insert(point.point.orifice_mm);
    return colours;
}

// The shape's simulated Q(f), a curve per D; adds the orifices drawn to in_panel.
std::vector<std::string> simulated_q_of_f(const CampaignSummary& summary, const ShapeInfo& shape,
                                          OrificeColours& colours, bool key_drawn, DataBlocks& data, Extent& y_extent,
                                          std::set<double>& in_panel) {
    std::vector<std::string> clauses;
    for (double D : summary.orifices) {
        std::vector<const FlowPoint*> curve;
        for (const FlowPoint& point : summary.points)
            if (point.point.shape == shape.label && point.point.orifice_mm == D && point.q_kg_s.valid())
                curve.push_back(&point);
        if (curve.empty()) continue;
        in_panel.insert(D);
        const int block = data.begin(shape.label + ", D = " + number_text(D) + " mm: f (Hz), Q (g/s), error (g/s)");
        for (const FlowPoint* point : curve) {
            data.row({point->point.rotation_hz, 1e3 * point->q_kg_s.mean, error_or_zero(point->q_kg_s, 1e3)});
            y_extent.add(1e3 * point->q_kg_s.mean, error_or_zero(point->q_kg_s, 1e3));
        }
        clauses.push_back(index_clause(block, "1:2:3",
                                       "with yerrorlines ls " + std::to_string(colours.style_of_d[D]) + " " +
                                           (key_drawn ? "notitle" : title_of("D = " + number_text(D) + " mm"))));
    }
    return clauses;
}

// The shape's measured Q(f), a set of points per D in the colour of the simulated D nearest it.
void add_measured_q_of_f(const CampaignSummary& summary, const ShapeInfo& shape, const OrificeColours& colours,
                         DataBlocks& data, Extent& y_extent, std::vector<std::string>& clauses) {
    bool first_experiment = true;
    std::map<double, std::vector<const ExperimentPoint*>> measured;
    for (const ExperimentPoint* e : experiment_of_shape(summary, shape.label))
        measured[e->point.orifice_mm].push_back(e);
    for (const auto& [D, list] : measured) {
        const int block = data.begin(shape.label + ", experiment, D = " + number_text(D) + " mm: f, Q, error");
        for (const ExperimentPoint* e : list) {
            data.row({e->point.rotation_hz, e->q_g_s, e->error_g_s.value_or(0.0)});
            y_extent.add(e->q_g_s, e->error_g_s.value_or(0.0));
        }
        int style = 7;
        for (const auto& [d_sim, st] : colours.style_of_d)
            if (std::abs(d_sim - D) <= 0.5) style = st;
        clauses.push_back(index_clause(block, "1:2:3",
                                       "with yerrorbars ls " + std::to_string(style) + " pt 6 ps 0.6 " +
                                           (first_experiment ? title_of("experiment") : "notitle")));
        first_experiment = false;
    }
}

// Panel k of Fig. 2 (shape k), appended to body; true when it drew (and so its key, if due).
bool q_of_f_panel(const CampaignSummary& summary, int k, OrificeColours& colours, const PanelGrid& grid,
                  const std::string& key, bool key_drawn, DataBlocks& data, std::string& body) {
    const int panels = static_cast<int>(summary.data.shapes.size());
    const ShapeInfo& shape = summary.data.shapes[k];
    Extent y;
    std::set<double> in_panel;
    std::vector<std::string> clauses = simulated_q_of_f(summary, shape, colours, key_drawn, data, y, in_panel);
    if (clauses.empty()) {
        body += panel_reset() + panel_label(k, shape_notation(summary, shape)) + plot_or_empty({}, "no finished runs");
        return false;
    }
    add_measured_q_of_f(summary, shape, colours, data, y, clauses);
    if (!key_drawn)  // entries for orifices this panel lacks, so the one key lists them all
        for (double D : colours.drawn_d)
            if (!in_panel.count(D))
                clauses.push_back("keyentry with yerrorlines ls " + std::to_string(colours.style_of_d[D]) + " " +
                                  title_of("D = " + number_text(D) + " mm"));
    body += panel_reset() + panel_label(k, shape_notation(summary, shape)) +
            grid.outer_labels(k, panels, kFLabel, kFlowRateAxisLabel);
    body += frequency_axis(summary.frequencies) + linear_axis('y', y, 0.06, 0.08);
    body += key_drawn ? "unset key\n" : key;
    body += plot_or_empty(clauses, "no finished runs");
    return true;
}

std::string q_of_f_caption(const CampaignSummary& summary, const std::set<double>& drawn_d) {
    std::vector<SeedMean> drawn;
    for (const FlowPoint& point : summary.points) drawn.push_back(point.q_kg_s);
    std::string orifices;
    for (double D : drawn_d) orifices += (orifices.empty() ? "" : ", ") + number_text(D);
    std::string caption =
        "Q (mean over seeds) against the bottom's rotation frequency f; one panel per shape (L/d), "
        "one colour per orifice diameter D (";
    caption += orifices + " mm; key above). Error bars: " + error_kind_text(drawn) +
               ". Each panel has its own Q range (a tick step of a few g/s is not a large change)." +
               run_setup_text(summary);
    if (!summary.experiment.empty()) caption += " Open symbols: experiment (--experiment).";
    return caption;
}

// ---- Fig. 3 ------------------------------------------------------------------------------------

// Fixed D/d*: the interpolated ratios; fixed D: orifices that two or more shapes share (a single
// shape: its own orifices).
struct DropRiseGroups {
    std::map<double, std::vector<const RatioAtRelativeOrifice*>> by_relative;
    std::map<double, std::vector<const DropRise*>> by_orifice;
};

DropRiseGroups drop_rise_groups(const CampaignSummary& summary) {
    DropRiseGroups groups;
    for (const RatioAtRelativeOrifice& r : summary.relative) groups.by_relative[r.d_over_dstar].push_back(&r);
    for (const DropRise& c : summary.curves) groups.by_orifice[c.orifice_mm].push_back(&c);
    for (auto it = groups.by_orifice.begin(); it != groups.by_orifice.end();)
        it = it->second.size() < 2 ? groups.by_orifice.erase(it) : std::next(it);
    if (groups.by_relative.empty() && groups.by_orifice.empty())
        for (const DropRise& c : summary.curves) groups.by_orifice[c.orifice_mm].push_back(&c);
    return groups;
}

// A series of Fig. 3: its data block, key title, line (dashed at fixed D) and number of L/d with a
// drop and with a rise (a curve whose minimum is not located has none: NaN, not drawn).
struct DropRiseSeries {
    int block;
    std::string title;
    bool dashed;
    int style;
    std::size_t points, rise_points;
};

// The series' data blocks, in data; x, drop and rise take the extents of what they hold.
std::vector<DropRiseSeries> drop_rise_series(const CampaignSummary& summary, const DropRiseGroups& groups,
                                             DataBlocks& data, Extent& x, Extent& drop, Extent& rise) {
    std::vector<DropRiseSeries> series;
    int style = 0;
    std::size_t rises = 0;
    const auto add_row = [&](double aspect, const SeedMean& drop_mean, const SeedMean& rise_mean) {
        const double rise_value = rise_mean.valid() ? rise_mean.mean : NAN,
                     rise_error = rise_mean.valid() ? error_or_zero(rise_mean, 1) : NAN;
        data.row({aspect, drop_mean.mean, error_or_zero(drop_mean, 1), rise_value, rise_error});
        x.add(aspect);
        drop.add(drop_mean.mean, error_or_zero(drop_mean, 1));
        if (rise_mean.valid()) rise.add(rise_value, rise_error), ++rises;
    };
    for (const auto& [ratio, list] : groups.by_relative) {
        const int block = data.begin("fixed D/d* = " + number_text(ratio) + ": L/d, Qmin/Q0, error, Qtop/Qmin, error");
        rises = 0;
        for (const RatioAtRelativeOrifice* r : list) add_row(r->aspect_ratio, r->drop, r->rise);
        series.push_back({block, "D/d* = " + number_text(ratio), false, line_style(style++), list.size(), rises});
    }
    for (const auto& [D, list] : groups.by_orifice) {
        const int block = data.begin("fixed D = " + number_text(D) + " mm: L/d, Qmin/Q0, error, Qtop/Qmin, error");
        rises = 0;
        for (const DropRise* c : list) {
            const ShapeInfo* shape = summary.data.shape(c->shape);
            add_row(shape ? shape->aspect_ratio : 0.0, c->drop, c->rise);
        }
        series.push_back({block, "D = " + number_text(D) + " mm", true, line_style(style++), list.size(), rises});
    }
    return series;
}

// The plot command of panel 0 (drop) or 1 (rise); few_points is set when a series is drawn
// without a line.
std::string drop_rise_plot(const std::vector<DropRiseSeries>& series, int panel, bool& few_points) {
    std::vector<std::string> clauses;
    for (const DropRiseSeries& ser : series) {
        const std::string columns = panel == 0 ? "1:2:3" : "1:4:5", ls = std::to_string(ser.style);
        // Solid error bars always; a line (dashed at fixed D) only through three or more
        // points: two points joined would suggest a trend that two points cannot show.
        if ((panel == 0 ? ser.points : ser.rise_points) >= 3)
            clauses.push_back(index_clause(ser.block, panel == 0 ? "1:2" : "1:4",
                                           "with lines ls " + ls + (ser.dashed ? " dt 2" : "") + " notitle"));
        else
            few_points = true;
        clauses.push_back(index_clause(
            ser.block, columns, "with yerrorbars ls " + ls + " " + (panel == 0 ? title_of(ser.title) : "notitle")));
    }
    return plot_or_empty(clauses, "no data");
}

std::string drop_rise_caption(const CampaignSummary& summary, double f_top, bool fixed_relative, bool few_points) {
    std::vector<SeedMean> ratios;
    for (const DropRise& c : summary.curves) {
        ratios.push_back(c.drop);
        if (c.rise.valid()) ratios.push_back(c.rise);
    }
    std::string caption =
        "(a) Q_min / Q(f = 0) and (b) Q(f_top) / Q_min against L/d; Q_min is the smallest mean Q "
        "over f, f_top = ";
    caption += number_text(f_top) +
               " Hz. Lines: fixed D/d* (linearly interpolated in D/d* between the campaign's "
               "orifices); dashed: fixed D. Error bars: propagated from Q's errors; ";
    caption += error_kind_text(ratios) + ".";
    if (!fixed_relative)
        caption += " No fixed-D/d* series: it needs, for two shapes, orifices on both sides of a whole D/d*.";
    if (few_points) caption += " A series of fewer than three L/d is drawn as points without a line.";
    const bool rise_unmeasured = std::any_of(summary.curves.begin(), summary.curves.end(),
                                             [](const DropRise& c) { return c.drop.valid() && !c.rise.valid(); });
    if (rise_unmeasured)
        caption += " (b) leaves out the curves whose one rotating point is their lowest: their minimum, and so the "
                   "rise after it, is not located.";
    return caption;
}

}  // namespace

// ------------------------------------------------------------------------------------------------

void add_flow_rate_vs_frequency(const CampaignSummary& summary, FigurePlan& plan) {
    const std::string name = "fig02_q_vs_f", title = "Flow rate against rotation frequency (paper Fig. 2)";
    if (summary.data.shapes.empty()) return plan.skip(name, title, "the campaign has no discharge tasks");
    const bool any = std::any_of(summary.points.begin(), summary.points.end(),
                                 [](const FlowPoint& point) { return point.q_kg_s.valid(); });
    if (!any) return plan.skip(name, title, "no finished discharge with a stationary flow rate yet");

    OrificeColours colours = orifice_colours(summary);
    DataBlocks data;
    const int panels = static_cast<int>(summary.data.shapes.size()), columns = panel_grid_columns(panels),
              rows = panel_grid_rows(panels);
    PanelMargins margins;
    const std::string key = key_above(static_cast<int>(colours.drawn_d.size()) + (summary.experiment.empty() ? 0 : 1),
                                      kSingleColumnCm, margins.top_cm);
    const double height = grid_height(rows, 3.4, margins);
    const PanelGrid grid{rows, columns, kSingleColumnCm, height, margins};
    std::string body = grid.layout();
    bool key_drawn = false;
    for (int k = 0; k < panels; ++k)
        if (q_of_f_panel(summary, k, colours, grid, key, key_drawn, data, body)) key_drawn = true;
    body += "unset multiplot\n";
    plan.add({name, title, q_of_f_caption(summary, colours.drawn_d), kSingleColumnCm, height, data.str(), body});
}

// ------------------------------------------------------------------------------------------------

void add_drop_and_rise(const CampaignSummary& summary, FigurePlan& plan) {
    const std::string name = "fig03_drop_rise", title = "Drop and rise of Q(f) against L/d (paper Fig. 3)";
    if (summary.curves.empty())
        return plan.skip(name, title, "no (shape, D) has Q at f = 0 and at another frequency yet");

    DataBlocks data;
    const DropRiseGroups groups = drop_rise_groups(summary);
    Extent x, drop, rise;
    const std::vector<DropRiseSeries> series = drop_rise_series(summary, groups, data, x, drop, rise);
    double f_top = 0;
    for (const DropRise& c : summary.curves) f_top = std::max(f_top, c.f_top);

    PanelMargins margins{1.75, 0.3, 1.1, 0.45, 1.2, 0.85};
    const std::string key = key_above(static_cast<int>(series.size()), kSingleColumnCm, margins.top_cm);
    const double height = grid_height(2, 3.2, margins);
    const PanelGrid grid{2, 1, kSingleColumnCm, height, margins};
    std::string body = grid.layout();
    bool few_points = false;
    for (int panel = 0; panel < 2; ++panel) {
        const std::string plot = drop_rise_plot(series, panel, few_points);
        body += panel_reset() + panel_label(panel, panel == 0 ? "drop" : "rise");
        if (panel == 1) body += grid.xlabel("{/:Italic L}/{/:Italic d}");
        body += grid.ylabel(panel == 0 ? "{/:Italic Q}_{min} / {/:Italic Q}_0"
                                       : "{/:Italic Q}_{" + number_text(f_top) + " Hz} / {/:Italic Q}_{min}");
        body += linear_axis('x', x, 0.08, 0.08, 4) + linear_axis('y', panel == 0 ? drop : rise, 0.1, 0.1, 4);
        body += panel == 0 ? key : "unset key\n";
        body += plot;
    }
    body += "unset multiplot\n";
    const std::string caption = drop_rise_caption(summary, f_top, !groups.by_relative.empty(), few_points);
    plan.add({name, title, caption, kSingleColumnCm, height, data.str(), body});
}

}  // namespace silo::reports
