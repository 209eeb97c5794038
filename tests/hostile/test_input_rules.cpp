// The rules behind the hostile-input cases, each with inputs it accepts and inputs it refuses:
// names, printable(), the strict JSON reader, the Slurm script of a campaign whose stored name
// predates the name rule, foreign and empty database files, and changed artifacts.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "../common/temp_dir.hpp"
#include "campaign/campaign_file.hpp"
#include "campaign/integrity.hpp"
#include "campaign/layout.hpp"
#include "campaign/slurm.hpp"
#include "db/campaign_db.hpp"
#include "engine/core/json_input.hpp"
#include "engine/core/names.hpp"

namespace {

using nlohmann::json;
using silo::NameRule;
using silo::test::TempDir;
namespace fs = std::filesystem;

TEST(Names, ComponentsAreSafeFileNames) {
    for (const char* ok : {"a", "tiny", "paper-slice", "rods_3.3", "A1", "9lives"})
        EXPECT_FALSE(silo::name_problem(ok, NameRule::component)) << ok;
    for (const char* bad : {"", ".", "..", ".hidden", "-rf", "a/b", "../victim", "/abs", "a b", "a\nb", "a$b",
                            "a'b", "a\"b", "a`b", "a;b", "\x1b[31m", "caf\xc3\xa9", "a\\b"})
        EXPECT_TRUE(silo::name_problem(bad, NameRule::component)) << bad;
    EXPECT_FALSE(silo::name_problem(std::string(silo::kMaxNameLength, 'a'), NameRule::component));
    EXPECT_TRUE(silo::name_problem(std::string(silo::kMaxNameLength + 1, 'a'), NameRule::component));
}

TEST(Names, LabelsAreComponentsJoinedBySlashes) {
    for (const char* ok : {"run", "rods-3.3/D60/f0.5/s1", "sphere/fill/s18446744073709551615"})
        EXPECT_FALSE(silo::name_problem(ok, NameRule::label)) << ok;
    for (const char* bad : {"", "/abs", "a/", "a//b", "a/../b", "../a", "a/./b", "a/b c", "a/\x1b"})
        EXPECT_TRUE(silo::name_problem(bad, NameRule::label)) << bad;
    EXPECT_TRUE(silo::name_problem(std::string(silo::kMaxLabelLength + 1, 'a'), NameRule::label));
}

TEST(Printable, EscapesControlsAndBadUtf8AndKeepsTheRest) {
    EXPECT_EQ(silo::printable("plain text, 1.5 m"), "plain text, 1.5 m");
    EXPECT_EQ(silo::printable("\x1b[31mred"), "\\x1b[31mred");
    EXPECT_EQ(silo::printable("a\nb\r\t\x7f"), "a\\x0ab\\x0d\\x09\\x7f");
    EXPECT_EQ(silo::printable("caf\xc3\xa9 \xe2\x86\x92"), "caf\xc3\xa9 \xe2\x86\x92");  // valid UTF-8 stays
    EXPECT_EQ(silo::printable("\xc2\x9b" "31m"), "\\xc2\\x9b31m");                       // C1 CSI
    EXPECT_EQ(silo::printable("\xff\xc3"), "\\xff\\xc3");                                 // invalid, truncated
    EXPECT_EQ(silo::printable(std::string(50, 'x'), 10), std::string(10, 'x') + "...");
}

std::string json_error(const std::string& text) {
    try {
        silo::parse_json_strictly(text);
    } catch (const silo::JsonInputError& e) {
        return e.what();
    }
    return "";
}

TEST(StrictJson, AcceptsOrdinaryJson) {
    const json j = silo::parse_json_strictly(R"( {"a": [1, 2.5, -3, 0.0, 0e7, 1e-300, "x", null, true, {}], "b": {"c": []}} )");
    EXPECT_EQ(j["a"].size(), 10u);
    EXPECT_EQ(j["a"][0].get<int>(), 1);
    EXPECT_EQ(j["b"]["c"], json::array());
    std::string deep = std::string(silo::kMaxJsonDepth, '[') + std::string(silo::kMaxJsonDepth, ']');
    EXPECT_EQ(json_error(deep), "");
}

TEST(StrictJson, RefusesWhatTheStreamReaderLetPass) {
    const std::string too_deep = std::string(silo::kMaxJsonDepth + 1, '[') + std::string(silo::kMaxJsonDepth + 1, ']');
    EXPECT_NE(json_error(too_deep).find("nested deeper than 64"), std::string::npos);
    EXPECT_NE(json_error(std::string(200000, '[')).find("nested deeper"), std::string::npos);
    EXPECT_NE(json_error(R"({"a": 1} x)").find("end of input"), std::string::npos);
    EXPECT_NE(json_error(R"({"a": 1}{"a": 2})").find("end of input"), std::string::npos);
    EXPECT_EQ(json_error(R"({"a": {"b": 1, "b": 2}})"), "duplicate key 'a.b' (each key may appear once in an object)");
    EXPECT_EQ(json_error(R"({"b": 1, "a": {"b": 2}})"), "");  // the same key in another object is fine
}

TEST(StrictJson, NumbersOutOfRangeNameTheirPlace) {
    EXPECT_EQ(json_error(R"({"t": {"dt": 1e-400}})"), "'t.dt' = 1e-400: out of range (so small that it reads as 0)");
    EXPECT_EQ(json_error(R"({"t": [1, 2, 1e400]})"), "'t[2]' = 1e400: out of range (numbers must be below about 1.8e308)");
    EXPECT_EQ(json_error(R"([{"a": 1}, {"b": 1e999}])"), "'[1].b' = 1e999: out of range (numbers must be below about 1.8e308)");
    const std::string long_number = "1" + std::string(400, '0');
    const std::string message = json_error("{\"n\": " + long_number + "}");
    EXPECT_NE(message.find("(401 characters)"), std::string::npos) << message;
    EXPECT_LT(message.size(), 120u) << message;
    EXPECT_EQ(json_error("[0.0000000000000000000000000001, 0e-999]"), "");  // small, or really zero
}

TEST(SlurmScript, AStoredNameFromBeforeTheRuleCannotInjectALine) {
    TempDir dir("silo_hostile");
    const fs::path campaign = dir.path() / "camp";
    std::ofstream(dir / "c.json") << R"({"name": "tiny", "base": {"particles": {"count": 60}, "silo": {"diameter": 0.04}},
      "shapes": [{"label": "sphere", "particles": {"shape": "sphere", "diameter": 0.0099}}],
      "matrix": {"orifice_mm": [30], "rotation_hz": [0], "seeds": [1]}})";
    silo::campaign::load_campaign_file(dir / "c.json");
    {
        fs::create_directories(campaign);
        silo::db::CampaignDb db = silo::db::CampaignDb::open(silo::campaign::layout::database(campaign));
        db.upsert_tasks(silo::campaign::load_campaign_file(dir / "c.json").tasks);
        db.set_campaign({"x\nrm -rf ~ #$(id)`id`", json::object(), "old", "host", {}, {}});
    }
    silo::campaign::slurm::SubmitOptions o;
    o.campaign_dir = campaign;
    o.dry_run = true;
    o.max_array_size = 10;
    o.silo_executable = "/usr/bin/silo";
    std::ostringstream out, err;
    EXPECT_EQ(silo::campaign::slurm::submit(o, out, err), 0) << err.str();
    std::istringstream script(out.str());
    std::string line;
    int comments = 0;
    while (std::getline(script, line)) {
        EXPECT_NE(line.rfind("rm ", 0), 0u) << line;
        EXPECT_EQ(line.find("$(id)"), std::string::npos) << line;
        EXPECT_EQ(line.find("`id`"), std::string::npos) << line;
        comments += line.rfind("# silo campaign x_rm_-rf", 0) == 0;
    }
    EXPECT_GE(comments, 1) << out.str();
}

