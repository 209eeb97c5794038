// Campaign files: expansion into tasks, stable ids, and the errors of bad files.
//  - the paper's matrix expands to 12 fills and 576 discharges, each discharge after its fill;
//  - ids depend on the resolved parameters only: the same run always has the same id, however
//    the file spells it, and a changed parameter always gives new ids (old results are never
//    reused for other parameters);
//  - re-running init after adding values adds exactly the new tasks and keeps finished ones;
//  - a dozen realistic mistakes each give an error that names the field, and create nothing.
#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "campaign/campaign_dir.hpp"
#include "campaign/campaign_file.hpp"
#include "campaign/layout.hpp"
#include "campaign_test_util.hpp"
#include "db/campaign_db.hpp"

namespace silo::campaign {
namespace {

using nlohmann::json;
using test::TempDir;
namespace fs = std::filesystem;

const fs::path kConfigs = fs::path(SILO_SOURCE_DIR) / "configs";

json small_campaign() {
    return json::parse(R"({
      "name": "small",
      "base": {"particles": {"count": 100}, "silo": {"diameter": 0.1}},
      "shapes": [
        {"label": "sphere", "particles": {"shape": "sphere", "diameter": 0.0099}},
        {"label": "rod", "particles": {"shape": "spherocylinder", "length": 0.02, "aspect_ratio": 3.3}}
      ],
      "matrix": {"orifice_mm": [30, 40], "rotation_hz": [0, 0.5], "seeds": [1]}
    })");
}

std::set<std::string> ids_of(const CampaignPlan& plan, std::optional<db::TaskKind> kind = std::nullopt) {
    std::set<std::string> ids;
    for (const auto& t : plan.tasks)
        if (!kind || t.kind == *kind) ids.insert(t.id);
    return ids;
}

json patched(json j, const json& patch) { return j.patch(patch); }

TEST(CampaignExpansion, PaperMatrixHasTwelveFillsAnd576Discharges) {
    const CampaignPlan plan = load_campaign_file(kConfigs / "paper.json");
    EXPECT_EQ(plan.name, "paper");
    EXPECT_EQ(plan.fills, 4 * 3);
    EXPECT_EQ(plan.discharges, 4 * 8 * 6 * 3);
    EXPECT_EQ(ids_of(plan).size(), plan.tasks.size()) << "ids must be distinct";
    std::map<std::string, const db::TaskSpec*> fills;
    for (const auto& t : plan.tasks) {
        EXPECT_EQ(t.id.size(), 16u);
        EXPECT_TRUE(std::all_of(t.id.begin(), t.id.end(), [](char c) { return std::isxdigit(c); }));
        if (t.kind == db::TaskKind::fill) fills[t.id] = &t;
    }
    for (const auto& t : plan.tasks) {
        const json& run = t.params.at("run");
        const int count = run["particles"]["count"].get<int>();
        EXPECT_EQ(count, t.point.shape == "rod4" ? 22500 : 10000) << t.point.shape;
        EXPECT_EQ(run["silo"]["diameter"].get<double>(), 0.19);
        EXPECT_EQ(run["time"]["dt"].get<double>(), 1e-6);
        if (t.kind == db::TaskKind::fill) continue;
        // Every discharge starts from the fill of its shape and seed.
        ASSERT_TRUE(t.depends_on);
        ASSERT_TRUE(fills.count(*t.depends_on));
        EXPECT_EQ(fills[*t.depends_on]->point.shape, t.point.shape);
        EXPECT_EQ(fills[*t.depends_on]->point.seed, t.point.seed);
        EXPECT_EQ(t.params.at("fill_task"), *t.depends_on);
        EXPECT_EQ(run["silo"]["orifice_diameter"].get<double>(), t.point.orifice_mm / 1000.0);
    }
    // Fills come first: each unlocks many discharges.
    EXPECT_TRUE(std::is_partitioned(plan.tasks.begin(), plan.tasks.end(),
                                    [](const db::TaskSpec& t) { return t.kind == db::TaskKind::fill; }));
    std::set<double> aspect;
    for (const auto& t : plan.tasks) aspect.insert(t.point.aspect_ratio);
    EXPECT_EQ(aspect, (std::set<double>{1.0, 2.5, 3.3, 4.0}));
}

TEST(CampaignExpansion, DemoIsSmall) {
    const CampaignPlan plan = load_campaign_file(kConfigs / "demo.json");
    EXPECT_EQ(plan.fills, 2);
    EXPECT_GE(plan.discharges, 4);
    EXPECT_LE(plan.discharges, 12);
    for (const auto& t : plan.tasks) {
        EXPECT_LE(t.params["run"]["particles"]["count"].get<int>(), 1000);
        EXPECT_EQ(t.params["run"]["silo"]["diameter"].get<double>(), 0.06);
    }
}

TEST(CampaignExpansion, IdsDependOnTheResolvedRunOnly) {
    const CampaignPlan a = plan_campaign(small_campaign());
    EXPECT_EQ(ids_of(a), ids_of(plan_campaign(small_campaign()))) << "planning is deterministic";
    // 30 and 30.0 are the same orifice; a default written out is the default.
    json spelled = small_campaign();
    spelled["matrix"]["orifice_mm"] = json::array({30.0, 40.0});
    spelled["base"]["contact"] = {{"friction", 0.5}, {"restitution", 0.9}};
    spelled["base"]["time"] = {{"dt", 1e-6}};
    EXPECT_EQ(ids_of(a), ids_of(plan_campaign(spelled)));
    // The campaign's name and description are not run parameters.
    json renamed = small_campaign();
    renamed["name"] = "another";
    renamed["description"] = "the same runs";
    EXPECT_EQ(ids_of(a), ids_of(plan_campaign(renamed)));
    // The order of the values does not matter either.
    json reordered = small_campaign();
    reordered["matrix"]["rotation_hz"] = json::array({0.5, 0});
    EXPECT_EQ(ids_of(a), ids_of(plan_campaign(reordered)));
}

TEST(CampaignExpansion, ChangingABaseParameterChangesEveryId) {
    const CampaignPlan a = plan_campaign(small_campaign());
    json changed = small_campaign();
    changed["base"]["contact"] = {{"friction", 0.4}};
    const CampaignPlan b = plan_campaign(changed);
    std::vector<std::string> common;
    const auto ia = ids_of(a), ib = ids_of(b);
    std::set_intersection(ia.begin(), ia.end(), ib.begin(), ib.end(), std::back_inserter(common));
    EXPECT_TRUE(common.empty()) << common.size() << " tasks kept their id";
}

TEST(CampaignExpansion, DischargeOnlyChangesKeepTheFills) {
    const CampaignPlan a = plan_campaign(small_campaign());
    const json changes[] = {
        json{{"discharge_runs", {{"time", {{"max_time", 12.0}}}}}},
        json{{"discharge_runs", {{"discharge", {{"clog_time", 2.0}}}}}},
        json{{"base", {{"discharge", {{"clog_time", 2.0}}}}}},  // a fill never reads it
        json{{"analysis", {{"flow_rate", {{"min_exits", 10}}}}}},
    };
    for (const json& change : changes) {
        json file = small_campaign();
        file.merge_patch(change);
        const CampaignPlan b = plan_campaign(file);
        EXPECT_EQ(ids_of(a, db::TaskKind::fill), ids_of(b, db::TaskKind::fill)) << change.dump();
        const auto da = ids_of(a, db::TaskKind::discharge), db_ = ids_of(b, db::TaskKind::discharge);
        std::vector<std::string> common;
        std::set_intersection(da.begin(), da.end(), db_.begin(), db_.end(), std::back_inserter(common));
        EXPECT_TRUE(common.empty()) << change.dump();
    }
    // And a fill-only change renames the fills and, through them, every discharge.
    json fill_change = small_campaign();
    fill_change["fill_runs"] = {{"fill", {{"settle_energy_ratio", 2e-4}}}};
    const CampaignPlan c = plan_campaign(fill_change);
    const auto ia = ids_of(a), ic = ids_of(c);
    std::vector<std::string> common;
    std::set_intersection(ia.begin(), ia.end(), ic.begin(), ic.end(), std::back_inserter(common));
    EXPECT_TRUE(common.empty());
}

TEST(CampaignExpansion, ShapeOverridesApplyToTheirShapeOnly) {
    json file = small_campaign();
    file["shapes"][1]["particles"]["count"] = 250;
    file["shapes"][1]["discharge_runs"] = {{"time", {{"max_time", 7.0}}}};
    file["shapes"][1]["matrix"] = {{"orifice_mm", {60}}};
    const CampaignPlan plan = plan_campaign(file);
    EXPECT_EQ(plan.fills, 2);
    EXPECT_EQ(plan.discharges, 2 * 2 + 1 * 2);
    for (const auto& t : plan.tasks) {
        const json& run = t.params["run"];
        EXPECT_EQ(run["particles"]["count"].get<int>(), t.point.shape == "rod" ? 250 : 100);
        if (t.kind == db::TaskKind::discharge) {
            EXPECT_EQ(run["time"]["max_time"].get<double>(), t.point.shape == "rod" ? 7.0 : 30.0);
            if (t.point.shape == "rod") EXPECT_EQ(t.point.orifice_mm, 60.0);
        }
    }
}

// The paper's matrix is not a rectangle: a list of blocks is their union, a point two blocks
// share is one run with the id it has in a single-block file, and the blocks' order is the
// order of the runs.
TEST(CampaignExpansion, MatrixBlocksAreTheUnionOfTheirRectangles) {
    json file = small_campaign();
    file["matrix"] = json::parse(R"([
      {"orifice_mm": [30, 40], "rotation_hz": [0], "seeds": [1]},
      {"orifice_mm": [40], "rotation_hz": [0, 0.5], "seeds": [1, 2]}
    ])");
    const CampaignPlan plan = plan_campaign(file);
    // Seed 1: (30, 0), (40, 0), (40, 0.5); seed 2: (40, 0), (40, 0.5); for each of 2 shapes.
    EXPECT_EQ(plan.fills, 2 * 2);
    EXPECT_EQ(plan.discharges, 2 * (3 + 2));
    EXPECT_EQ(ids_of(plan).size(), plan.tasks.size()) << "a shared point is one run";
    std::vector<std::pair<double, double>> seed1_sphere;
    for (const auto& t : plan.tasks)
        if (t.kind == db::TaskKind::discharge && t.point.shape == "sphere" && t.point.seed == 1)
            seed1_sphere.emplace_back(t.point.orifice_mm, t.point.rotation_hz);
    EXPECT_EQ(seed1_sphere, (std::vector<std::pair<double, double>>{{30, 0}, {40, 0}, {40, 0.5}}));

