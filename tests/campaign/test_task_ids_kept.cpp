// Task ids are the identity of finished work (campaign_file.hpp, task_id_of): a campaign file
// that does not use a newer key must keep the ids it had, or a campaign grown with an older
// build would run its tasks again.
//  - configs/paper-slice.json expands to exactly the ids recorded in results/paper-slice's
//    database, which an earlier build wrote (an independent record, not this build's output);
//  - opting in to the in-run analysis (analysis.in_run) gives the discharges new ids and their
//    run configs the analysis block, and leaves the fills' ids alone; "enabled": false is the
//    same as leaving the key out.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>

#include "campaign/campaign_file.hpp"
#include "db/campaign_db.hpp"
#include "tests/common/temp_dir.hpp"

namespace silo::campaign {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

const fs::path kSource = fs::path(SILO_SOURCE_DIR);

json read(const fs::path& path) {
    std::ifstream in(path);
    return json::parse(in);
}

std::set<std::string> ids(const CampaignPlan& plan, db::TaskKind kind) {
    std::set<std::string> out;
    for (const db::TaskSpec& t : plan.tasks)
        if (t.kind == kind) out.insert(t.id);
    return out;
}

TEST(TaskIds, PaperSliceExpandsToTheIdsItsDatabaseRecords) {
    const fs::path recorded = kSource / "results/paper-slice/campaign.db";
    ASSERT_TRUE(fs::exists(recorded));
    test::TempDir tmp;
    const fs::path copy = tmp.sub("campaign.db");  // opening may migrate: never the record itself
    fs::copy_file(recorded, copy);
    std::set<std::string> stored;
    {
        db::CampaignDb database = db::CampaignDb::open(copy);
        for (const db::Task& t : database.tasks()) stored.insert(t.id);
    }
    ASSERT_EQ(stored.size(), 10u) << "2 fills and 8 discharges";

    const CampaignPlan plan = load_campaign_file(kSource / "configs/paper-slice.json");
    std::set<std::string> planned;
    for (const db::TaskSpec& t : plan.tasks) planned.insert(t.id);
    EXPECT_EQ(planned, stored);
}

TEST(TaskIds, InRunAnalysisIsOptInAndRenamesOnlyTheDischarges) {
    const json file = read(kSource / "configs/paper-slice.json");
    const CampaignPlan before = plan_campaign(file);

    json off = file;
    off["analysis"]["in_run"] = {{"enabled", false}};
    const CampaignPlan same = plan_campaign(off);
    EXPECT_EQ(ids(same, db::TaskKind::discharge), ids(before, db::TaskKind::discharge));

    json on = file;
    on["analysis"]["in_run"] = {{"interval", 0.05}};
    const CampaignPlan after = plan_campaign(on);
    EXPECT_EQ(ids(after, db::TaskKind::fill), ids(before, db::TaskKind::fill));
    const std::set<std::string> old_ids = ids(before, db::TaskKind::discharge);
    for (const db::TaskSpec& t : after.tasks) {
        if (t.kind != db::TaskKind::discharge) {
            EXPECT_FALSE(t.params.at("run").contains("analysis"));
            continue;
        }
        EXPECT_EQ(old_ids.count(t.id), 0u) << t.id << " kept its id with another analysis";
        const json& a = t.params.at("run").at("analysis");
        EXPECT_EQ(a.at("interval").get<double>(), 0.05);
        EXPECT_EQ(a.at("orifice").at("aeff_bins").get<int>(), file["analysis"]["orifice"]["aeff_bins"].get<int>());
        EXPECT_EQ(t.params.at("analysis").at("in_run").at("interval").get<double>(), 0.05);
        // The stored options read back with the in-run part.
        EXPECT_TRUE(analysis_options_from_json(t.params.at("analysis")).in_run.enabled);
    }

    json bad = file;
    bad["analysis"]["in_run"] = {{"interval", 0.0503}};  // not a multiple of the 1 ms samples
    try {
        plan_campaign(bad);
        ADD_FAILURE() << "an interval off the sample grid was accepted";
    } catch (const CampaignError& e) {
        EXPECT_NE(std::string(e.what()).find("analysis.interval"), std::string::npos) << e.what();
    }
    bad["analysis"]["in_run"] = {{"every", 1}};
    EXPECT_THROW(plan_campaign(bad), CampaignError);
}

}  // namespace
}  // namespace silo::campaign