TEST(DatabaseFiles, EmptyAndForeignFilesAreRefusedAndLeftAlone) {
    TempDir dir("silo_hostile");
    const fs::path empty = dir / "empty.db";
    std::ofstream(empty).close();
    EXPECT_THROW(silo::campaign::require_sound_database(empty), std::runtime_error);
    EXPECT_EQ(fs::file_size(empty), 0u);

    const fs::path text = dir / "text.db";
    std::ofstream(text) << "a spreadsheet, say";
    EXPECT_THROW(silo::campaign::require_sound_database(text), std::runtime_error);

    // Another program's SQLite database: no campaign tables are added to it.
    const fs::path foreign = dir / "foreign.db";
    {
        silo::db::Connection c = silo::db::Connection::open(foreign);
        c.exec("CREATE TABLE photos (id INTEGER PRIMARY KEY, file TEXT)");
    }
    EXPECT_THROW(silo::db::CampaignDb::open(foreign), silo::db::SqliteError);
    silo::db::Connection c = silo::db::Connection::open(foreign);
    silo::db::Statement q = c.prepare("SELECT COUNT(*) FROM sqlite_master");
    q.step();
    EXPECT_EQ(q.get<int64_t>(0), 1);

    // A new file and a campaign's own file are fine.
    silo::db::CampaignDb::open(dir / "new.db");
    EXPECT_NO_THROW(silo::campaign::require_sound_database(dir / "new.db"));
}

TEST(Artifacts, AChangeAfterRecordingIsFound) {
    TempDir dir("silo_hostile");
    fs::create_directories(dir / "tasks/t1/run");
    std::ofstream(dir / "tasks/t1/run/cg_fields.h5") << "fields as recorded";
    std::ofstream(dir / "tasks/t1/run/result.json") << "{}";
    silo::db::CampaignDb db = silo::db::CampaignDb::open(dir / "campaign.db");
    silo::db::TaskSpec spec;
    spec.id = "t1";
    spec.kind = silo::db::TaskKind::fill;
    db.upsert_tasks({spec});
    ASSERT_TRUE(db.claim_next("w"));
    silo::db::TaskOutput output;
    output.artifacts = {silo::db::describe_artifact("cg_fields", dir.path(), "tasks/t1/run/cg_fields.h5"),
                        silo::db::describe_artifact("result", dir.path(), "tasks/t1/run/result.json")};
    ASSERT_TRUE(db.complete("t1", "w", output));

    silo::campaign::ArtifactCheck check = silo::campaign::check_artifacts(dir.path(), db);
    EXPECT_EQ(check.checked, 2);
    EXPECT_TRUE(check.changed.empty());

    std::ofstream(dir / "tasks/t1/run/cg_fields.h5") << "fields of a rerun!";  // the same size
    check = silo::campaign::check_artifacts(dir.path(), db);
    ASSERT_EQ(check.changed.size(), 1u);
    EXPECT_NE(check.changed[0].find("cg_fields.h5"), std::string::npos);
    EXPECT_NE(check.changed[0].find("SHA-256"), std::string::npos);

    // A file that is gone is absent, not changed (a campaign packed without its outputs); `status
    // --check` still counts it as a problem.
    fs::remove(dir / "tasks/t1/run/result.json");
    check = silo::campaign::check_artifacts(dir.path(), db);
    EXPECT_EQ(check.changed.size(), 1u);
    ASSERT_EQ(check.absent.size(), 1u);
    EXPECT_NE(check.absent[0].find("result.json"), std::string::npos);

    std::ostringstream out;
    EXPECT_THROW(silo::campaign::check_campaign(dir.path(), out), std::runtime_error);
}

}  // namespace
