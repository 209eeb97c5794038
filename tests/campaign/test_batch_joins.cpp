// The join requests of a running batch (campaign/batch_joins.hpp) as the `silo simulate` child
// reads them: input from disk, so a request that names a path outside the child's working
// directory, is not JSON, or is not one of the runner's files is refused or ignored, and a
// sound one joins the batch and runs to its end (docs/security.md).
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "campaign/batch_joins.hpp"
#include "campaign_test_util.hpp"

namespace silo::campaign {
namespace {

using nlohmann::json;
using test::TempDir;
namespace fs = std::filesystem;

// Runs `silo ARGS` in `dir` (the child resolves a batch's paths against its working directory).
test::Ran run_in(const fs::path& dir, const std::vector<std::string>& args, const fs::path& log) {
    const fs::path here = fs::current_path();
    fs::current_path(dir);
    test::Ran r = test::run_silo(args, log);
    fs::current_path(here);
    return r;
}

TEST(BatchJoins, TheChildRefusesHostileRequestsIgnoresStrangeFilesAndTakesTheSoundOne) {
    TempDir tmp;
    const fs::path w = tmp / "w";
    const fs::path joins = w / "batches" / "b.joins";
    fs::create_directories(joins);
    json fill = {{"name", "fill"},
                 {"protocol", "fill"},
                 {"seed", 2},
                 {"particles", {{"shape", "sphere"}, {"diameter", 0.0099}, {"count", 60}}},
                 {"silo", {{"diameter", 0.05}}},
                 {"time", {{"dt", 1e-5}, {"max_time", 2.0}, {"snapshot_interval", 0}}}};
    test::write_file(w / "fill.json", fill.dump());
    ASSERT_EQ(run_in(w, {"simulate", "fill.json", "--out", "fill", "--threads", "1", "--quiet"}, tmp / "fill").code, 0);
    for (const char* name : {"d0", "d1"}) {
        json d = fill;
        d["name"] = name;
        d["protocol"] = "discharge";
        d["silo"]["orifice_diameter"] = 0.04;
        d["time"]["max_time"] = 0.1;
        d["discharge"] = {{"initial_state", "fill/final_state.ckpt"}};
        test::write_file(w / (std::string(name) + ".json"), d.dump());
    }
    test::write_file(w / "batches" / "b.json", json::array({{{"config", "../d0.json"}, {"out", "../runs/d0"}}}).dump());
    auto request = [&](const std::string& file, const std::string& text) { test::write_file(joins / file, text); };
    request("0.request.json", json{{"config", "../d1.json"}, {"out", "../../outside"}}.dump());
    request("1.request.json", "{\"config\": ");
    request("2.request.json", json{{"config", "/etc/hostname"}, {"out", "../runs/x"}}.dump());
    request("3.request.json", json{{"config", "../d1.json"}, {"out", "../runs/d1"}}.dump());
    // Not the runner's: a link to a sound request elsewhere, and a name of another form.
    test::write_file(w / "elsewhere.json", json{{"config", "../d1.json"}, {"out", "../runs/d4"}}.dump());
    fs::create_symlink(w / "elsewhere.json", joins / "4.request.json");
    request("x.request.json", json{{"config", "../d1.json"}, {"out", "../runs/d5"}}.dump());

    const test::Ran r = run_in(w, {"simulate", "--batch", "batches/b.json", "--join-dir", "batches/b.joins", "--batch-size",
                                   "4", "--threads", "1", "--quiet"},
                               tmp / "batch");
    EXPECT_EQ(r.code, 0) << r.err;
    auto answer = [&](int n) { return batch_joins::read_answer(joins, n); };
    for (int n : {0, 1, 2}) {
        SCOPED_TRACE(n);
        ASSERT_TRUE(answer(n));
        EXPECT_FALSE(answer(n)->joined);
    }
    EXPECT_NE(answer(0)->reason.find("outside the working directory"), std::string::npos) << answer(0)->reason;
    EXPECT_NE(answer(1)->reason.find("not valid JSON"), std::string::npos) << answer(1)->reason;
    EXPECT_NE(answer(2)->reason.find("outside the working directory"), std::string::npos) << answer(2)->reason;
    ASSERT_TRUE(answer(3));
    EXPECT_TRUE(answer(3)->joined) << answer(3)->reason;
    EXPECT_FALSE(answer(4));
    EXPECT_TRUE(fs::exists(joins / "x.request.json")) << "a file of another name is left alone";
    EXPECT_TRUE(fs::exists(w / "runs/d0/result.json"));
    EXPECT_TRUE(fs::exists(w / "runs/d1/result.json")) << "the sound request joined and ran to its end";
    for (const char* never : {"outside", "w/runs/x", "w/runs/d4", "w/runs/d5"}) EXPECT_FALSE(fs::exists(tmp / never)) << never;
    // The child said why on its stderr, once per refused request.
    EXPECT_NE(r.err.find("request 0) was refused"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace silo::campaign

namespace silo::campaign {
namespace {

// `campaign status` names the batch a claimed run waits to join while its request has no answer:
// written or taken by the child, not once answered, not for another run, not from a file that
// cannot be one of the runner's.
TEST(BatchJoins, StatusNamesTheBatchARunWaitsForUntilItsRequestIsAnswered) {
    test::TempDir tmp;
    const fs::path batches = tmp / "batches";
    const fs::path joins = batches / "b-x4.joins";
    const std::string out = "../tasks/0123456789abcdef/run";
    batch_joins::write_request(joins, 0, {{"config", "../tasks/0123456789abcdef/run/config.json"}, {"out", out}});
    EXPECT_EQ(batch_joins::awaited_batch(batches, out).value_or("none"), "b-x4");
    EXPECT_FALSE(batch_joins::awaited_batch(batches, "../tasks/fedcba9876543210/run"));
    fs::rename(joins / "0.request.json", joins / "0.taken");
    EXPECT_EQ(batch_joins::awaited_batch(batches, out).value_or("none"), "b-x4");
    batch_joins::write_answer(joins, 0, true, "");
    EXPECT_FALSE(batch_joins::awaited_batch(batches, out));
    // Not the runner's: a name of another form, and a file far larger than a request.
    test::write_file(joins / "x.request.json", nlohmann::json{{"out", out}}.dump());
    test::write_file(joins / "1.request.json", nlohmann::json{{"out", out}, {"pad", std::string(100000, ' ')}}.dump());
    EXPECT_FALSE(batch_joins::awaited_batch(batches, out));
    EXPECT_FALSE(batch_joins::awaited_batch(tmp / "no-such-dir", out));
}

}  // namespace
}  // namespace silo::campaign