    // The same runs as the rectangle that contains them: the ids do not depend on the blocks.
    const auto rectangle = ids_of(plan_campaign(small_campaign()), db::TaskKind::discharge);
    for (const auto& t : plan.tasks)
        if (t.kind == db::TaskKind::discharge && t.point.seed == 1) EXPECT_TRUE(rectangle.count(t.id));
    // (30, 0.5) is in the rectangle and in no block.
    EXPECT_EQ(ids_of(plan, db::TaskKind::discharge).size() - 2 * 2, rectangle.size() - 2);
}

// A block may carry run parameters of its own (over the shape's discharge_runs): its points are
// other runs where it shares them with a block of other parameters, one run where not.
TEST(CampaignExpansion, ABlocksOwnRunParametersMakeOtherRunsOfItsPoints) {
    json file = small_campaign();
    file["matrix"] = json::parse(R"([
      {"orifice_mm": [30, 40], "rotation_hz": [0], "seeds": [1]},
      {"orifice_mm": [40], "rotation_hz": [0, 0.5], "seeds": [1],
       "discharge_runs": {"time": {"snapshot_interval": 0}}},
      {"orifice_mm": [40], "rotation_hz": [0.5], "seeds": [1],
       "discharge_runs": {"time": {"snapshot_interval": 0}}}
    ])");
    const CampaignPlan plan = plan_campaign(file);
    // Per shape: (30, 0) and (40, 0) of block 0; (40, 0) and (40, 0.5) of blocks 1 and 2.
    EXPECT_EQ(plan.discharges, 2 * 4);
    EXPECT_EQ(ids_of(plan).size(), plan.tasks.size());
    int without_snapshots = 0, at_40_0 = 0;
    for (const auto& t : plan.tasks) {
        if (t.kind != db::TaskKind::discharge) continue;
        const bool none = t.params["run"]["time"]["snapshot_interval"].get<double>() == 0.0;
        without_snapshots += none;
        if (t.point.shape == "sphere" && t.point.orifice_mm == 40 && t.point.rotation_hz == 0) ++at_40_0;
        if (t.point.orifice_mm == 30) EXPECT_FALSE(none) << "block 0 keeps the campaign's snapshots";
    }
    EXPECT_EQ(without_snapshots, 2 * 2);
    EXPECT_EQ(at_40_0, 2) << "(40, 0) with and without snapshots are two runs";
    // The rectangle's ids are kept for block 0.
    const auto rectangle = ids_of(plan_campaign(small_campaign()), db::TaskKind::discharge);
    for (const auto& t : plan.tasks)
        if (t.kind == db::TaskKind::discharge && t.params["run"]["time"]["snapshot_interval"].get<double>() != 0.0)
            EXPECT_TRUE(rectangle.count(t.id));

    // A block's run parameters are checked as a discharge_runs fragment, named by the block.
    file["matrix"][1]["discharge_runs"] = {{"particles", {{"count", 5}}}};
    try {
        plan_campaign(file);
        FAIL() << "a block that sets particles was accepted";
    } catch (const CampaignError& e) {
        EXPECT_NE(std::string(e.what()).find("matrix[1].discharge_runs"), std::string::npos) << e.what();
    }
    file["matrix"][1]["discharge_runs"] = {{"time", {{"dt", 1.0}}}};
    try {
        plan_campaign(file);
        FAIL() << "a block with a bad time step was accepted";
    } catch (const CampaignError& e) {
        EXPECT_NE(std::string(e.what()).find("'matrix[1].discharge_runs.time.dt'"), std::string::npos) << e.what();
    }
}

