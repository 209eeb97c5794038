// a_eff's errors in the report: a run's block errors (results.json orifice.aeff_block_errors)
// reach the profiles, the a_eff table and Figs. 10 / S4; over several seeds the error is the
// standard error of the seeds' values, as for Q.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "db/campaign_db.hpp"
#include "reports/campaign_data.hpp"
#include "reports/figures.hpp"
#include "reports/report_tables.hpp"
#include "reports/statistics.hpp"
#include "reports/summary.hpp"
#include "tests/common/temp_dir.hpp"

namespace silo::reports {
namespace {

namespace fs = std::filesystem;
using silo::test::TempDir;

// Bins at z/D = 0.25, 0.75, 1.25; values per seed and the block errors the runs recorded.
constexpr double kZ[3] = {0.25, 0.75, 1.25};

struct Run {
    std::string id;
    double f;
    int seed;
    double a[3];
    nlohmann::json block_errors;  // null: the run recorded none (snapshot path)
};

// A campaign of three spheres discharges at D = 60 mm: f = 0 with one seed and block errors
// (the last bin's 0: fewer than two blocks held data; the middle bin missing from the list),
// f = 0.32 with two seeds. `rest_from_snapshots`: the f = 0 run measured a_eff from snapshots
// 0.5 s apart instead of the in-run analysis every 50 ms.
void build(const fs::path& dir, bool rest_from_snapshots = false) {
    fs::create_directories(dir);
    db::CampaignDb database = db::CampaignDb::open(dir / "campaign.db");
    database.set_campaign({"aeff", nlohmann::json{{"name", "aeff"}}, "test", "localhost", {}, {}});
    const Run runs[] = {
        {"rest", 0.0, 1, {-0.9, -0.5, -0.1},
         nlohmann::json::array({{{"z_over_d", 0.25}, {"error_over_g", 0.04}}, {{"z_over_d", 1.25}, {"error_over_g", 0.0}}})},
        {"turn1", 0.32, 1, {-0.8, -0.4, -0.2}, nlohmann::json::array({{{"z_over_d", 0.25}, {"error_over_g", 0.5}}})},
        {"turn2", 0.32, 2, {-0.6, -0.5, -0.1}, nullptr},
    };
    std::vector<db::TaskSpec> tasks;
    db::TaskSpec fill;
    fill.id = "fill";
    fill.kind = db::TaskKind::fill;
    fill.params = {{"kind", "fill"}};
    fill.point = {"spheres", 1.0, 0.0, 0.0, 1};
    tasks.push_back(fill);
    for (const Run& r : runs) {
        db::TaskSpec t;
        t.id = r.id;
        t.kind = db::TaskKind::discharge;
        t.params = {{"kind", "discharge"},
                    {"run", {{"particles", {{"shape", "sphere"}}}, {"analysis", {{"interval", 0.05}}}}}};
        if (rest_from_snapshots && r.f == 0.0)
            t.params["run"] = {{"particles", {{"shape", "sphere"}}}, {"time", {{"snapshot_interval", 0.5}}}};
        t.point = {"spheres", 1.0, 60.0, r.f, r.seed};
        t.depends_on = "fill";
        tasks.push_back(t);
    }
    database.upsert_tasks(tasks);
    while (auto task = database.claim_next("w")) {
        db::TaskOutput out;
        for (const Run& r : runs)
            if (r.id == task->id) {
                out.result.q_kg_s = 0.25;
                for (int b = 0; b < 3; ++b) out.aeff_profile.push_back({kZ[b], r.a[b], 100});
                if (!r.block_errors.is_null()) out.result.json["orifice"]["aeff_block_errors"] = r.block_errors;
            }
        ASSERT_TRUE(database.complete(task->id, "w", out));
    }
}

TEST(AeffErrors, BlockErrorsOfOneSeedAndTheStandardErrorOverSeeds) {
    TempDir dir;
    build(dir / "c");
    const CampaignData data = load_campaign(dir / "c");
    const std::vector<AeffCurve> curves = aeff_curves(data);
    ASSERT_EQ(curves.size(), 2u);

    const AeffCurve& rest = curves[0];
    ASSERT_EQ(rest.point.rotation_hz, 0.0);
    ASSERT_EQ(rest.a_error.size(), 3u);
    ASSERT_TRUE(rest.a_error[0].error);
    EXPECT_DOUBLE_EQ(*rest.a_error[0].error, 0.04);
    EXPECT_TRUE(rest.a_error[0].single_run_error);
    EXPECT_FALSE(rest.a_error[1].error) << "a bin the run did not list has no error";
    EXPECT_FALSE(rest.a_error[2].error) << "a recorded 0 is no computed error";

    // Two seeds: the standard error of two values is |a1 - a2| / 2, whatever the runs recorded.
    const AeffCurve& turn = curves[1];
    ASSERT_EQ(turn.seeds, 2);
    const double expected[3] = {0.1, 0.05, 0.05}, mean[3] = {-0.7, -0.45, -0.15};
    for (int b = 0; b < 3; ++b) {
        ASSERT_TRUE(turn.a_error[b].error) << b;
        EXPECT_NEAR(*turn.a_error[b].error, expected[b], 1e-12) << b;
        EXPECT_FALSE(turn.a_error[b].single_run_error);
        EXPECT_NEAR(turn.a_over_g[b], mean[b], 1e-12);
    }
}

// The table carries the errors; the figure draws bars where a bin has one and none elsewhere.
TEST(AeffErrors, TheTableAndTheFigureCarryThem) {
    TempDir dir;
    build(dir / "c");
    const CampaignSummary s = summarize(load_campaign(dir / "c"), {});
    const Table t = aeff_table(s);
    ASSERT_EQ(t.rows.size(), 6u);
    std::size_t error_column = 0;
    for (std::size_t c = 0; c < t.columns.size(); ++c)
        if (t.columns[c].key == "a_eff_over_g_err") error_column = c;
    ASSERT_GT(error_column, 0u);
    EXPECT_DOUBLE_EQ(*t.rows[0][error_column].number, 0.04);
    EXPECT_FALSE(t.rows[1][error_column].number);
    EXPECT_FALSE(t.rows[2][error_column].number);
    EXPECT_NEAR(*t.rows[3][error_column].number, 0.1, 1e-12);

    FigurePlan plan;
    add_acceleration_profiles(s, plan);
    ASSERT_FALSE(plan.figures.empty());
    const Figure& fig = plan.figures[0];
    EXPECT_EQ(fig.name, "fig10_aeff_D60");
    EXPECT_NE(fig.body.find("with yerrorbars"), std::string::npos) << fig.body;
    // f = 0: the first bin's bar, no bar (NaN) for the others.
    EXPECT_NE(fig.data.find("0.25 -0.9 0.04\n0.75 -0.5 NaN\n1.25 -0.1 NaN"), std::string::npos) << fig.data;
    EXPECT_NE(fig.caption.find("standard error over n = 2 seeds"), std::string::npos) << fig.caption;
    EXPECT_NE(fig.caption.find("Δt = 50 ms"), std::string::npos) << fig.caption;
}

// Profiles of one figure measured at different Δt: the caption names the one that differs
// (0.5 s snapshots beside 50 ms in-run pairs), so that a reader knows which curve cannot resolve
// the acceleration near the orifice.
TEST(AeffErrors, MixedIntervalsNameTheProfileThatDiffers) {
    TempDir dir;
    build(dir / "c", true);
    const CampaignSummary s = summarize(load_campaign(dir / "c"), {});
    FigurePlan plan;
    add_acceleration_profiles(s, plan);
    ASSERT_FALSE(plan.figures.empty());
    const std::string& caption = plan.figures[0].caption;
    EXPECT_NE(caption.find("Δt = 50 ms, except "), std::string::npos) << caption;
    EXPECT_NE(caption.find(", 0 Hz: 0.5 s"), std::string::npos) << caption;
    EXPECT_EQ(caption.find("0.32 Hz: "), std::string::npos) << "the 50 ms profile is not an exception: " << caption;
}

// A campaign whose runs recorded no block errors (snapshots) and one seed: no bars at all.
TEST(AeffErrors, NoBarsWithoutErrors) {
    CampaignData data;
    RunData run;
    run.point = {"spheres", 1.0, 60.0, 0.0, 1};
    run.aeff = {{0.25, -0.9, 10}, {0.75, -0.5, 10}};
    run.aeff_error.assign(2, std::nullopt);
    data.runs.push_back(run);
    const std::vector<AeffCurve> curves = aeff_curves(data);
    ASSERT_EQ(curves.size(), 1u);
    for (const SeedMean& m : curves[0].a_error) EXPECT_FALSE(m.error);
}

}  // namespace
}  // namespace silo::reports
