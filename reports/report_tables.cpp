#include "reports/report_tables.hpp"

#include "reports/nematic_baseline.hpp"

#include <cmath>
#include <cstdint>
#include <map>
#include <set>

namespace silo::reports {

namespace {

Cell maybe(const std::optional<double>& v, double scale = 1.0) {
    return v && std::isfinite(*v) ? Cell(scale * *v) : Cell();
}

Cell mean_cell(const SeedMean& mean, double scale = 1.0) { return mean.valid() ? Cell(scale * mean.mean) : Cell(); }
Cell error_cell(const SeedMean& mean, double scale = 1.0) { return mean.valid() ? maybe(mean.error, scale) : Cell(); }

Cell parameter_value(const FitResult& fit, std::size_t i) {
    return fit.ok && i < fit.parameters.size() ? Cell(fit.parameters[i].value) : Cell();
}
Cell parameter_error(const FitResult& fit, std::size_t i) {
    return fit.ok && i < fit.parameters.size() && std::isfinite(fit.parameters[i].error) ? Cell(fit.parameters[i].error)
                                                                                         : Cell();
}
std::string fit_status(const FitResult& fit) {
    if (!fit.ok) return fit.message.empty() ? "failed" : fit.message;
    return fit.message.empty() ? "ok" : "ok; " + fit.message;
}

double d_star(const CampaignSummary& summary, const std::string& shape) {
    const ShapeInfo* info = summary.data.shape(shape);
    return info ? info->d_star_mm : NAN;
}
double aspect(const CampaignSummary& summary, const std::string& shape) {
    const ShapeInfo* info = summary.data.shape(shape);
    return info ? info->aspect_ratio : NAN;
}

}  // namespace

Table progress_table(const CampaignSummary& summary) {
    Table table{"progress", "Campaign progress: tasks by state", "", {}, {}};
    table.columns = {{"kind", "kind", "", -1},      {"shape", "shape", "", -1}, {"pending", "pending", "", 0},
                     {"running", "running", "", 0}, {"done", "done", "", 0},    {"failed", "failed", "", 0},
                     {"total", "total", "", 0}};
    const auto row = [&](const std::string& kind, const std::string& shape, const db::StateCounts& counts) {
        table.add_row({kind, shape, static_cast<double>(counts.pending), static_cast<double>(counts.running),
                       static_cast<double>(counts.done), static_cast<double>(counts.failed),
                       static_cast<double>(counts.total())});
    };
    row("fill", "(all)", summary.data.fills);
    for (const ShapeInfo& shape : summary.data.shapes)
        if (const auto it = summary.data.discharges_by_shape.find(shape.label);
            it != summary.data.discharges_by_shape.end())
            row("discharge", shape.label, it->second);
    row("discharge", "(all)", summary.data.discharges);
    return table;
}

Table flow_rate_table(const CampaignSummary& summary) {
    Table table{
        "flow_rates",
        "Flow rate Q for every (shape, D, f)",
        "Q: mean over the finished seeds with a stationary flow rate; error: standard error over seeds (a single "
        "seed: that run's own error, marked in 'error_kind'). before_clog: of the seeds used, those that ended in a "
        "permanent clog; their Q is the rate before it (window closed at the last exit, with enough exits). "
        "no_flow: finished seeds without a flow rate (too few exits).",
        {},
        {}};
    table.columns = {{"shape", "shape", "", -1},
                     {"L_over_d", "L/d", "$L/d$", 2},
                     {"D_mm", "D (mm)", "$D$ (mm)", 1},
                     {"D_over_dstar", "D/d*", "$D/d^*$", 2},
                     {"f_hz", "f (Hz)", "$f$ (Hz)", 2},
                     {"seeds_used", "seeds", "seeds", 0},
                     {"seeds_done", "done", "done", 0},
                     {"seeds_planned", "planned", "planned", 0},
                     {"before_clog", "before clog", "before clog", 0},
                     {"no_flow", "no flow", "no flow", 0},
                     {"Q_g_s", "Q (g/s)", "$Q$ (g/s)", 2},
                     {"Q_err_g_s", "error (g/s)", "$\\sigma_Q$ (g/s)", 2},
                     {"error_kind", "error kind", "", -1}};
    for (const FlowPoint& point : summary.points) {
        std::string kind = !point.q_kg_s.valid()           ? ""
                           : point.q_kg_s.single_run_error ? "single run"
                           : point.q_kg_s.error            ? "over seeds"
                                                           : "none";
        table.add_row({point.point.shape, aspect(summary, point.point.shape), point.point.orifice_mm,
                       point.point.orifice_mm / d_star(summary, point.point.shape), point.point.rotation_hz,
                       point.q_kg_s.n, point.finished, point.planned, point.before_clog, point.no_flow,
                       mean_cell(point.q_kg_s, 1e3), error_cell(point.q_kg_s, 1e3), kind});
    }
    return table;
}

Table drop_rise_table(const CampaignSummary& summary) {
    Table table{"drop_rise",
                "Drop and rise of Q(f) at fixed D (paper Fig. 3, dashed)",
                "Q_min: the smallest mean Q over f (f = 0 included); f_top: the fastest rotation of the curve. Errors "
                "propagated from the seed errors.",
                {},
                {}};
    table.columns = {{"shape", "shape", "", -1},
                     {"L_over_d", "L/d", "$L/d$", 2},
                     {"D_mm", "D (mm)", "$D$ (mm)", 1},
                     {"D_over_dstar", "D/d*", "$D/d^*$", 2},
                     {"f_min_hz", "f_min (Hz)", "$f_\\mathrm{min}$ (Hz)", 2},
                     {"drop", "Q_min/Q(0)", "$Q_\\mathrm{min}/Q_0$", 3},
                     {"drop_err", "error", "$\\sigma$", 3},
                     {"f_top_hz", "f_top (Hz)", "$f_\\mathrm{top}$ (Hz)", 2},
                     {"rise", "Q(f_top)/Q_min", "$Q(f_\\mathrm{top})/Q_\\mathrm{min}$", 3},
                     {"rise_err", "error", "$\\sigma$", 3}};
    for (const DropRise& c : summary.curves)
        table.add_row({c.shape, aspect(summary, c.shape), c.orifice_mm, c.d_over_dstar, c.f_min, mean_cell(c.drop),
                       error_cell(c.drop), c.f_top, mean_cell(c.rise), error_cell(c.rise)});
    return table;
}

Table drop_rise_relative_table(const CampaignSummary& summary) {
    Table table{
        "drop_rise_relative",
        "Drop and rise of Q(f) at fixed D/d* (paper Fig. 3, lines)",
        "At whole numbers of D/d* inside the range of at least two shapes; linearly interpolated in D/d* between "
        "the two neighbouring orifices where the campaign has no orifice at exactly that D/d*.",
        {},
        {}};
    table.columns = {{"shape", "shape", "", -1},
                     {"L_over_d", "L/d", "$L/d$", 2},
                     {"D_over_dstar", "D/d*", "$D/d^*$", 1},
                     {"drop", "Q_min/Q(0)", "$Q_\\mathrm{min}/Q_0$", 3},
                     {"drop_err", "error", "$\\sigma$", 3},
                     {"rise", "Q(f_top)/Q_min", "$Q(f_\\mathrm{top})/Q_\\mathrm{min}$", 3},
                     {"rise_err", "error", "$\\sigma$", 3},
                     {"interpolated", "interpolated", "", -1}};
    for (const RatioAtRelativeOrifice& r : summary.relative)
        table.add_row({r.shape, r.aspect_ratio, r.d_over_dstar, mean_cell(r.drop), error_cell(r.drop),
                       mean_cell(r.rise), error_cell(r.rise), r.interpolated ? "yes" : "no"});
    return table;
}

Table power_law_table(const CampaignSummary& summary) {
    Table table{
        "fit_power_law",
        "Power-law fits Q = A D^n at small and large D",
        "Weighted by the seed errors (unweighted if a point has none); errors from (J^T J)^-1 s^2. Small D: the "
        "ceil(N/2) smallest orifices (at least 3), large D: the ceil(N/2) largest. D in mm, Q in g/s.",
        {},
        {}};
    table.columns = {{"shape", "shape", "", -1},
                     {"f_hz", "f (Hz)", "$f$ (Hz)", 2},
                     {"range", "range", "", -1},
                     {"points", "points", "", 0},
                     {"D_min_mm", "D from", "$D_\\mathrm{min}$", 1},
                     {"D_max_mm", "D to", "$D_\\mathrm{max}$", 1},
                     {"n", "n", "$n$", 3},
                     {"n_err", "error", "$\\sigma_n$", 3},
                     {"A", "A", "$A$", -1},
                     {"A_err", "error", "$\\sigma_A$", -1},
                     {"chi2_red", "chi2/dof", "$\\chi^2_\\nu$", 2},
                     {"status", "status", "", -1}};
    for (const ShapeFits& f : summary.fits)
        for (int large = 0; large < 2; ++large) {
            const FitResult& r = large ? f.power_large : f.power_small;
            table.add_row({f.shape, f.rotation_hz, large ? "large D" : "small D", r.points, r.x_min, r.x_max,
                           parameter_value(r, 1), parameter_error(r, 1), parameter_value(r, 0), parameter_error(r, 0),
                           r.ok ? Cell(r.chi2_reduced) : Cell(), fit_status(r)});
        }
    return table;
}

Table exponential_table(const CampaignSummary& summary) {
    Table table{"fit_exponential",
                "Exponential fits Q = A exp(kappa D) of rods at small D",
                "Over the ceil(N/2) smallest orifices (at least 3); paper: kappa_sim = 0.084 /mm, experiment 0.13 /mm.",
                {},
                {}};
    table.columns = {{"shape", "shape", "", -1},
                     {"f_hz", "f (Hz)", "$f$ (Hz)", 2},
                     {"points", "points", "", 0},
                     {"D_min_mm", "D from", "$D_\\mathrm{min}$", 1},
                     {"D_max_mm", "D to", "$D_\\mathrm{max}$", 1},
                     {"kappa_per_mm", "kappa (1/mm)", "$\\kappa$ (mm$^{-1}$)", 4},
                     {"kappa_err", "error", "$\\sigma_\\kappa$", 4},
                     {"A_g_s", "A (g/s)", "$A$ (g/s)", -1},
                     {"chi2_red", "chi2/dof", "$\\chi^2_\\nu$", 2},
                     {"status", "status", "", -1}};
    for (const ShapeFits& f : summary.fits) {
        const ShapeInfo* shape = summary.data.shape(f.shape);
        if (shape && shape->is_sphere) continue;
        const FitResult& r = f.exponential;
        table.add_row({f.shape, f.rotation_hz, r.points, r.x_min, r.x_max, parameter_value(r, 1), parameter_error(r, 1),
                       parameter_value(r, 0), r.ok ? Cell(r.chi2_reduced) : Cell(), fit_status(r)});
    }
    return table;
}

Table beverloo_table(const CampaignSummary& summary) {
    Table table{
        "fit_beverloo",
        "Beverloo fits Q = C rho_b sqrt(g) (D - k d)^(5/2) of spheres",
        "rho_b = " + std::to_string(summary.options.bulk_packing_fraction).substr(0, 4) +
            " rho_p (assumed bulk packing fraction: only C depends on it); d: the sphere diameter; all orifices.",
        {},
        {}};
    table.columns = {{"shape", "shape", "", -1},
                     {"f_hz", "f (Hz)", "$f$ (Hz)", 2},
                     {"points", "points", "", 0},
                     {"C", "C", "$C$", 3},
                     {"C_err", "error", "$\\sigma_C$", 3},
                     {"k", "k", "$k$", 2},
                     {"k_err", "error", "$\\sigma_k$", 2},
                     {"rms_rel", "rms residual", "rms", 3},
                     {"chi2_red", "chi2/dof", "$\\chi^2_\\nu$", 2},
                     {"status", "status", "", -1}};
    for (const ShapeFits& f : summary.fits) {
        const ShapeInfo* shape = summary.data.shape(f.shape);
        if (!shape || !shape->is_sphere) continue;
        const FitResult& r = f.beverloo;
        table.add_row({f.shape, f.rotation_hz, r.points, parameter_value(r, 0), parameter_error(r, 0),
                       parameter_value(r, 1), parameter_error(r, 1), r.ok ? Cell(r.rms_relative_residual) : Cell(),
                       r.ok ? Cell(r.chi2_reduced) : Cell(), fit_status(r)});
    }
    return table;
}

Table janda_table(const CampaignSummary& summary) {
    Table table{
        "fit_janda",
        "Janda fits Q = C' (1 - alpha_1 exp(-D / (alpha_2 d*))) D^(5/2)",
        "D in mm, Q in g/s, alpha_2 in equivalent diameters d*; every shape with at least 4 orifices. 'does not "
        "apply' where the fitted alpha_1 is outside (0, 1] or alpha_2 <= 0 (Janda et al. found about 1/2 and 6).",
        {},
        {}};
    table.columns = {{"shape", "shape", "", -1},
                     {"f_hz", "f (Hz)", "$f$ (Hz)", 2},
                     {"points", "points", "", 0},
                     {"C_prime", "C'", "$C'$", -1},
                     {"C_prime_err", "error", "$\\sigma_{C'}$", -1},
                     {"alpha_1", "alpha_1", "$\\alpha_1$", 3},
                     {"alpha_1_err", "error", "$\\sigma_{\\alpha_1}$", 3},
                     {"alpha_2", "alpha_2", "$\\alpha_2$", 2},
                     {"alpha_2_err", "error", "$\\sigma_{\\alpha_2}$", 2},
                     {"chi2_red", "chi2/dof", "$\\chi^2_\\nu$", 2},
                     {"status", "status", "", -1}};
    for (const ShapeFits& f : summary.fits) {
        const FitResult& r = f.janda;
        // The failed fit still shows its parameters when the solver converged (to show why).
        const bool has = !r.parameters.empty();
        const auto v = [&](std::size_t i) { return has ? Cell(r.parameters[i].value) : Cell(); };
        const auto e = [&](std::size_t i) { return has && std::isfinite(r.parameters[i].error) ? Cell(r.parameters[i].error) : Cell(); };
        table.add_row({f.shape, f.rotation_hz, r.points, v(0), e(0), v(1), e(1), v(2), e(2),
                       has ? Cell(r.chi2_reduced) : Cell(), fit_status(r)});
    }
    return table;
}

Table orifice_table(const CampaignSummary& summary) {
    static const char* quantities[] = {"phi", "v_z", "p_k", "O_rr", "O_tt", "O_zz", "S"};
    Table table{
        "orifice_averages",
        "Orifice averages per (shape, D, f)",
        "phi-weighted means over the cylinder of diameter D and height 1 cm on the orifice, time-averaged over the "
        "stationary window; mean over seeds, errors: standard error over seeds, or with one seed that run's block "
        "error "
        "over the window (in-run analysis; empty where the run's averages carry none, as from snapshots). v_z in m/s "
        "(negative: down), p_k in Pa. S_random: what S reads for randomly oriented "
        "grains at this <phi> in the region (S's floor, docs/reports.md); spheres read about it.",
        {},
        {}};
    table.columns = {{"shape", "shape", "", -1},
                     {"D_mm", "D (mm)", "$D$ (mm)", 1},
                     {"f_hz", "f (Hz)", "$f$ (Hz)", 2},
                     {"seeds", "seeds", "", 0}};
    for (const char* q : quantities) {
        table.columns.push_back({q, std::string("<") + q + ">", "", 4});
        table.columns.push_back({std::string(q) + "_err", "error", "$\\sigma$", 4});
    }
    table.columns.push_back({"S_random", "S of random axes", "$S_\\mathrm{random}$", 3});
    for (const OrificePoint& point : summary.orifice) {
        std::vector<Cell> row = {point.point.shape, point.point.orifice_mm, point.point.rotation_hz};
        int seeds = 0;
        for (const auto& [q, m] : point.quantities) seeds = std::max(seeds, m.n);
        row.push_back(seeds);
        for (const char* q : quantities) {
            const auto it = point.quantities.find(q);
            row.push_back(it == point.quantities.end() ? Cell() : mean_cell(it->second));
            row.push_back(it == point.quantities.end() ? Cell() : error_cell(it->second));
        }
        const auto phi = point.quantities.find("phi");
        const ShapeInfo* shape = summary.data.shape(point.point.shape);
        row.push_back(phi != point.quantities.end() && shape
                          ? Cell(random_orientation_order(phi->second.mean, point.point.orifice_mm, *shape))
                          : Cell());
        table.add_row(std::move(row));
    }
    return table;
}

Table aeff_table(const CampaignSummary& summary) {
    Table table{
        "aeff_profiles",
        "Effective acceleration on the axis per (shape, D, f) (paper Figs. 10, S4)",
        "a_eff/g per bin of z/D (bin centres) in the central cylinder of diameter D/2: the mean over seeds weighted by "
        "the samples; error: the standard error over the seeds that populated the bin, or with one seed that run's "
        "block error over the stationary window (in-run analysis); empty where none was computed. samples: particle "
        "samples in the bin, summed over seeds.",
        {},
        {}};
    table.columns = {{"shape", "shape", "", -1},
                     {"D_mm", "D (mm)", "$D$ (mm)", 1},
                     {"f_hz", "f (Hz)", "$f$ (Hz)", 2},
                     {"seeds", "seeds", "", 0},
                     {"z_over_d", "z/D", "$z/D$", 3},
                     {"a_eff_over_g", "a_eff/g", "$a_\\mathrm{eff}/g$", 4},
                     {"a_eff_over_g_err", "error", "$\\sigma$", 4},
                     {"samples", "samples", "", 0}};
    for (const AeffCurve& c : summary.aeff) {
        std::map<double, std::int64_t> samples;
        for (const RunData& run : summary.data.runs)
            if (!(run.point.over_seeds() < c.point) && !(c.point < run.point.over_seeds()))
                for (const db::AeffPoint& p : run.aeff) samples[normalized_parameter(p.z_over_d)] += p.count;
        for (std::size_t i = 0; i < c.z_over_d.size(); ++i) {
            const SeedMean error = i < c.a_error.size() ? c.a_error[i] : SeedMean{};
            table.add_row({c.point.shape, c.point.orifice_mm, c.point.rotation_hz, c.seeds, c.z_over_d[i],
                           c.a_over_g[i], error_cell(error), Cell(static_cast<double>(samples[c.z_over_d[i]]))});
        }
    }
    return table;
}

Table claims_table(const std::vector<ClaimResult>& claims) {
    Table table{
        "claims",
        "Published claims against this campaign",
        "Verdicts follow the stated rule of each claim: a difference counts beyond 2 sigma of its combined error; "
        "'not enough data' where the campaign lacks the runs, seeds or errors the rule needs or the result lies "
        "within its errors; 'consistent (n of N cases)' for a claim over all of the paper's cases that the cases "
        "run so far bear out. Sources: see the reference list.",
        {},
        {}};
    table.columns = {
        {"id", "claim", "", -1},          {"statement", "statement", "", -1}, {"published", "published", "", -1},
        {"campaign", "campaign", "", -1}, {"verdict", "verdict", "", -1},     {"rule", "rule", "", -1},
        {"source", "source", "", -1},     {"where", "where", "", -1}};
    for (const ClaimResult& c : claims)
        table.add_row(
            {c.id, c.statement, c.published, c.campaign_value, to_string(c.verdict), c.rule, c.source, c.where});
    return table;
}

Table experiment_table(const CampaignSummary& summary) {
    Table table{"simulation_vs_experiment",
                "Simulation against experiment",
                "Matched by shape (same label, or the L/d number in the label), D within 0.5 mm and f within 0.005 Hz. "
                "deviation = (Q_sim - Q_exp) / sqrt(err_sim^2 + err_exp^2).",
                {},
                {}};
    table.columns = {{"line", "line", "", 0},
                     {"shape_exp", "shape (exp.)", "", -1},
                     {"shape_sim", "shape (sim.)", "", -1},
                     {"D_mm", "D (mm)", "$D$ (mm)", 1},
                     {"f_hz", "f (Hz)", "$f$ (Hz)", 2},
                     {"Q_exp_g_s", "Q exp (g/s)", "$Q_\\mathrm{exp}$", 2},
                     {"Q_exp_err", "error", "$\\sigma$", 2},
                     {"Q_sim_g_s", "Q sim (g/s)", "$Q_\\mathrm{sim}$", 2},
                     {"Q_sim_err", "error", "$\\sigma$", 2},
                     {"ratio", "sim/exp", "sim/exp", 3},
                     {"deviation", "deviation (sigma)", "dev. ($\\sigma$)", 2}};
    for (const ExperimentPoint& e : summary.experiment) {
        const ShapeInfo* shape = match_experiment_shape(summary.data, e.point.shape);
        const FlowPoint* sim = nullptr;
        if (shape)
            for (const FlowPoint& point : summary.points)
                if (point.point.shape == shape->label && std::abs(point.point.orifice_mm - e.point.orifice_mm) <= 0.5 &&
                    std::abs(point.point.rotation_hz - e.point.rotation_hz) <= 0.005 && point.q_kg_s.valid())
                    sim = &point;
        Cell ratio_cell, deviation;
        if (sim && e.q_g_s > 0) ratio_cell = 1e3 * sim->q_kg_s.mean / e.q_g_s;
        if (sim) {
            const double es = sim->q_kg_s.error ? 1e3 * *sim->q_kg_s.error : 0.0, ee = e.error_g_s.value_or(0.0);
            if (es > 0 || ee > 0) deviation = (1e3 * sim->q_kg_s.mean - e.q_g_s) / std::hypot(es, ee);
        }
        table.add_row({e.line, e.point.shape, shape ? shape->label : "(no match)", e.point.orifice_mm,
                       e.point.rotation_hz, e.q_g_s, maybe(e.error_g_s), sim ? mean_cell(sim->q_kg_s, 1e3) : Cell(),
                       sim ? error_cell(sim->q_kg_s, 1e3) : Cell(), ratio_cell, deviation});
    }
    return table;
}

Table missing_points_table(const CampaignSummary& summary) {
    Table table{
        "missing_points", "Points not finished yet", "(shape, D, f) with fewer finished seeds than planned.", {}, {}};
    table.columns = {{"shape", "shape", "", -1},
                     {"D_mm", "D (mm)", "$D$ (mm)", 1},
                     {"f_hz", "f (Hz)", "$f$ (Hz)", 2},
                     {"done", "done", "", 0},
                     {"planned", "planned", "", 0}};
    for (const FlowPoint& point : summary.points)
        if (point.finished < point.planned)
            table.add_row(
                {point.point.shape, point.point.orifice_mm, point.point.rotation_hz, point.finished, point.planned});
    return table;
}

Table failed_tasks_table(const CampaignSummary& summary) {
    Table table{"failed_tasks", "Discharges not done: state and last error", "", {}, {}};
    table.columns = {{"task", "task", "", -1},          {"shape", "shape", "", -1}, {"D_mm", "D (mm)", "$D$ (mm)", 1},
                     {"f_hz", "f (Hz)", "$f$ (Hz)", 2}, {"seed", "seed", "", 0},    {"state", "state", "", -1},
                     {"error", "error", "", -1}};
    for (const UnfinishedTask& u : summary.data.unfinished)
        if (u.state == db::TaskState::failed || u.error)
            table.add_row({u.task_id, u.point.shape, u.point.orifice_mm, u.point.rotation_hz,
                           static_cast<double>(u.point.seed), std::string(db::to_string(u.state)),
                           u.error.value_or("")});
    return table;
}

}  // namespace silo::reports