TEST(CampaignExpansion, ABlockOfAListGivesEveryKeyAndNamesItsField) {
    json file = small_campaign();
    file["matrix"] = json::parse(R"([{"orifice_mm": [30], "rotation_hz": [0], "seeds": [1]},
                                     {"orifice_mm": [40, -2], "seeds": [1]}])");
    try {
        plan_campaign(file);
        FAIL() << "a bad block was accepted";
    } catch (const CampaignError& e) {
        const std::string all = e.what();
        EXPECT_NE(all.find("'matrix[1].rotation_hz' is required"), std::string::npos) << all;
        EXPECT_NE(all.find("'matrix[1].orifice_mm[1]' = -2: must be > 0"), std::string::npos) << all;
    }
    file["matrix"] = json::array();
    EXPECT_THROW(plan_campaign(file), CampaignError);
    // A shape's partial matrix needs a single-block campaign matrix to take the rest from.
    file["matrix"] = json::parse(R"([{"orifice_mm": [30], "rotation_hz": [0], "seeds": [1]},
                                     {"orifice_mm": [40], "rotation_hz": [0.5], "seeds": [1]}])");
    file["shapes"][1]["matrix"] = {{"orifice_mm", {60}}};
    try {
        plan_campaign(file);
        FAIL() << "a shape's partial matrix over a list of blocks was accepted";
    } catch (const CampaignError& e) {
        EXPECT_NE(std::string(e.what()).find("'shapes[1].matrix.rotation_hz' is required"), std::string::npos)
            << e.what();
    }
}

