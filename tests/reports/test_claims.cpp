// Each claim rule on summaries built by hand to agree, to disagree, and to lack the data: the
// verdicts follow from the numbers put in, worked out here independently of the rules' code.
#include <gtest/gtest.h>

#include <cmath>
#include <initializer_list>
#include <map>
#include <optional>
#include <string>

#include "reports/claims.hpp"
#include "reports/figures.hpp"
#include "reports/nematic_baseline.hpp"

namespace silo::reports {
namespace {

CampaignSummary campaign() {
    CampaignSummary s;
    ShapeInfo sphere{"sphere", 1.0, true, 9.9, 9.9, 9.9};
    ShapeInfo rod{"rod3.3", 3.3, false, 6.06, 20.0, 9.97};
    ShapeInfo long_rod{"rod4", 4.0, false, 5.0, 20.0, 8.83};
    s.data.shapes = {sphere, rod, long_rod};
    return s;
}

// The point of (shape, D, f) with the L/d of campaign()'s shape of that label.
CampaignPoint at(const std::string& shape, double D, double f) {
    const double aspect_ratio = shape == "rod3.3" ? 3.3 : shape == "rod4" ? 4.0 : 1.0;
    return {shape, aspect_ratio, D, f, 0};
}

// One seed's value with its error (NaN: none, as a single run's orifice averages).
SeedMean value(double v, double error = NAN) {
    SeedMean m;
    m.n = 1;
    m.mean = v;
    if (std::isfinite(error)) m.error = error, m.single_run_error = true;
    return m;
}

// Q (g/s) at (shape, D, f), one finished seed with a relative error, continuous unless said otherwise.
SeedMean point(CampaignSummary& s, const std::string& shape, double D, double f, double q_g_s, bool continuous = true,
               double relative_error = 0.01) {
    FlowPoint p;
    p.point = at(shape, D, f);
    p.planned = p.finished = 1;
    p.continuous = continuous;
    p.q_kg_s = value(1e-3 * q_g_s, 1e-3 * q_g_s * relative_error);
    s.points.push_back(p);
    return p.q_kg_s;
}

// A Q(f) curve from its points (all at one (shape, D), f ascending from 0), made by drop_and_rise
// itself, so that the rules see what a report sees.
void curve(CampaignSummary& s, const std::string& shape, double D, std::initializer_list<std::pair<double, double>> f_q,
           bool continuous = true, double relative_error = 0.01) {
    for (const auto& [f, q] : f_q) point(s, shape, D, f, q, continuous, relative_error);
    const std::vector<FlowPoint> mine(s.points.end() - static_cast<std::ptrdiff_t>(f_q.size()), s.points.end());
    for (const DropRise& d : drop_and_rise(s.data, mine)) s.curves.push_back(d);
}

// Orifice averages of one run, each with the same error (NaN: none).
void orifice(CampaignSummary& s, const std::string& shape, double D, double f, std::map<std::string, double> q, double error = 0.005) {
    OrificePoint p;
    p.point = at(shape, D, f);
    for (const auto& [k, v] : q) p.quantities[k] = value(v, error);
    s.orifice.push_back(p);
}

// A profile with its area's error over seeds (NaN: one seed, none).
// A profile of 50 ms pairs unless said otherwise.
void aeff(CampaignSummary& s, const std::string& shape, double D, double f, std::vector<double> a,
          double area_error = 0.01, std::optional<double> interval_s = 0.05) {
    AeffCurve c;
    c.point = at(shape, D, f), c.seeds = 1, c.interval_s = interval_s;
    for (std::size_t i = 0; i < a.size(); ++i) c.z_over_d.push_back(0.5 * i);
    c.a_over_g = std::move(a);
    c.area = value(aeff_area(c.z_over_d, c.a_over_g), area_error);
    s.aeff.push_back(c);
}

void exponential_fit(CampaignSummary& s, const std::string& shape, double f, double kappa, double error) {
    ShapeFits fits;
    fits.shape = shape, fits.rotation_hz = f, fits.points = 4;
    fits.exponential.ok = true;
    fits.exponential.parameters = {{"A", 1.0, 0.1}, {"kappa", kappa, error}};
    s.fits.push_back(fits);
}

Verdict judge(const CampaignSummary& s, const std::string& id, const FieldFigureResult& fields = {}) {
    nlohmann::json reference = builtin_paper_claims();
    nlohmann::json only = nlohmann::json::array();
    for (const auto& c : reference["claims"])
        if (c["id"] == id) only.push_back(c);
    EXPECT_EQ(only.size(), 1u) << id << " is not a built-in claim";
    reference["claims"] = only;
    const auto results = judge_claims(reference, s, fields);
    EXPECT_EQ(results.size(), 1u);
    EXPECT_EQ(results.front().rule.find("no rule"), std::string::npos) << id;
    return results.empty() ? Verdict::not_enough_data : results.front().verdict;
}

TEST(Claims, KappaOfTheSimulationIsJudgedAgainstThePapersSimulationValue) {
    CampaignSummary s = campaign();
    EXPECT_EQ(judge(s, "kappa_sim"), Verdict::not_enough_data);
    exponential_fit(s, "rod3.3", 0.32, 0.086, 0.004);
    exponential_fit(s, "rod4", 0.32, 0.082, 0.004);  // mean 0.084: the paper's own value
    EXPECT_EQ(judge(s, "kappa_sim"), Verdict::agrees);
    // The experiment's 0.13 is not the simulation's target: without measured points, no verdict.
    EXPECT_EQ(judge(s, "kappa_exp"), Verdict::not_enough_data);
    CampaignSummary far = campaign();
    exponential_fit(far, "rod3.3", 0.32, 0.13, 0.004);
    exponential_fit(far, "rod4", 0.32, 0.13, 0.004);  // 55 % above 0.084, far beyond 20 % and two errors
    EXPECT_EQ(judge(far, "kappa_sim"), Verdict::disagrees);
}

TEST(Claims, KappaOfTheExperimentIsJudgedOnTheMeasuredPoints) {
    for (double kappa : {0.13, 0.084}) {
        CampaignSummary s = campaign();
        for (double D : {20.0, 25.0, 30.0, 35.0}) s.experiment.push_back({at("rod3.3", D, 0.32), 2.0 * std::exp(kappa * D), 0.0});
        // Q = 2 exp(kappa D) exactly: the fit returns kappa; 0.084 is 35 % below 0.13.
        EXPECT_EQ(judge(s, "kappa_exp"), kappa == 0.13 ? Verdict::agrees : Verdict::disagrees) << kappa;
    }
}

// Q with 1 % errors: 50 -> 25 g/s is a drop of 50 ± 0.7 %, 40 -> 39.6 one of 1 ± 1.4 % (unresolved).
TEST(Claims, RotationLowersQForEveryRodCurve) {
    CampaignSummary s = campaign();
    curve(s, "sphere", 40, {{0, 100}, {0.32, 105}});  // spheres are not asked
    EXPECT_EQ(judge(s, "rods_rotation_lowers_q_every_case"), Verdict::not_enough_data);
    curve(s, "rod3.3", 30, {{0, 50}, {0.32, 25}, {1.28, 30}});
    curve(s, "rod4", 30, {{0, 40}, {0.32, 39.6}, {1.28, 45}});
    // One resolved drop of the paper's 12 curves: consistent so far, not yet agreeing.
    EXPECT_EQ(judge(s, "rods_rotation_lowers_q_every_case"), Verdict::consistent);
    CampaignSummary all = campaign();
    for (int k = 0; k < 12; ++k) curve(all, k % 2 ? "rod4" : "rod3.3", 30 + 2 * k, {{0, 50}, {0.32, 25}, {1.28, 30}});
    EXPECT_EQ(judge(all, "rods_rotation_lowers_q_every_case"), Verdict::agrees);
    curve(all, "rod4", 36, {{0, 60}, {0.32, 61}, {1.28, 70}});  // one curve that never drops
    EXPECT_EQ(judge(all, "rods_rotation_lowers_q_every_case"), Verdict::disagrees);
}

// The largest drop is a maximum over the paper's 12 rod curves (1 - Q_min/Q(0) with 1 % Q errors).
TEST(Claims, LargestDropIsAMaximumOverThePapersCases) {
    CampaignSummary s = campaign();
    EXPECT_EQ(judge(s, "rods_drop_up_to_70"), Verdict::not_enough_data);
    curve(s, "rod3.3", 60, {{0, 100}, {0.16, 33}, {1.28, 50}});  // 67 ± 0.5 %: within 5 points + 2 σ of 70 %
    EXPECT_EQ(judge(s, "rods_drop_up_to_70"), Verdict::consistent);
    CampaignSummary small = campaign();
    curve(small, "rod3.3", 60, {{0, 100}, {0.16, 90}, {1.28, 95}});  // 10 %: the maximum may lie in another curve
    EXPECT_EQ(judge(small, "rods_drop_up_to_70"), Verdict::consistent);
    CampaignSummary deep = campaign();
    curve(deep, "rod3.3", 60, {{0, 100}, {0.16, 10}, {1.28, 20}});  // 90 %: beyond "up to 70 %"
    EXPECT_EQ(judge(deep, "rods_drop_up_to_70"), Verdict::disagrees);
    CampaignSummary bare = campaign();
    curve(bare, "rod3.3", 60, {{0, 100}, {0.16, 33}, {1.28, 50}}, true, NAN);  // no errors: nothing resolved
    EXPECT_EQ(judge(bare, "rods_drop_up_to_70"), Verdict::not_enough_data);
    for (double lowest : {31.0, 60.0}) {  // all 12 curves: the largest drop 69 % agrees, 40 % does not
        CampaignSummary all = campaign();
        for (int k = 0; k < 12; ++k) curve(all, "rod3.3", 30 + 2 * k, {{0, 100}, {0.16, k == 0 ? lowest : 80.0}, {1.28, 90}});
        EXPECT_EQ(judge(all, "rods_drop_up_to_70"), lowest < 50 ? Verdict::agrees : Verdict::disagrees) << lowest;
    }
}

// Spheres at D >= 48 mm: dip and rise of about 5 % each. Q errors 0.5 %: 100 -> 95 -> 100 is a
// dip of 5.0 ± 0.7 % and a rise of 5.3 ± 0.7 %.
TEST(Claims, SpheresWeakDipAndRiseNeedBothResolved) {
    const auto verdict = [](std::initializer_list<std::pair<double, double>> f_q, double error) {
        CampaignSummary s = campaign();
        curve(s, "sphere", 60, f_q, true, error);
        return judge(s, "spheres_weak_dependence_large_orifices");
    };
    EXPECT_EQ(verdict({{0, 100}, {0.32, 95}, {1.28, 100}}, 0.005), Verdict::agrees);
    EXPECT_EQ(verdict({{0, 100}, {0.32, 100}, {1.28, 100.2}}, 0.005), Verdict::disagrees);  // flat: 5 % would show
    EXPECT_EQ(verdict({{0, 100}, {0.32, 80}, {1.28, 84}}, 0.005), Verdict::disagrees);      // a 20 % dip is not weak
    // The slice's spheres: 240.7 ± 3.1 -> 235.0 ± 3.3 g/s, a dip of 2.4 ± 1.8 %: 1.3 σ, unresolved,
    // and 5 % lies within 2 σ of it: neither way.
    EXPECT_EQ(verdict({{0, 240.7}, {0.16, 237.3}, {0.32, 235.0}, {1.28, 256.1}}, 0.0132), Verdict::not_enough_data);
    EXPECT_EQ(judge(campaign(), "spheres_weak_dependence_large_orifices"), Verdict::not_enough_data);
    // A curve whose fastest rotation is its minimum (f = 0 and 0.32 Hz only) has no rise to judge:
    // it neither agrees nor is flat.
    EXPECT_EQ(verdict({{0, 100}, {0.32, 95}}, 0.005), Verdict::not_enough_data);
}

// Spheres at D < 48 mm: "slight" is at most twice the paper's 5 % for spheres, and resolved.
TEST(Claims, SpheresSlightRiseAtSmallOrifices) {
    const auto verdict = [](double top, double error) {
        CampaignSummary s = campaign();
        curve(s, "sphere", 40, {{0, 100}, {0.32, 100}, {1.28, top}}, true, error);
        return judge(s, "spheres_rise_small_orifices");
    };
    EXPECT_EQ(verdict(105, 0.005), Verdict::agrees);
    EXPECT_EQ(verdict(130, 0.005), Verdict::disagrees);    // 30 %: not slight
    EXPECT_EQ(verdict(100.1, 0.005), Verdict::disagrees);  // flat where 5 % would show
    EXPECT_EQ(verdict(104, 0.05), Verdict::not_enough_data);  // 4 ± 7 %: neither
}

TEST(Claims, RodsModestRiseIsResolvedAndPartial) {
    const auto verdict = [](double top, double error) {
        CampaignSummary s = campaign();
        curve(s, "rod3.3", 60, {{0, 100}, {0.16, 30}, {1.28, top}}, true, error);
        return judge(s, "rods_rise_after_minimum");
    };
    EXPECT_EQ(verdict(45, 0.01), Verdict::agrees);           // rise 50 %, Q(f_top) = 0.45 Q(0)
    EXPECT_EQ(verdict(110, 0.01), Verdict::disagrees);       // a full recovery, not a modest rise
    EXPECT_EQ(verdict(31, 0.05), Verdict::not_enough_data);  // 3 ± 7 %
    EXPECT_EQ(verdict(29, 0.01), Verdict::disagrees);        // the minimum at f_top: no rise
}

TEST(Claims, MinimumLocationNeedsItsNeighboursBeyondTheErrors) {
    const auto verdict = [](double at_016, double at_128, double error) {
        CampaignSummary s = campaign();
        curve(s, "rod3.3", 60, {{0, 100}, {0.16, at_016}, {1.28, at_128}}, true, error);
        return judge(s, "rods_minimum_at_016_032");
    };
    EXPECT_EQ(verdict(30, 45, 0.01), Verdict::agrees);
    EXPECT_EQ(verdict(45, 30, 0.01), Verdict::disagrees);
    EXPECT_EQ(verdict(50, 51, 0.02), Verdict::not_enough_data);  // 1 g/s apart with 1 g/s errors
}

TEST(Claims, TrendsOverAspectRatioAndOrificeNeedTwoCasesBeyondTheErrors) {
    const auto summary = [](double drop_short, double drop_long, double error) {
        CampaignSummary s = campaign();
        curve(s, "rod3.3", 60, {{0, 100}, {0.16, 100 * drop_short}, {1.28, 100}}, true, error);
        curve(s, "rod4", 60, {{0, 100}, {0.16, 100 * drop_long}, {1.28, 100}}, true, error);
        return s;
    };
    // Q_min/Q(0) 0.5 (L/d = 3.3) against 0.3 (L/d = 4): the longer rod drops more; its rise
    // (1/0.3) is larger too.
    EXPECT_EQ(judge(summary(0.5, 0.3, 0.01), "rods_drop_largest_for_longest"), Verdict::agrees);
    EXPECT_EQ(judge(summary(0.5, 0.3, 0.01), "rods_rise_larger_for_longer"), Verdict::agrees);
    EXPECT_EQ(judge(summary(0.3, 0.5, 0.01), "rods_drop_largest_for_longest"), Verdict::disagrees);
    EXPECT_EQ(judge(summary(0.3, 0.5, 0.01), "rods_rise_larger_for_longer"), Verdict::disagrees);
    EXPECT_EQ(judge(summary(0.50, 0.49, 0.02), "rods_drop_largest_for_longest"), Verdict::not_enough_data);
    CampaignSummary one = campaign();
    curve(one, "rod3.3", 60, {{0, 100}, {0.16, 30}, {1.28, 60}});
    EXPECT_EQ(judge(one, "rods_drop_largest_for_longest"), Verdict::not_enough_data);  // one rod shape
    for (bool smaller_rises_more : {true, false}) {
        CampaignSummary s = campaign();
        curve(s, "rod3.3", 30, {{0, 100}, {0.16, 30}, {1.28, smaller_rises_more ? 60.0 : 40.0}});
        curve(s, "rod3.3", 60, {{0, 100}, {0.16, 30}, {1.28, smaller_rises_more ? 40.0 : 60.0}});
        EXPECT_EQ(judge(s, "rods_rise_larger_for_smaller_orifices"), smaller_rises_more ? Verdict::agrees : Verdict::disagrees);
    }
    EXPECT_EQ(judge(one, "rods_rise_larger_for_smaller_orifices"), Verdict::not_enough_data);
}

// Orifice averages: a change counts beyond 2 σ; one run's averages carry no error.
// A curve whose one rotating point is its lowest (the paper campaign's L/d = 3.3 rows while their
// other frequencies run) has not located its minimum: it measures no rise. Counted as "no rise"
// (1 exactly, error 0) it would pull a shape's mean rise to 1 and decide the L/d trend alone.
TEST(Claims, OneRotatingPointMeasuresNoRise) {
    CampaignSummary s = campaign();
    curve(s, "rod3.3", 60, {{0, 100}, {1.28, 45}});
    ASSERT_EQ(s.curves.size(), 1u);
    EXPECT_TRUE(s.curves[0].drop.valid());
    EXPECT_FALSE(s.curves[0].rise.valid());
    // Two rotating points with the minimum at the fastest: no rise after it, measured.
    curve(s, "rod3.3", 80, {{0, 100}, {0.32, 50}, {1.28, 45}});
    ASSERT_TRUE(s.curves[1].rise.valid());
    EXPECT_DOUBLE_EQ(s.curves[1].rise.mean, 1.0);
    // One rotating point above Q(0): the minimum is f = 0 and the rise after it is that point's.
    curve(s, "rod3.3", 70, {{0, 100}, {0.32, 110}});
    ASSERT_TRUE(s.curves[2].rise.valid());
    EXPECT_NEAR(s.curves[2].rise.mean, 1.1, 1e-12);

    // L/d = 4 rises 50 % (30 -> 45) and L/d = 3.3 30 % (30 -> 39) on full curves: the longer rises
    // more (20 % against errors of about 2 %). An L/d = 4 curve with one rotating point changes
    // nothing; counted as a rise of 1 it would make L/d = 4's mean 1.25, below 3.3's 1.3.
    const auto trend = [](bool with_single_point) {
        CampaignSummary t = campaign();
        curve(t, "rod3.3", 60, {{0, 100}, {0.16, 30}, {1.28, 39}});
        curve(t, "rod4", 60, {{0, 100}, {0.16, 30}, {1.28, 45}});
        if (with_single_point) curve(t, "rod4", 70, {{0, 100}, {0.32, 50}});
        return judge(t, "rods_rise_larger_for_longer");
    };
    EXPECT_EQ(trend(false), Verdict::agrees);
    EXPECT_EQ(trend(true), Verdict::agrees);
    // Nor is it a rod curve without a rise.
    CampaignSummary u = campaign();
    curve(u, "rod3.3", 60, {{0, 100}, {0.16, 30}, {1.28, 45}});
    curve(u, "rod3.3", 70, {{0, 100}, {0.32, 50}});
    EXPECT_EQ(judge(u, "rods_rise_after_minimum"), Verdict::agrees);
}

// Fig. 3 draws no rise for such a curve (NaN rows gnuplot skips, not a rise of 0) and says why.
TEST(Claims, DropRiseFigureLeavesOutAnUnmeasuredRise) {
    CampaignSummary s = campaign();
    curve(s, "sphere", 60, {{0, 100}, {0.32, 95}, {1.28, 100}});
    curve(s, "rod3.3", 60, {{0, 100}, {1.28, 45}});
    FigurePlan plan;
    add_drop_and_rise(s, plan);
    ASSERT_EQ(plan.figures.size(), 1u);
    const Figure& fig = plan.figures[0];
    // 0.45 with 0.45 * sqrt(2) * 1 %: the drop is drawn, the rise is not.
    EXPECT_NE(fig.data.find("3.3 0.45 0.006363961 NaN NaN\n"), std::string::npos) << fig.data;
    EXPECT_NE(fig.caption.find("is not located"), std::string::npos) << fig.caption;
}

// The L/d trends compare the shapes at the orifices both ran: the drop and rise change with D,
// so an L/d = 3.3 curve at D = 60 mm against an L/d = 4 curve at 80 mm says nothing about L/d.
TEST(Claims, AspectRatioTrendsCompareCommonOrifices) {
    CampaignSummary apart = campaign();
    curve(apart, "rod3.3", 60, {{0, 100}, {0.16, 30}, {1.28, 40}});  // rise 1.33
    curve(apart, "rod4", 80, {{0, 100}, {0.16, 30}, {1.28, 31}});    // rise 1.03
    EXPECT_EQ(judge(apart, "rods_rise_larger_for_longer"), Verdict::not_enough_data);
    EXPECT_EQ(judge(apart, "rods_drop_largest_for_longest"), Verdict::not_enough_data);
    // With L/d = 4 at 60 mm too (rise 1.5 there), the comparison is at 60 mm alone: agrees,
    // though the mean over all of L/d = 4's orifices (1.27) is below L/d = 3.3's.
    CampaignSummary shared = apart;
    curve(shared, "rod4", 60, {{0, 100}, {0.16, 30}, {1.28, 45}});
    EXPECT_EQ(judge(shared, "rods_rise_larger_for_longer"), Verdict::agrees);
}

TEST(Claims, OrificeShiftsNeedErrors) {
    for (double error : {0.005, 0.08, double(NAN)}) {
        CampaignSummary s = campaign();
        orifice(s, "rod3.3", 60, 0, {{"v_z", -0.40}, {"O_zz", 0.60}, {"O_rr", 0.20}}, error);
        orifice(s, "rod3.3", 60, 0.32, {{"v_z", -0.20}, {"O_zz", 0.35}, {"O_rr", 0.45}}, error);
        // 0.005: every change far beyond 2 σ; 0.08: |v_z| changes by 0.2 < 2 x 0.11; none: nothing.
        const Verdict expected = error == 0.005 ? Verdict::agrees : Verdict::not_enough_data;
        EXPECT_EQ(judge(s, "orifice_vz_drops"), expected) << error;
        EXPECT_EQ(judge(s, "orifice_ozz_drops"), error == 0.08 ? Verdict::agrees : expected) << error;
        EXPECT_EQ(judge(s, "orifice_orr_rises"), error == 0.08 ? Verdict::agrees : expected) << error;
    }
}

TEST(Claims, ExperimentSpreadOfTheRotatingRateIsJudgedWithItsError) {
    // The slice's rods: 69.65 ± 7.25, 90.43 ± 5.83, 104.31 ± 5.19 g/s: spread 50 ± 17 %, less
    // than 2 σ above 25 %: one point decides neither way.
    CampaignSummary s = campaign();
    point(s, "rod3.3", 60, 0, 212.0, true, 11.13 / 212.0);
    point(s, "rod3.3", 60, 0.16, 69.65, true, 7.25 / 69.65);
    point(s, "rod3.3", 60, 0.32, 90.43, true, 5.83 / 90.43);
    point(s, "rod3.3", 60, 1.28, 104.31, true, 5.19 / 104.31);
    DropRise d;
    d.shape = "rod3.3", d.orifice_mm = 60;
    s.curves.push_back(d);
    EXPECT_EQ(judge(s, "exp_rate_hardly_depends_on_rotation"), Verdict::not_enough_data);
    EXPECT_EQ(judge(s, "exp_rotation_lowers_rod_flow_by_half"), Verdict::agrees);  // 58 ± 3 % > 50 %
}

// A power-law (or Beverloo) fit of one shape at one f, as summarize makes them.
void power_fits(CampaignSummary& s, const std::string& shape, double f, double small_n, double large_n, double error) {
    ShapeFits fits;
    fits.shape = shape, fits.rotation_hz = f, fits.points = 6;
    fits.power_small.ok = fits.power_large.ok = true;
    fits.power_small.parameters = {{"A", 1.0, 0.1}, {"n", small_n, error}};
    fits.power_large.parameters = {{"A", 1.0, 0.1}, {"n", large_n, error}};
    s.fits.push_back(fits);
}

TEST(Claims, OrificeExponentsAreJudgedWithTheirErrors) {
    CampaignSummary none = campaign();
    EXPECT_EQ(judge(none, "rods_small_orifice_exponent_above_5_2"), Verdict::not_enough_data);
    EXPECT_EQ(judge(none, "large_orifice_exponent_5_2"), Verdict::not_enough_data);
    const auto with = [](double small_n, double large_n, double error) {
        CampaignSummary s = campaign();
        power_fits(s, "rod3.3", 0.32, small_n, large_n, error);
        return s;
    };
    EXPECT_EQ(judge(with(3.4, 2.55, 0.1), "rods_small_orifice_exponent_above_5_2"), Verdict::agrees);    // 9 errors above
    EXPECT_EQ(judge(with(2.3, 2.55, 0.1), "rods_small_orifice_exponent_above_5_2"), Verdict::disagrees);
    EXPECT_EQ(judge(with(2.6, 2.55, 0.1), "rods_small_orifice_exponent_above_5_2"), Verdict::not_enough_data);  // 1 error
    EXPECT_EQ(judge(with(3.4, 2.55, 0.1), "large_orifice_exponent_5_2"), Verdict::agrees);
    EXPECT_EQ(judge(with(3.4, 3.5, 0.1), "large_orifice_exponent_5_2"), Verdict::disagrees);  // 10 errors and 1.0 off
}

TEST(Claims, SpheresFollowBeverlooWhenTheFitsConverge) {
    for (double k : {1.5, 6.0}) {
        CampaignSummary s = campaign();
        ShapeFits fits;
        fits.shape = "sphere", fits.rotation_hz = 0, fits.points = 5;
        fits.beverloo.ok = true;
        fits.beverloo.parameters = {{"C", 0.58, 0.02}, {"k", k, 0.2}};
        fits.beverloo.rms_relative_residual = 0.02;
        s.fits.push_back(fits);
        EXPECT_EQ(judge(s, "spheres_beverloo"), k <= 4 ? Verdict::agrees : Verdict::disagrees) << k;  // k in [0, 4]
    }
    EXPECT_EQ(judge(campaign(), "spheres_beverloo"), Verdict::not_enough_data);
}

// D/d* of the sphere (d* = 9.9 mm): 30 mm is 3.0, 40 mm 4.0, 70 mm 7.1.
TEST(Claims, NoStationaryFlowBelowFiveDiameters) {
    CampaignSummary s = campaign();
    point(s, "sphere", 30, 0, 10, false);
    EXPECT_EQ(judge(s, "no_stationary_flow_below_5_dstar"), Verdict::not_enough_data);  // one side only
    point(s, "sphere", 70, 0, 400, true);
    EXPECT_EQ(judge(s, "no_stationary_flow_below_5_dstar"), Verdict::agrees);
    point(s, "sphere", 35, 0, 60, true);  // flows at D/d* = 3.5 < 4
    EXPECT_EQ(judge(s, "no_stationary_flow_below_5_dstar"), Verdict::disagrees);
}

TEST(Claims, PackingAtTheOrificeRisesAfterTheMinimum) {
    for (double error : {0.003, double(NAN)}) {
        for (double top : {0.40, 0.30}) {
            CampaignSummary s = campaign();
            curve(s, "rod3.3", 60, {{0, 100}, {0.16, 30}, {1.28, 45}});  // Q's minimum at 0.16 Hz
            orifice(s, "rod3.3", 60, 0, {{"phi", 0.33}}, error);
            orifice(s, "rod3.3", 60, 0.16, {{"phi", 0.32}}, error);
            orifice(s, "rod3.3", 60, 1.28, {{"phi", top}}, error);
            const Verdict expected = std::isnan(error) ? Verdict::not_enough_data : top > 0.32 ? Verdict::agrees : Verdict::disagrees;
            EXPECT_EQ(judge(s, "orifice_phi_rises_at_larger_f"), expected) << error << " " << top;
        }
    }
}

// S of random axes: one grain reads 1, two read (1 + <|cos|>)/2 = 3/4 exactly (<|cos|> = 1/2
// for isotropic axes), many tend to 1/3 as 1/sqrt(n).
TEST(NematicBaseline, RandomOrientationsReadTheTextbookValues) {
    EXPECT_NEAR(random_orientation_order(1), 1.0, 1e-12);
    EXPECT_NEAR(random_orientation_order(2, 4000), 0.75, 0.01);
    EXPECT_NEAR(random_orientation_order(3000, 40), 1.0 / 3.0, 0.02);
    EXPECT_GT(random_orientation_order(3000, 40), 1.0 / 3.0);
    // At the orifice (D = 60 mm, d* = 9.9 mm): well above 1/3, lower at the denser packing.
    ShapeInfo rod{"rod3.3", 3.3, false, 6.06, 20.0, 9.9};
    const double loose = random_orientation_order(0.32, 60, rod), dense = random_orientation_order(0.40, 60, rod);
    EXPECT_GT(loose, dense);
    EXPECT_GT(dense, 0.36);
    EXPECT_LT(loose, 0.5);
}

TEST(Claims, NematicOrderDropsThenRises) {
    CampaignSummary s = campaign();
    orifice(s, "rod3.3", 60, 0, {{"S", 0.60}});
    orifice(s, "rod3.3", 60, 0.32, {{"S", 0.50}});
    EXPECT_EQ(judge(s, "orifice_s_drops_then_rises"), Verdict::not_enough_data);  // two f only
    orifice(s, "rod3.3", 60, 1.28, {{"S", 0.55}});
    EXPECT_EQ(judge(s, "orifice_s_drops_then_rises"), Verdict::agrees);
    CampaignSummary bare = campaign();  // one run's averages: no error, nothing resolved
    for (auto [f, S] : {std::pair{0.0, 0.60}, {0.32, 0.50}, {1.28, 0.55}}) orifice(bare, "rod3.3", 60, f, {{"S", S}}, NAN);
    EXPECT_EQ(judge(bare, "orifice_s_drops_then_rises"), Verdict::not_enough_data);
    CampaignSummary late = campaign();  // the smallest rotating S at the fastest rotation
    for (auto [f, S] : {std::pair{0.0, 0.60}, {0.32, 0.55}, {1.28, 0.50}}) orifice(late, "rod3.3", 60, f, {{"S", S}});
    EXPECT_EQ(judge(late, "orifice_s_drops_then_rises"), Verdict::disagrees);
    CampaignSummary rising = campaign();
    for (auto [f, S] : {std::pair{0.0, 0.60}, {0.32, 0.65}, {1.28, 0.70}}) orifice(rising, "rod3.3", 60, f, {{"S", S}});
    EXPECT_EQ(judge(rising, "orifice_s_drops_then_rises"), Verdict::disagrees);
}

TEST(Claims, KineticPressureFollowsQ) {
    for (bool follows : {true, false}) {
        CampaignSummary s = campaign();
        curve(s, "rod3.3", 60, {{0, 100}, {0.32, 50}, {1.28, 60}});
        // p_k >= 0 (the report's convention): high where Q is high, or the reverse.
        const double pk[] = {follows ? 3.0 : 1.0, follows ? 1.0 : 3.0, 2.0};
        int k = 0;
        for (double f : {0.0, 0.32, 1.28}) orifice(s, "rod3.3", 60, f, {{"p_k", pk[k++]}});
        EXPECT_EQ(judge(s, "orifice_pk_follows_q"), follows ? Verdict::agrees : Verdict::disagrees);
    }
    EXPECT_EQ(judge(campaign(), "orifice_pk_follows_q"), Verdict::not_enough_data);
    CampaignSummary bare = campaign();  // one run's p_k: no error, no verdict however well it follows
    curve(bare, "rod3.3", 60, {{0, 100}, {0.32, 50}, {1.28, 60}});
    for (auto [f, pk] : {std::pair{0.0, 3.0}, {0.32, 1.0}, {1.28, 2.0}}) orifice(bare, "rod3.3", 60, f, {{"p_k", pk}}, NAN);
    EXPECT_EQ(judge(bare, "orifice_pk_follows_q"), Verdict::not_enough_data);
}

TEST(Claims, TangentialOrientationLowAndGrowing) {
    for (double top : {0.15, 0.08}) {
        CampaignSummary s = campaign();
        orifice(s, "rod3.3", 60, 0, {{"O_tt", 0.10}, {"O_zz", 0.5}});
        orifice(s, "rod3.3", 60, 1.28, {{"O_tt", top}, {"O_zz", 0.4}});
        EXPECT_EQ(judge(s, "orifice_ott_low_and_growing"), top > 0.10 ? Verdict::agrees : Verdict::disagrees);
    }
    EXPECT_EQ(judge(campaign(), "orifice_ott_low_and_growing"), Verdict::not_enough_data);
}

TEST(Claims, SpheresChangeTheirAccelerationLessThanRods) {
    // Areas (trapezoids, bins 0.5 apart): {-1, -0.5, -0.1} -> 0.55; {-1, -0.2, 0} -> 0.35.
    const std::vector<double> rest{-1, -0.5, -0.1}, shrunk{-1, -0.2, 0}, almost{-1, -0.45, -0.1};
    for (bool spheres_steady : {true, false}) {
        CampaignSummary s = campaign();
        aeff(s, "rod3.3", 60, 0, rest);
        aeff(s, "rod3.3", 60, 0.32, spheres_steady ? shrunk : almost);
        aeff(s, "sphere", 60, 0, rest);
        aeff(s, "sphere", 60, 0.32, spheres_steady ? almost : shrunk);
        EXPECT_EQ(judge(s, "aeff_change_smaller_for_spheres"), spheres_steady ? Verdict::agrees : Verdict::disagrees);
    }
    CampaignSummary rods_only = campaign();
    aeff(rods_only, "rod3.3", 60, 0, rest);
    aeff(rods_only, "rod3.3", 60, 0.32, shrunk);
    EXPECT_EQ(judge(rods_only, "aeff_change_smaller_for_spheres"), Verdict::not_enough_data);
}

TEST(Claims, TopSurfaceFlattensUnderRotation) {
    const CampaignSummary s = campaign();
    FieldFigureResult fields;
    EXPECT_EQ(judge(s, "flat_top_surface", fields), Verdict::not_enough_data);
    fields.surfaces = {{at("rod3.3", 54, 0), 0.20}, {at("rod3.3", 54, 0.32), 0.01}, {at("rod3.3", 54, 1.28), -0.02}};
    EXPECT_EQ(judge(s, "flat_top_surface", fields), Verdict::agrees);
    fields.surfaces = {{at("rod3.3", 54, 0), 0.10}, {at("rod3.3", 54, 0.32), 0.25}, {at("rod3.3", 54, 1.28), 0.3}};
    EXPECT_EQ(judge(s, "flat_top_surface", fields), Verdict::disagrees);
}

TEST(Claims, ExperimentRotationHalvesTheContinuousFlowThenStaysFlat) {
    CampaignSummary s = campaign();
    curve(s, "rod3.3", 60, {{0, 100}, {0.32, 40}, {1.28, 45}});  // drop 57.5 %, spread 12.5 %
    EXPECT_EQ(judge(s, "exp_rotation_lowers_rod_flow_by_half"), Verdict::agrees);
    EXPECT_EQ(judge(s, "exp_rate_hardly_depends_on_rotation"), Verdict::agrees);
    CampaignSummary weak = campaign();
    curve(weak, "rod3.3", 60, {{0, 100}, {0.32, 70}, {1.28, 95}});  // drop 17.5 %, spread 36 %
    EXPECT_EQ(judge(weak, "exp_rotation_lowers_rod_flow_by_half"), Verdict::disagrees);
    EXPECT_EQ(judge(weak, "exp_rate_hardly_depends_on_rotation"), Verdict::disagrees);
    CampaignSummary clogging = campaign();
    curve(clogging, "rod3.3", 30, {{0, 10}, {0.32, 4}, {1.28, 5}}, false);  // f = 0 not continuous
    EXPECT_EQ(judge(clogging, "exp_rotation_lowers_rod_flow_by_half"), Verdict::not_enough_data);
}

TEST(Claims, ExperimentExponentialBelowThreeDiameters) {
    CampaignSummary s = campaign();
    // rod3.3: d* = 9.97 mm, so D <= 3.5 d* = 34.9 mm counts.
    for (double D : {20.0, 25.0, 30.0}) point(s, "rod3.3", D, 0.32, 3.0 * std::exp(0.1 * D));
    point(s, "rod3.3", 60.0, 0.32, 1.0);  // far above: left out
    EXPECT_EQ(judge(s, "exp_exponential_below_3_d"), Verdict::agrees);
    CampaignSummary zigzag = campaign();
    for (auto [D, q] : {std::pair{20.0, 10.0}, {25.0, 2.0}, {30.0, 10.0}}) point(zigzag, "rod3.3", D, 0.32, q);
    EXPECT_EQ(judge(zigzag, "exp_exponential_below_3_d"), Verdict::disagrees);
    CampaignSummary wide = campaign();
    for (double D : {40.0, 50.0, 60.0}) point(wide, "rod3.3", D, 0.32, D);
    EXPECT_EQ(judge(wide, "exp_exponential_below_3_d"), Verdict::not_enough_data);
}

TEST(Claims, ExperimentBottomAlignment) {
    const CampaignSummary s = campaign();
    FieldFigureResult fields;
    EXPECT_EQ(judge(s, "exp_bottom_alignment_15_deg", fields), Verdict::not_enough_data);
    fields.bottom_angles = {{at("rod3.3", 40, 0.32), 120, 17.0, 1.0}, {at("rod3.3", 40, 1.28), 150, 12.0, 1.0}};
    EXPECT_EQ(judge(s, "exp_bottom_alignment_15_deg", fields), Verdict::agrees);
    fields.bottom_angles = {{at("rod3.3", 40, 0.32), 120, 44.0, 1.0}};  // random orientation
    EXPECT_EQ(judge(s, "exp_bottom_alignment_15_deg", fields), Verdict::disagrees);
}

// The top surface of a frame whose phi is 0.6 below a known height and 0 above: the 0.25
// crossing lies at 0.35/0.6 of the way from the last full node to the first empty one.
TEST(FieldMeasurements, TopSurfaceFindsTheCentralDepression) {
    CgFile file;
    for (int k = 0; k < 10; ++k) file.r.push_back((k + 0.5) * 0.01);  // R = 0.1 m
    for (int k = 0; k < 40; ++k) file.z.push_back((k + 0.5) * 0.01);
    CgFrame frame;
    frame.phi.assign(400, 0.0);
    for (int iz = 0; iz < 40; ++iz)
        for (int ir = 0; ir < 10; ++ir) {
            const int top = file.r[ir] < 0.03 ? 20 : 30;  // nodes 0..top-1 full: a dip near the axis
            frame.phi[iz * 10 + ir] = iz < top ? 0.6 : 0.0;
        }
    frame.v_r = frame.v_z = frame.o_zz = frame.s = frame.phi;
    const TopSurface t = top_surface(file, frame);
    ASSERT_TRUE(t.found);
    const double dz = 0.01 * 0.35 / 0.6;
    EXPECT_NEAR(t.height[0], file.z[19] + dz, 1e-12);
    EXPECT_NEAR(t.height[9], file.z[29] + dz, 1e-12);
    EXPECT_NEAR(t.depression, 0.10, 1e-12);  // outer (r = 0.065..0.085) minus inner (r < 0.03)
}

// The older rules, each shown to disagree on data built against it.
TEST(Claims, OlderRulesDisagreeOnCounterexamples) {
    CampaignSummary s = campaign();
    curve(s, "rod3.3", 60, {{0, 100}, {0.32, 90}, {1.28, 95}});
    EXPECT_EQ(judge(s, "rods_minimum_at_016_032"), Verdict::agrees);
    CampaignSummary late = campaign();
    curve(late, "rod3.3", 60, {{0, 100}, {0.32, 90}, {1.28, 80}});  // minimum at the fastest f
    EXPECT_EQ(judge(late, "rods_minimum_at_016_032"), Verdict::disagrees);
    EXPECT_EQ(judge(late, "rods_rise_after_minimum"), Verdict::disagrees);  // Q(f_top)/Q_min = 1

    CampaignSummary o = campaign();
    orifice(o, "rod3.3", 60, 0, {{"v_z", -0.5}, {"O_zz", 0.5}, {"O_rr", 0.2}});
    orifice(o, "rod3.3", 60, 0.32, {{"v_z", -0.6}, {"O_zz", 0.6}, {"O_rr", 0.1}});  // all the wrong way
    EXPECT_EQ(judge(o, "orifice_vz_drops"), Verdict::disagrees);
    EXPECT_EQ(judge(o, "orifice_ozz_drops"), Verdict::disagrees);
    EXPECT_EQ(judge(o, "orifice_orr_rises"), Verdict::disagrees);

    CampaignSummary a = campaign();
    aeff(a, "rod3.3", 60, 0, {-1, -0.2, 0});
    aeff(a, "rod3.3", 60, 0.32, {-1, -0.5, -0.1});  // the region grows
    EXPECT_EQ(judge(a, "acceleration_region_shrinks"), Verdict::disagrees);
    CampaignSummary one_seed = campaign();  // the areas of one seed carry no error
    aeff(one_seed, "rod3.3", 60, 0, {-1, -0.5, -0.1}, NAN);
    aeff(one_seed, "rod3.3", 60, 0.32, {-1, -0.2, 0}, NAN);
    EXPECT_EQ(judge(one_seed, "acceleration_region_shrinks"), Verdict::not_enough_data);
    CampaignSummary shrinks = campaign();
    aeff(shrinks, "rod3.3", 60, 0, {-1, -0.5, -0.1});
    aeff(shrinks, "rod3.3", 60, 0.32, {-1, -0.2, 0});  // 0.525 -> 0.35 ± 0.01
    EXPECT_EQ(judge(shrinks, "acceleration_region_shrinks"), Verdict::agrees);
    // The same shrinking, but f = 0 from 0.5 s snapshot pairs: not comparable, no verdict.
    CampaignSummary mixed = campaign();
    aeff(mixed, "rod3.3", 60, 0, {-1, -0.5, -0.1}, 0.01, 0.5);
    aeff(mixed, "rod3.3", 60, 0.32, {-1, -0.2, 0});
    EXPECT_EQ(judge(mixed, "acceleration_region_shrinks"), Verdict::not_enough_data);
    aeff(mixed, "sphere", 60, 0, {-1, -0.5, -0.1});
    aeff(mixed, "sphere", 60, 0.32, {-1, -0.45, -0.1});
    EXPECT_EQ(judge(mixed, "aeff_change_smaller_for_spheres"), Verdict::not_enough_data);

    FieldFigureResult fields;
    fields.mass_flow = {{at("rod3.3", 54, 0), 0.8}, {at("rod3.3", 54, 1.28), 0.3}};
    EXPECT_EQ(judge(campaign(), "funnel_to_mass_flow", fields), Verdict::disagrees);
}

}  // namespace
}  // namespace silo::reports