// A stop on precision measures Q as the analysis does: same window, blocks and clog rule.
TEST(CampaignExpansion, APrecisionStopMustUseTheAnalysisWindow) {
    json file = small_campaign();
    file["discharge_runs"] = {{"discharge", {{"precision", {{"relative_error", 0.03}}}}}};
    const CampaignPlan plan = plan_campaign(file);
    for (const auto& t : plan.tasks)
        if (t.kind == db::TaskKind::discharge)
            EXPECT_EQ(t.params["run"]["discharge"]["precision"]["relative_error"], 0.03);
    file["discharge_runs"]["discharge"]["precision"]["blocks"] = 10;
    try {
        plan_campaign(file);
        FAIL() << "a precision stop over other blocks than the analysis's was accepted";
    } catch (const CampaignError& e) {
        EXPECT_NE(std::string(e.what()).find("'discharge.precision.blocks' = 10"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("'analysis.flow_rate.blocks' = 20"), std::string::npos) << e.what();
    }
}

// The ids of a campaign file are those that an earlier build gave it: results/paper/campaign.db
// was made before the stop on precision existed, and its tasks must still be the file's.
TEST(CampaignExpansion, IdsEqualThoseOfTheCommittedPaperCampaign) {
    TempDir tmp;
    fs::copy_file(fs::path(SILO_SOURCE_DIR) / "results/paper/campaign.db", tmp / "campaign.db");
    std::set<std::string> stored;
    for (const db::Task& t : db::CampaignDb::open(tmp / "campaign.db").tasks()) stored.insert(t.id);
    EXPECT_EQ(ids_of(load_campaign_file(kConfigs / "paper-campaign.json")), stored);
}

TEST(CampaignExpansion, DischargeConfigPointsAtItsFillRelativeToTheTaskDirectory) {
    const CampaignPlan plan = plan_campaign(small_campaign());
    for (const auto& spec : plan.tasks) {
        db::Task task;
        static_cast<db::TaskSpec&>(task) = spec;
        const json config = simulate_config_of(task);
        if (spec.kind == db::TaskKind::fill) {
            EXPECT_EQ(config["discharge"]["initial_state"], "");
            EXPECT_EQ(config["protocol"], "fill");
        } else {
            EXPECT_EQ(config["discharge"]["initial_state"], "../" + *spec.depends_on + "/run/final_state.ckpt");
            EXPECT_EQ(config["protocol"], "discharge");
        }
    }
}

// init --prune replaces the runs not made yet: tasks the file no longer makes are removed if they
// never started; a finished one, and a fill that a remaining task needs, stay.
TEST(CampaignInit, PruneRemovesOnlyTasksThatNeverStarted) {
    TempDir tmp;
    const fs::path dir = tmp / "campaign";
    test::write_file(tmp / "a.json", small_campaign().dump());
    init_campaign(tmp / "a.json", dir);
    std::string done_id;
    {
        db::CampaignDb db = db::CampaignDb::open(layout::database(dir));
        for (int k = 0; k < 3; ++k) {  // two fills, then the first discharge
            const auto task = db.claim_next("test:1:1:w0");
            ASSERT_TRUE(task);
            ASSERT_TRUE(db.complete(task->id, "test:1:1:w0", {}));
            done_id = task->id;
        }
        ASSERT_EQ(db.task(done_id)->kind, db::TaskKind::discharge);
    }
    // The same points with another clog time: every discharge is another run.
    json changed = small_campaign();
    changed["discharge_runs"] = {{"discharge", {{"clog_time", 7.0}}}};
    test::write_file(tmp / "b.json", changed.dump());

    const InitReport kept = init_campaign(tmp / "b.json", dir);  // without --prune: all kept
    EXPECT_EQ(kept.pruned, 0);
    EXPECT_EQ(kept.not_in_file, 2 * 2 * 2);

    const InitReport pruned = init_campaign(tmp / "b.json", dir, true);
    EXPECT_EQ(pruned.pruned, 2 * 2 * 2 - 1) << "every old discharge but the finished one";
    EXPECT_EQ(pruned.not_in_file, 1);
    db::CampaignDb db = db::CampaignDb::open(layout::database(dir));
    EXPECT_EQ(db.task(done_id)->state, db::TaskState::done);
    std::set<std::string> in_db;
    for (const db::Task& t : db.tasks()) in_db.insert(t.id);
    for (const std::string& id : ids_of(plan_campaign(changed))) EXPECT_TRUE(in_db.count(id));
    EXPECT_EQ(in_db.size(), ids_of(plan_campaign(changed)).size() + 1);
}

TEST(CampaignInit, AddingValuesAddsOnlyTheNewTasksAndKeepsFinishedOnes) {
    TempDir tmp;
    const fs::path dir = tmp / "campaign";
    test::write_file(tmp / "a.json", small_campaign().dump());
    const InitReport first = init_campaign(tmp / "a.json", dir);
    EXPECT_TRUE(first.created);
    EXPECT_EQ(first.added, 2 + 2 * 2 * 2);

    // Finish one task by hand, as a worker would.
    std::string done_id;
    {
        db::CampaignDb db = db::CampaignDb::open(layout::database(dir));
        const auto task = db.claim_next("test:1:1:w0");
        ASSERT_TRUE(task);
        ASSERT_TRUE(db.complete(task->id, "test:1:1:w0", {}));
        done_id = task->id;
    }
    // Same file again: nothing new.
    EXPECT_EQ(init_campaign(tmp / "a.json", dir).added, 0);

    json more = small_campaign();
    more["matrix"]["orifice_mm"].push_back(50);
    more["matrix"]["rotation_hz"].push_back(1.0);
    more["matrix"]["seeds"].push_back(2);
    test::write_file(tmp / "b.json", more.dump());
    const InitReport second = init_campaign(tmp / "b.json", dir);
    EXPECT_FALSE(second.created);
    const int total = 2 * 2 + 2 * 3 * 3 * 2;  // 2 shapes x 2 seeds fills; 2 x 3 D x 3 f x 2 seeds
    EXPECT_EQ(second.fills + second.discharges, total);
    EXPECT_EQ(second.added, total - first.added);
    EXPECT_EQ(second.already_done, 1);
    EXPECT_EQ(second.not_in_file, 0);

    db::CampaignDb db = db::CampaignDb::open(layout::database(dir));
    EXPECT_EQ(db.task(done_id)->state, db::TaskState::done) << "a finished task is kept as it is";
    const auto a_ids = ids_of(plan_campaign(small_campaign()));
    for (const db::Task& t : db.tasks()) {
        if (a_ids.count(t.id)) continue;
        // Only runs with a new value are new.
        const bool is_discharge = t.kind == db::TaskKind::discharge;
        const bool new_value = t.point.seed == 2 || (is_discharge && t.point.orifice_mm == 50) ||
                               (is_discharge && t.point.rotation_hz == 1.0);
        EXPECT_TRUE(new_value) << t.params["label"];
    }
    EXPECT_EQ(db.tasks().size(), static_cast<std::size_t>(total));
    EXPECT_TRUE(fs::exists(layout::campaign_copy(dir)));
}

TEST(CampaignInit, AChangedBaseParameterAddsNewTasksBesideTheOldOnes) {
    TempDir tmp;
    const fs::path dir = tmp / "campaign";
    test::write_file(tmp / "a.json", small_campaign().dump());
    const int n = init_campaign(tmp / "a.json", dir).added;
    json changed = small_campaign();
    changed["base"]["particles"]["density"] = 700;
    test::write_file(tmp / "b.json", changed.dump());
    const InitReport r = init_campaign(tmp / "b.json", dir);
    EXPECT_EQ(r.added, n) << "every task is new: none of the old results is reused";
    EXPECT_EQ(r.not_in_file, n);
}

TEST(CampaignInit, RefusesADirectoryThatIsNotACampaign) {
    TempDir tmp;
    test::write_file(tmp / "a.json", small_campaign().dump());
    fs::create_directories(tmp / "busy");
    test::write_file(tmp / "busy" / "something", "x");
    EXPECT_THROW(init_campaign(tmp / "a.json", tmp / "busy"), std::runtime_error);
    EXPECT_FALSE(fs::exists(tmp / "busy" / "campaign.db"));
}

// The paper's instants for the field maps: stored with each task's analysis options, read back
// as given; without them the stored options stay as before (no "times" key).
TEST(CampaignAnalysis, FieldTimesAreKeptAndAbsentByDefault) {
    json file = small_campaign();
    file["analysis"] = {{"fields", {{"times", {0.5, 2.0, 4.0}}, {"half_width", 0.5}}}};
    const CampaignPlan with = plan_campaign(file);
    const CampaignPlan without = plan_campaign(small_campaign());
    bool seen = false;
    for (const auto& t : with.tasks) {
        if (t.kind != db::TaskKind::discharge) continue;
        const AnalysisOptions a = analysis_options_from_json(t.params.at("analysis"));
        EXPECT_EQ(a.fields.times, (std::vector<double>{0.5, 2.0, 4.0}));
        seen = true;
    }
    EXPECT_TRUE(seen);
    for (const auto& t : without.tasks)
        if (t.kind == db::TaskKind::discharge) EXPECT_FALSE(t.params.at("analysis").at("fields").contains("times"));
}

// ---- Bad campaign files -----------------------------------------------------------------------

struct BadFile {
    const char* name;
    json patch;                         // JSON patch applied to small_campaign()
    std::vector<std::string> expected;  // substrings of the error
    const char* raw = nullptr;          // the file's text instead (malformed JSON)
};

std::ostream& operator<<(std::ostream& out, const BadFile& b) { return out << b.name; }

class BadCampaignFile : public ::testing::TestWithParam<BadFile> {};

TEST_P(BadCampaignFile, NamesTheFieldAndCreatesNothing) {
    const BadFile& bad = GetParam();
    TempDir tmp;
    const fs::path file = tmp / "campaign.json";
    test::write_file(file, bad.raw ? std::string(bad.raw) : patched(small_campaign(), bad.patch).dump(2));
    const fs::path dir = tmp / "dir";
    try {
        init_campaign(file, dir);
        FAIL() << "accepted a bad file";
    } catch (const CampaignError& e) {
        const std::string message = e.what();
        for (const auto& want : bad.expected) EXPECT_NE(message.find(want), std::string::npos) << message;
        EXPECT_EQ(message.rfind("campaign: ", 0), 0u) << message;
        std::cout << "  " << bad.name << ": " << message << "\n";
    }
    EXPECT_FALSE(fs::exists(dir)) << "nothing may be created for a bad file";
}

json op(const char* what, const char* path, json value = nullptr) {
    json o = {{"op", what}, {"path", path}};
    if (std::string(what) != "remove") o["value"] = std::move(value);
    return json::array({o});
}

// `count` numbers from `first` in steps of `step`: a long list of a matrix.
json numbers(double first, int count, double step = 1) {
    json list = json::array();
    for (int k = 0; k < count; ++k) list.push_back(first + k * step);
    return list;
}
json seeds(int count) {
    json list = json::array();
    for (int k = 0; k < count; ++k) list.push_back(k);
    return list;
}

INSTANTIATE_TEST_SUITE_P(
    CampaignFileMistakes, BadCampaignFile,
    ::testing::Values(
        BadFile{
            "negative_orifice", op("add", "/matrix/orifice_mm/-", -5), {"'matrix.orifice_mm[2]' = -5: must be > 0"}},
        BadFile{"orifice_wider_than_silo",
                op("add", "/matrix/orifice_mm/-", 150),
                {"'matrix.orifice_mm[2]' = 150", "must be smaller than silo.diameter"}},
        BadFile{"typo_in_base",
                op("add", "/base/time", {{"max_tme", 5}}),
                {"'base.time.max_tme'", "unknown key", "max_time"}},
        BadFile{"misspelt_top_level_key",
                json::array({{{"op", "move"}, {"from", "/shapes"}, {"path", "/shape"}}}),
                {"unknown key 'shape'", "'shapes' is required"}},
        BadFile{"fractional_seed",
                op("replace", "/matrix/seeds", {1, 2.5}),
                {"'matrix.seeds[1]' = 2.5: must be an integer in [0, 9223372036854775807]"}},
        BadFile{"duplicate_rotation",
                op("add", "/matrix/rotation_hz/-", 0.5),
                {"'matrix.rotation_hz[2]' = 0.5: appears twice"}},
        BadFile{"negative_rotation",
                op("replace", "/matrix/rotation_hz/0", -0.16),
                {"'matrix.rotation_hz[0]' = -0.16: must be >= 0"}},
        BadFile{"duplicate_shape_label",
                op("replace", "/shapes/1/label", "sphere"),
                {"'shapes[1].label' = \"sphere\"", "same label"}},
        BadFile{"orifice_set_in_base",
                op("add", "/base/silo/orifice_diameter", 0.03),
                {"'base.silo.orifice_diameter' must not be set", "matrix.orifice_mm"}},
        BadFile{"particles_in_discharge_runs",
                op("add", "/discharge_runs", {{"particles", {{"count", 50}}}}),
                {"'discharge_runs.particles' must not be set"}},
        BadFile{"time_step_too_large",
                op("add", "/base/time", {{"dt", 1e-3}}),
                {"'base.time.dt'", "tenth of the contact time"}},
        BadFile{"negative_count_in_shape",
                op("add", "/shapes/1/particles/count", -10),
                {"'shapes[1].particles.count'", "shape 'rod'", "must be an integer in [1, 1000000000]"}},
        BadFile{"unknown_particle_shape",
                op("replace", "/shapes/0/particles/shape", "cube"),
                {"'shapes[0].particles.shape'", "\"sphere\", \"spherocylinder\""}},
        BadFile{"count_as_text",
                op("replace", "/base/particles/count", "100"),
                {"'base.particles.count'", "must be an integer"}},
        BadFile{"silo_narrower_than_two_rods",
                op("replace", "/base/silo/diameter", 0.035),
                {"'base.silo.diameter'", "twice the particle length"}},
        BadFile{"missing_matrix", op("remove", "/matrix"), {"'matrix' is required"}},
        BadFile{"missing_name", op("remove", "/name"), {"'name' is required"}},
        BadFile{"window_fractions_inverted",
                op("add", "/analysis", {{"flow_rate", {{"start_mass_fraction", 0.7}}}}),
                {"'analysis.flow_rate.start_mass_fraction' = 0.7: must be below"}},
        BadFile{"field_times_decreasing",
                op("add", "/analysis", {{"fields", {{"times", {2.0, 0.5}}}}}),
                {"'analysis.fields.times' = [2.0,0.5]", "increasing"}},
        BadFile{"field_times_negative",
                op("add", "/analysis", {{"fields", {{"times", {-1.0}}}}}),
                {"'analysis.fields.times'", ">= 0"}},
        BadFile{"field_times_not_a_list",
                op("add", "/analysis", {{"fields", {{"times", "0.5,2"}}}}),
                {"'analysis.fields.times'", "list"}},
        BadFile{"zero_max_attempts", op("add", "/max_attempts", 0), {"'max_attempts' = 0"}},
        BadFile{"no_shapes", op("replace", "/shapes", json::array()), {"'shapes' = []"}},
        BadFile{"matrix_block_unknown_key",
                op("add", "/matrix/orifice", json::array({30})),
                {"'matrix.orifice'", "unknown key"}},
        BadFile{"matrix_block_of_a_list_unknown_key",
                op("replace", "/matrix",
                   json::array({{{"orifice_mm", {30}}, {"rotation_hz", {0}}, {"seeds", {1}}, {"seed", 2}}})),
                {"'matrix[0].seed'", "unknown key"}},
        BadFile{"matrix_empty_seeds",
                op("replace", "/matrix/seeds", json::array()),
                {"'matrix.seeds' = []", "non-empty array"}},
        BadFile{"matrix_orifices_as_text",
                op("replace", "/matrix/orifice_mm", "30, 40"),
                {"'matrix.orifice_mm'", "non-empty array of numbers"}},
        BadFile{"matrix_rotation_as_text",
                op("replace", "/matrix/rotation_hz", json::array({"0"})),
                {"'matrix.rotation_hz[0]' = \"0\": must be a number"}},
        BadFile{"matrix_duplicate_seed",
                op("replace", "/matrix/seeds", json::array({1, 1})),
                {"'matrix.seeds[1]' = 1: appears twice"}},
        BadFile{"matrix_no_blocks", op("replace", "/matrix", json::array()), {"'matrix' = []", "1 to 1000"}},
        BadFile{"matrix_block_not_an_object", op("replace", "/matrix", json::array({5})), {"'matrix[0]'"}},
        BadFile{"matrix_list_too_long",
                op("replace", "/matrix/seeds", seeds(1001)),
                {"'matrix.seeds' holds 1001 values, at most 1000"}},
        BadFile{"shape_matrix_list_too_long",
                op("add", "/shapes/0/matrix", {{"orifice_mm", numbers(1, 1001, 0.05)}}),
                {"'shapes[0].matrix.orifice_mm' holds 1001 values, at most 1000"}},
        // Two shapes of 1000 seeds and 51 discharges each: 104000 runs.
        BadFile{"matrix_expands_too_far",
                json::array({{{"op", "replace"}, {"path", "/matrix/seeds"}, {"value", seeds(1000)}},
                             {{"op", "replace"}, {"path", "/matrix/orifice_mm"}, {"value", numbers(20, 51, 0.5)}},
                             {{"op", "replace"}, {"path", "/matrix/rotation_hz"}, {"value", {0}}}}),
                {"'matrix'", "expands to 104000 runs over 2 shapes, at most 100000"}},
        BadFile{"malformed_json", nullptr, {"is not valid JSON"}, "{\"name\": \"x\", \"matrix\": {"}),
    [](const ::testing::TestParamInfo<BadFile>& info) { return std::string(info.param.name); });

TEST(CampaignBadFiles, EveryProblemIsReportedAtOnce) {
    json file = small_campaign();
    file["matrix"]["orifice_mm"] = {30, -1};
    file["matrix"]["seeds"] = {1.5};
    file["shapes"][0]["colour"] = "red";
    file["max_attempts"] = -1;
    try {
        plan_campaign(file);
        FAIL();
    } catch (const CampaignError& e) {
        EXPECT_EQ(e.problems().size(), 4u) << e.what();
    }
}

}  // namespace
}  // namespace silo::campaign
