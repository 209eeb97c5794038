// Campaigns run for real through the `silo` binary, on tiny systems (seconds of CPU):
//  - a campaign runs end to end and its results are in the database, queried with SQL;
//  - kill -9 of the runner at random moments (and inside database transactions) followed by
//    `run` again: every task done exactly once, results bit-for-bit equal to an uninterrupted
//    campaign, PRAGMA integrity_check ok;
//  - two runners on one directory never run a task twice;
//  - a failing task is recorded with its reason, stops after max_attempts, the campaign goes on,
//    and `retry` puts it back;
//  - workers get their GPUs round robin (fake devices), and --gpus without GPUs is an error;
//  - the CLI: bad files exit 2 creating nothing; export writes CSV and JSON.
#include <gtest/gtest.h>

#include <sys/file.h>

#include <map>
#include <random>
#include <regex>
#include <set>
#include <sstream>

#include "campaign/devices.hpp"
#include "campaign/layout.hpp"
#include "campaign_test_util.hpp"
#include "db/sqlite.hpp"

namespace silo::campaign {
namespace {

using nlohmann::json;
using test::Process;
using test::TempDir;
using test::init_dir;
using test::physics_results;
namespace fs = std::filesystem;

std::vector<std::string> run_args(const fs::path& dir, std::vector<std::string> extra = {}) {
    std::vector<std::string> args = {test::silo_binary(), "campaign", "run", dir.string(),
                                     "--threads", "1", "--progress", "lines"};
    args.insert(args.end(), extra.begin(), extra.end());
    return args;
}

int run_to_end(const fs::path& dir, const fs::path& log_prefix, std::vector<std::string> extra = {},
               const std::vector<std::string>& env = {}) {
    Process p(run_args(dir, std::move(extra)), log_prefix, env);
    const int code = p.exit_code();
    if (code != 0) std::cout << "runner exit " << code << ", stderr:\n" << p.err() << "\n";
    return code;
}

db::Connection open_db(const fs::path& dir) { return db::Connection::open(layout::database(dir)); }

long long scalar(db::Connection& c, const std::string& sql) {
    db::Statement s = c.prepare(sql);
    return s.step() ? s.get<long long>(0) : -1;
}

bool integrity_ok(db::Connection& c) {
    db::Statement s = c.prepare("PRAGMA integrity_check");
    return s.step() && s.get<std::string>(0) == "ok" && !s.step();
}

// `silo simulate` children left behind would keep writing: their lock is held.
bool some_run_directory_locked(const fs::path& dir) {
    if (!fs::exists(dir / "tasks")) return false;
    for (const auto& task : fs::directory_iterator(dir / "tasks")) {
        const int fd = open((task.path() / "lock").c_str(), O_RDONLY | O_CLOEXEC);
        if (fd < 0) continue;
        const bool locked = flock(fd, LOCK_EX | LOCK_NB) != 0;
        close(fd);
        if (locked) return true;
    }
    return false;
}

TEST(CampaignRun, TinyCampaignEndToEndResultsInTheDatabase) {
    TempDir tmp;
    const fs::path dir = init_dir(tmp, "tiny", test::tiny_campaign());
    const auto t0 = std::chrono::steady_clock::now();
    ASSERT_EQ(run_to_end(dir, tmp / "run"), 0);
    std::cout << "tiny campaign: " << std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()
              << " s\n";

    db::Connection c = open_db(dir);
    EXPECT_EQ(scalar(c, "SELECT COUNT(*) FROM tasks WHERE state = 'done'"), 3);
    EXPECT_EQ(scalar(c, "SELECT COUNT(*) FROM results"), 3);
    // The discharges have a flow rate within their window and the analysis verdict.
    db::Statement q = c.prepare(
        "SELECT rotation_hz, q_kg_s, q_err_kg_s, window_begin, window_end, exits, classification "
        "FROM results_with_params WHERE kind = 'discharge' ORDER BY rotation_hz");
    int discharges = 0;
    while (q.step()) {
        ++discharges;
        ASSERT_FALSE(q.is_null(1)) << "no flow rate at f = " << q.get<double>(0);
        const double flow = q.get<double>(1);
        EXPECT_GT(flow, 1e-3);   // kg/s: tens of spheres of 0.3 g in a fraction of a second
        EXPECT_LT(flow, 0.2);
        EXPECT_GT(q.get<double>(2), 0.0);
        EXPECT_LT(q.get<double>(3), q.get<double>(4));
        EXPECT_GT(q.get<long long>(5), 5);
        EXPECT_EQ(q.get<std::string>(6), "continuous");
    }
    EXPECT_EQ(discharges, 2);
    // The fill's packing is recorded, and every discharge knows the fill it started from.
    EXPECT_GT(scalar(c, "SELECT COUNT(*) FROM results r JOIN tasks t ON t.id = r.task_id WHERE t.kind = 'fill' "
                        "AND json_extract(r.json, '$.run.packing_fraction') > 0.4"), 0);
    EXPECT_EQ(scalar(c, "SELECT COUNT(*) FROM tasks d JOIN tasks f ON f.id = d.depends_on "
                        "WHERE d.kind = 'discharge' AND f.kind = 'fill' AND f.state = 'done'"), 2);
    // Artifacts with checksums, files in place; checkpoints of finished runs removed.
    EXPECT_EQ(scalar(c, "SELECT COUNT(*) FROM artifacts WHERE kind = 'run_file' AND length(sha256) = 64"), 3);
    db::Statement files = c.prepare("SELECT path, size_bytes FROM artifacts");
    while (files.step()) {
        EXPECT_TRUE(fs::exists(dir / files.get<std::string>(0))) << files.get<std::string>(0);
        EXPECT_EQ(static_cast<long long>(fs::file_size(dir / files.get<std::string>(0))), files.get<long long>(1));
    }
    for (const auto& task : fs::directory_iterator(dir / "tasks"))
        EXPECT_FALSE(fs::exists(task.path() / "run" / "checkpoints")) << task.path();
    // Orifice averages and a_eff when the coarse graining is built in.
    const long long averaged = scalar(c, "SELECT COUNT(DISTINCT task_id) FROM orifice_averages");
    const long long measured = scalar(c, "SELECT COUNT(*) FROM results WHERE json_extract(json, '$.orifice.measured')");
    EXPECT_EQ(averaged, measured);
    if (measured > 0) {
        EXPECT_EQ(scalar(c, "SELECT COUNT(*) FROM orifice_averages WHERE quantity = 'phi' AND value > 0 AND value < 1"),
                  2);
        EXPECT_GT(scalar(c, "SELECT COUNT(*) FROM aeff_profiles"), 0);
    }
    EXPECT_TRUE(integrity_ok(c));

    // status and export speak to people.
    const auto status = test::run_silo({"campaign", "status", dir.string()}, tmp / "status");
    EXPECT_EQ(status.code, 0);
    EXPECT_NE(status.out.find("3/3 done"), std::string::npos) << status.out;
    const auto csv = test::run_silo({"campaign", "export", dir.string(), "--format", "csv"}, tmp / "csv");
    ASSERT_EQ(csv.code, 0) << csv.err;
    EXPECT_EQ(csv.out.rfind("task_id,kind,shape,aspect_ratio,orifice_mm,rotation_hz,seed", 0), 0u) << csv.out;
    EXPECT_EQ(std::count(csv.out.begin(), csv.out.end(), '\n'), 4);
    const auto js = test::run_silo({"campaign", "export", dir.string(), "--format", "json", "--table", "tasks"},
                                   tmp / "json");
    ASSERT_EQ(js.code, 0) << js.err;
    const json tasks = json::parse(js.out);
    ASSERT_EQ(tasks.size(), 3u);
    EXPECT_TRUE(tasks[0]["params"].is_object()) << "JSON columns are embedded as JSON";
    const auto bad = test::run_silo({"campaign", "export", dir.string(), "--format", "csv", "--table", "nope"},
                                    tmp / "bad");
    EXPECT_EQ(bad.code, 2);
    EXPECT_NE(bad.err.find("available:"), std::string::npos) << bad.err;
}

// The heart of resumability. The same tiny campaign runs once straight through and once under a
// hail of kill -9: first inside database transactions (just before COMMIT of a complete and of
// a claim), then at random moments (the runner's children die with it and are resumed from
// their checkpoints, written every 20 ms so that kills also land inside checkpoint writes).
TEST(CampaignRun, KillNineAtRandomMomentsThenResumeGivesIdenticalResults) {
    TempDir tmp;
    json campaign = test::tiny_campaign({0.0, 0.25, 0.5, 0.75}, 0.02);
    // Discharges long enough that the campaign outlasts several random kills (with the tiny
    // campaign's 0.6 s the whole campaign ran within two on one core).
    campaign["discharge_runs"]["time"]["max_time"] = 1.5;
    const fs::path reference = init_dir(tmp, "reference", campaign);
    ASSERT_EQ(run_to_end(reference, tmp / "reference-run"), 0);

    const fs::path dir = init_dir(tmp, "killed", campaign);
    // Deaths inside write transactions: the database must roll them back.
    auto crash_at = [&](const std::string& at) {
        Process p(run_args(dir, {"--heartbeat", "0.2"}), tmp / "crash", {"SILO_CAMPAIGN_CRASH_AT=" + at});
        const int code = p.exit_code();
        std::cout << "crash at " << at << ": runner exit " << code << "\n";
        EXPECT_EQ(code, 128 + SIGKILL) << "the crash did not happen: " << at;
        db::Connection c = open_db(dir);
        EXPECT_TRUE(integrity_ok(c)) << at;
        EXPECT_EQ(scalar(c, "SELECT COUNT(*) FROM results r JOIN tasks t ON t.id = r.task_id WHERE t.state <> 'done'"),
                  0)
            << "results without a done task after a crash at " << at;
        EXPECT_EQ(scalar(c, "SELECT COUNT(*) FROM tasks t WHERE state = 'done' AND NOT EXISTS "
                            "(SELECT 1 FROM results r WHERE r.task_id = t.id)"),
                  0)
            << "a done task without results after a crash at " << at;
    };
    crash_at("claim_next:1");  // holding the claim of the fill
    crash_at("complete:1");    // holding the fill's results: it must stay not done
    crash_at("heartbeat:3");   // in the middle of the first discharge

    // Random moments.
    std::mt19937 random(20240501);
    std::uniform_int_distribution<int> delay_ms(50, 1200);
    int kills = 0, in_checkpoint_write = 0;
    for (int round = 0; round < 30 && (kills < 8 || in_checkpoint_write == 0); ++round) {
        {
            db::Connection c = open_db(dir);
            if (scalar(c, "SELECT COUNT(*) FROM tasks WHERE state <> 'done'") == 0) break;
        }
        Process p(run_args(dir, {"--heartbeat", "0.2"}), tmp / "killed-run");
        const int ms = delay_ms(random);
        std::this_thread::sleep_for(std::chrono::milliseconds(ms));
        p.kill(SIGKILL);
        p.wait();
        ++kills;
        // A checkpoint caught in the middle of its write leaves its temporary file.
        bool caught = false;
        for (const auto& task : fs::directory_iterator(dir / "tasks"))
            if (fs::exists(task.path() / "run" / "checkpoints"))
                for (const auto& f : fs::directory_iterator(task.path() / "run" / "checkpoints"))
                    caught = caught || f.path().extension() == ".tmp";
        in_checkpoint_write += caught;
        std::cout << "kill -9 after " << ms << " ms" << (caught ? " (inside a checkpoint write)" : "") << "\n";
        // The children died with the runner (PR_SET_PDEATHSIG): no run directory stays locked.
        bool locked = true;
        for (int wait = 0; wait < 50 && (locked = some_run_directory_locked(dir)); ++wait)
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
        EXPECT_FALSE(locked) << "a simulate child outlived its runner";
        db::Connection c = open_db(dir);
        EXPECT_TRUE(integrity_ok(c));
    }
    std::cout << kills << " kills, " << in_checkpoint_write << " inside a checkpoint write\n";
    EXPECT_GE(kills, 3);
    {
        db::Connection c = open_db(dir);
        if (scalar(c, "SELECT COUNT(*) FROM tasks WHERE state <> 'done'") > 0) crash_at("complete:1");
    }

    ASSERT_EQ(run_to_end(dir, tmp / "final-run"), 0);
    db::Connection c = open_db(dir);
    db::Connection r = open_db(reference);
    EXPECT_TRUE(integrity_ok(c));
    EXPECT_EQ(scalar(c, "SELECT COUNT(*) FROM tasks WHERE state = 'done'"), 5);
    EXPECT_EQ(scalar(c, "SELECT COUNT(*) FROM results"), 5);
    EXPECT_EQ(scalar(c, "SELECT COUNT(*) FROM events WHERE kind = 'done'"), 5) << "every task done exactly once";
    EXPECT_EQ(scalar(c, "SELECT MAX(n) FROM (SELECT COUNT(*) AS n FROM events WHERE kind = 'done' GROUP BY task_id)"), 1);
    std::cout << scalar(c, "SELECT COUNT(*) FROM events WHERE kind = 'started' AND message LIKE '%resuming%'")
              << " starts resumed a run directory, "
              << scalar(c, "SELECT COUNT(*) FROM events WHERE kind = 'resume_failed'") << " could not resume\n";

    const auto want = physics_results(r);
    const auto got = physics_results(c);
    ASSERT_EQ(want.size(), 5u);
    EXPECT_EQ(got, want) << "results differ from the uninterrupted campaign";
}

// Batches: compatible discharges share one `silo simulate --batch` process (what fills a GPU).
// The engine's batch is bit-identical to the runs alone, so the campaign's results must be too;
// a runner stopped by SIGTERM in the middle of a batch checkpoints it, and the next runner
// resumes the same batch from there, again with identical results.
TEST(CampaignRun, BatchedDischargesEqualOneByOneAlsoAfterAStopInTheMiddle) {
    TempDir tmp;
    const json campaign = test::tiny_campaign({0.0, 0.25, 0.5, 0.75}, 0.05);
    const fs::path reference = init_dir(tmp, "alone", campaign);
    ASSERT_EQ(run_to_end(reference, tmp / "alone-run"), 0);

    const fs::path dir = init_dir(tmp, "batched", campaign);
    // Stop the runner once the batch has run a while (a checkpoint at 0.05 s wall is written).
    {
        Process p(run_args(dir, {"--batch-size", "4", "--heartbeat", "0.2"}), tmp / "batched-stopped");
        bool batch_running = false;
        for (int wait = 0; wait < 600 && !batch_running; ++wait) {
            std::this_thread::sleep_for(std::chrono::milliseconds(50));
            if (fs::exists(dir / "batches"))
                for (const auto& task : fs::directory_iterator(dir / "tasks"))
                    if (fs::exists(task.path() / "run" / "checkpoints")) {
                        for (const auto& f : fs::directory_iterator(task.path() / "run" / "checkpoints"))
                            batch_running = batch_running || f.path().extension() == ".ckpt";
                    }
        }
        ASSERT_TRUE(batch_running) << "the batch never checkpointed";
        p.kill(SIGTERM);
        std::cout << "runner stopped mid-batch (exit " << p.exit_code() << "):\n" << p.err() << "\n";
    }
    {
        db::Connection c = open_db(dir);
        EXPECT_EQ(scalar(c, "SELECT COUNT(*) FROM tasks WHERE state = 'running'"), 0) << "a stop gives tasks back";
        EXPECT_GT(scalar(c, "SELECT COUNT(*) FROM tasks WHERE kind = 'discharge' AND state = 'pending'"), 0)
            << "the batch finished before the stop: the test did not test the stop";
    }
    ASSERT_EQ(run_to_end(dir, tmp / "batched-run", {"--batch-size", "4"}), 0);
    db::Connection c = open_db(dir);
    db::Connection r = open_db(reference);
    EXPECT_EQ(scalar(c, "SELECT COUNT(*) FROM tasks WHERE state = 'done'"), 5);
    EXPECT_EQ(scalar(c, "SELECT COUNT(*) FROM events WHERE kind = 'done'"), 5) << "every task done exactly once";
    EXPECT_EQ(scalar(c, "SELECT COUNT(*) FROM events WHERE kind LIKE 'failed%'"), 0)
        << "a member finished before the others must be analysable at once (its run file closed)";
    // The four discharges ran together: the events say so, and one batch file names them all.
    EXPECT_EQ(scalar(c, "SELECT COUNT(*) FROM events WHERE kind = 'started' AND message LIKE '%batch of 4%'"), 8)
        << "4 started in the first batch, 4 resumed in the second";
    EXPECT_EQ(scalar(c, "SELECT COUNT(*) FROM events WHERE kind = 'started' AND message LIKE '%batch of 4, resuming%'"), 4);
    int batch_files = 0;
    for (const auto& f : fs::directory_iterator(dir / "batches"))
        if (f.path().extension() == ".json") {
            ++batch_files;
            EXPECT_EQ(json::parse(test::read_file(f.path())).size(), 4u);
        }
    EXPECT_EQ(batch_files, 1) << "the resumed batch is the same batch";
    EXPECT_TRUE(integrity_ok(c));
    const auto want = physics_results(r);
    const auto got = physics_results(c);
    ASSERT_EQ(want.size(), 5u);
    EXPECT_EQ(got, want) << "batched results differ from the runs alone";
}

// Refilling batches: with --batch-size 2 and four discharges, a task joins the running batch
// each time a member finishes (the child takes it in at the end of a chunk of steps) instead of
// waiting for the batch to end; each joined run's results equal the run alone, bit for bit.
TEST(CampaignRun, PendingDischargesJoinTheRunningBatchAndEqualTheRunsAlone) {
    TempDir tmp;
    // Different rotation rates: the runs end at different times.
    const json campaign = test::tiny_campaign({0.0, 0.25, 0.5, 0.75}, 10.0);
    const fs::path reference = init_dir(tmp, "alone", campaign);
    ASSERT_EQ(run_to_end(reference, tmp / "alone-run"), 0);
    const fs::path dir = init_dir(tmp, "refilled", campaign);
    ASSERT_EQ(run_to_end(dir, tmp / "refilled-run", {"--batch-size", "2"}), 0);
    db::Connection c = open_db(dir);
    db::Connection r = open_db(reference);
    EXPECT_EQ(scalar(c, "SELECT COUNT(*) FROM events WHERE kind = 'done'"), 5) << "every task done exactly once";
    EXPECT_EQ(scalar(c, "SELECT COUNT(*) FROM events WHERE kind = 'started' AND message LIKE '%batch of 2%'"), 2);
    EXPECT_EQ(scalar(c, "SELECT COUNT(*) FROM events WHERE kind = 'started' AND message LIKE '%joined batch%'"), 2)
        << "the two discharges left over joined the first batch";
    std::vector<fs::path> batch_files;
    for (const auto& f : fs::directory_iterator(dir / "batches"))
        if (f.path().extension() == ".json") batch_files.push_back(f.path());
    ASSERT_EQ(batch_files.size(), 1u) << "one batch process ran all four discharges";
    const fs::path joins = batch_files[0].parent_path() / (batch_files[0].stem().string() + ".joins");
    EXPECT_TRUE(fs::is_empty(joins)) << "every join request answered and put away";
    const auto want = physics_results(r);
    const auto got = physics_results(c);
    ASSERT_EQ(want.size(), 5u);
    EXPECT_EQ(got, want) << "joined runs differ from the runs alone";

    // --fixed-batches: the same campaign in two batches of the two runs each started with.
    const fs::path fixed = init_dir(tmp, "fixed", campaign);
    ASSERT_EQ(run_to_end(fixed, tmp / "fixed-run", {"--batch-size", "2", "--fixed-batches"}), 0);
    db::Connection f = open_db(fixed);
    EXPECT_EQ(scalar(f, "SELECT COUNT(*) FROM events WHERE kind = 'started' AND message LIKE '%joined batch%'"), 0);
    EXPECT_EQ(scalar(f, "SELECT COUNT(*) FROM events WHERE kind = 'started' AND message LIKE '%batch of 2%'"), 4);
    EXPECT_EQ(physics_results(f), want);
}

// The live board names a task that was claimed to join a running batch and waits for a free
// place as such, for as long as it waits; once it has joined, it shows its progress like the
// members that started the batch, which are never shown waiting.
TEST(CampaignRun, TheBoardShowsATaskWaitingToJoinTheBatchUntilItJoins) {
    TempDir tmp;
    // Two discharges fill the batch for about 2 s of simulated time each (the orifice clogs but
    // clog_time lets them go on): the third waits that long, over several redraws of the board.
    json campaign = test::tiny_campaign({0.0, 0.5, 1.0}, 10.0);
    campaign["matrix"]["orifice_mm"] = {30};
    campaign["discharge_runs"] = {{"time", {{"max_time", 2.0}}}, {"discharge", {{"clog_time", 10.0}}}};
    const fs::path dir = init_dir(tmp, "waiting", campaign);
    Process p({test::silo_binary(), "campaign", "run", dir.string(), "--threads", "1", "--batch-size", "2",
               "--progress", "live"},
              tmp / "waiting-run");
    ASSERT_EQ(p.exit_code(), 0) << p.err();
    std::string batch;
    for (const auto& f : fs::directory_iterator(dir / "batches"))
        if (f.path().extension() == ".json") batch = f.path().stem().string();
    ASSERT_FALSE(batch.empty());
    const std::string waiting = "waiting to join batch " + batch + " (";
    const std::string joiner = "sphere/D30/f1/s1", first_member = "sphere/D30/f0/s1";
    // The board's lines, one per task shown, in the order they were drawn.
    std::vector<std::string> joiner_lines, first_member_lines;
    bool bar_says_waiting = false;  // the summary line counts the waiting one among the running
    std::istringstream err(p.err());
    for (std::string line; std::getline(err, line);) {
        if (line.find(" running (1 waiting to join), ") != std::string::npos) bar_says_waiting = true;
        if (line.find("  discharge " + joiner + "  ") != std::string::npos) joiner_lines.push_back(line);
        if (line.find("  discharge " + first_member + "  ") != std::string::npos) first_member_lines.push_back(line);
    }
    ASSERT_FALSE(joiner_lines.empty()) << p.err();
    EXPECT_NE(joiner_lines.front().find(waiting), std::string::npos) << joiner_lines.front();
    EXPECT_EQ(joiner_lines.front().find("starting"), std::string::npos) << joiner_lines.front();
    EXPECT_EQ(joiner_lines.back().find("waiting"), std::string::npos)
        << "a joined run is no longer waiting: " << joiner_lines.back();
    EXPECT_NE(joiner_lines.back().find(" t "), std::string::npos) << joiner_lines.back();
    EXPECT_TRUE(bar_says_waiting) << p.err();
    ASSERT_FALSE(first_member_lines.empty());
    for (const std::string& line : first_member_lines) EXPECT_EQ(line.find("waiting"), std::string::npos) << line;
}

// A batch mate whose id is not a task id (an altered database) fails alone, with the reason,
// and the other members of its batch run to the end.
TEST(CampaignRun, ABatchMateWithABadIdFailsAloneAndTheOthersRun) {
    TempDir tmp;
    const fs::path dir = init_dir(tmp, "bad-mate", test::tiny_campaign({0.0, 0.25, 0.5}, 10.0));
    {
        db::Connection c = open_db(dir);
        c.exec("PRAGMA foreign_keys = OFF");
        c.exec("UPDATE events SET task_id = '../../victim' WHERE task_id = "
               "(SELECT MAX(id) FROM tasks WHERE kind = 'discharge')");
        c.exec("UPDATE tasks SET id = '../../victim', run_dir = NULL WHERE id = "
               "(SELECT MAX(id) FROM tasks WHERE kind = 'discharge')");
    }
    run_to_end(dir, tmp / "run", {"--batch-size", "3"});
    db::Connection c = open_db(dir);
    EXPECT_EQ(scalar(c, "SELECT COUNT(*) FROM tasks WHERE state = 'done'"), 3) << "the fill and the two sound discharges";
    EXPECT_EQ(scalar(c, "SELECT COUNT(*) FROM tasks WHERE state = 'failed' AND id = '../../victim' AND "
                        "error LIKE '%not a task id%'"), 1);
    EXPECT_FALSE(fs::exists(tmp / "victim"));
}

// --max-tasks: a runner that must end within a time slot claims that many tasks (a batch counts
// its members) and returns once they are done.
TEST(CampaignRun, MaxTasksClaimsThatManyFinishesThemAndReturns) {
    TempDir tmp;
    const fs::path dir = init_dir(tmp, "limited", test::tiny_campaign({0.0, 0.25, 0.5, 0.75}));
    ASSERT_EQ(run_to_end(dir, tmp / "run", {"--max-tasks", "3", "--batch-size", "4"}), 0);
    db::Connection c = open_db(dir);
    EXPECT_EQ(scalar(c, "SELECT COUNT(*) FROM tasks WHERE state = 'done'"), 3) << "the fill and a batch of 2";
    EXPECT_EQ(scalar(c, "SELECT COUNT(*) FROM tasks WHERE state = 'pending'"), 2);
    EXPECT_EQ(scalar(c, "SELECT COUNT(*) FROM events WHERE kind = 'claimed'"), 3);
    EXPECT_EQ(scalar(c, "SELECT COUNT(*) FROM events WHERE kind = 'started' AND message LIKE '%batch of 2%'"), 2);
}

// Two shapes, the larger added first: after both fills the runner's next discharge is the larger
// one in the campaign's order and the smaller one with --order fewest-grains.
TEST(CampaignRun, OrderFewestGrainsRunsTheSmallerDischargeFirst) {
    json campaign = test::tiny_campaign({0.0});
    campaign["shapes"] = json::parse(R"([
      {"label": "large", "particles": {"shape": "sphere", "diameter": 0.0099, "count": 60}},
      {"label": "small", "particles": {"shape": "sphere", "diameter": 0.0099, "count": 30}}])");
    for (const std::string order : {"campaign", "fewest-grains"}) {
        TempDir tmp;
        const fs::path dir = init_dir(tmp, "ordered", campaign);
        ASSERT_EQ(run_to_end(dir, tmp / "run", {"--max-tasks", "3", "--order", order}), 0);
        db::Connection c = open_db(dir);
        db::Statement done = c.prepare("SELECT shape FROM tasks WHERE kind = 'discharge' AND state = 'done'");
        ASSERT_TRUE(done.step()) << order;
        EXPECT_EQ(done.get<std::string>(0), order == "campaign" ? "large" : "small") << order;
        EXPECT_FALSE(done.step()) << order;
        EXPECT_EQ(scalar(c, "SELECT COUNT(*) FROM tasks WHERE kind = 'fill' AND state = 'done'"), 2) << order;
    }
}

TEST(CampaignRun, TwoRunnersOnOneDirectoryNeverRunATaskTwice) {
    TempDir tmp;
    const fs::path dir = init_dir(tmp, "shared", test::tiny_campaign({0.0, 0.25, 0.5, 0.75}));
    Process a(run_args(dir, {"--workers", "2"}), tmp / "runner-a");
    Process b(run_args(dir, {"--workers", "2"}), tmp / "runner-b");
    EXPECT_EQ(a.exit_code(), 0) << a.err();
    EXPECT_EQ(b.exit_code(), 0) << b.err();

    db::Connection c = open_db(dir);
    EXPECT_EQ(scalar(c, "SELECT COUNT(*) FROM tasks WHERE state = 'done'"), 5);
    EXPECT_EQ(scalar(c, "SELECT COUNT(*) FROM results"), 5);
    EXPECT_EQ(scalar(c, "SELECT MAX(n) FROM (SELECT COUNT(*) AS n FROM events WHERE kind = 'claimed' GROUP BY task_id)"),
              1)
        << "a task was claimed twice";
    EXPECT_EQ(scalar(c, "SELECT COUNT(*) FROM events WHERE kind = 'started'"), 5) << "a task was started twice";
    EXPECT_EQ(scalar(c, "SELECT COUNT(*) FROM events WHERE kind = 'done'"), 5);
    // Both runners took part (reported, not required: a slow start can leave one idle).
    db::Statement w = c.prepare("SELECT worker FROM tasks");
    std::set<std::string> runners;
    while (w.step()) runners.insert(w.get<std::string>(0).substr(0, w.get<std::string>(0).rfind(':')));
    std::cout << runners.size() << " runner processes did the 5 tasks\n";
    EXPECT_TRUE(integrity_ok(c));
}

TEST(CampaignRun, AFailingTaskIsRecordedRetriedAndDoesNotStopTheCampaign) {
    TempDir tmp;
    // The second shape's fill cannot settle in 10 ms of simulated time: its run fails, every
    // attempt, while the spheres' campaign goes on.
    json campaign = test::tiny_campaign({0.0});
    campaign["shapes"].push_back({{"label", "unsettled"},
                                  {"particles", {{"shape", "sphere"}, {"diameter", 0.0099}, {"count", 40}}},
                                  {"fill_runs", {{"time", {{"max_time", 0.01}}}}}});
    campaign["max_attempts"] = 2;
    const fs::path dir = init_dir(tmp, "failing", campaign);
    EXPECT_EQ(run_to_end(dir, tmp / "run"), 1) << "a campaign with a failed task exits 1";

    db::Connection c = open_db(dir);
    EXPECT_EQ(scalar(c, "SELECT COUNT(*) FROM tasks WHERE shape = 'sphere' AND state = 'done'"), 2);
    std::string failed_id;
    {
        // (Scoped: a statement left open would hold its read snapshot, hiding later changes.)
        db::Statement f = c.prepare("SELECT state, attempts, error, id FROM tasks WHERE shape = 'unsettled' AND kind = 'fill'");
        ASSERT_TRUE(f.step());
        EXPECT_EQ(f.get<std::string>(0), "failed");
        EXPECT_EQ(f.get<int>(1), 2);
        EXPECT_NE(f.get<std::string>(2).find("not settled"), std::string::npos) << f.get<std::string>(2);
        failed_id = f.get<std::string>(3);
    }
    // Each failed attempt's run directory is kept aside for inspection.
    EXPECT_TRUE(fs::exists(layout::task_dir(dir, failed_id) / "failed-1" / "result.json"));
    EXPECT_TRUE(fs::exists(layout::task_dir(dir, failed_id) / "failed-2" / "result.json"));
    // Its discharge waits for it.
    EXPECT_EQ(scalar(c, "SELECT COUNT(*) FROM tasks WHERE shape = 'unsettled' AND kind = 'discharge' AND state = 'pending'"), 1);

    const auto status = test::run_silo({"campaign", "status", dir.string()}, tmp / "status");
    EXPECT_EQ(status.code, 0);
    EXPECT_NE(status.out.find("failed ("), std::string::npos) << status.out;
    EXPECT_NE(status.out.find("not settled"), std::string::npos) << status.out;

    const auto retry = test::run_silo({"campaign", "retry", dir.string(), "--failed"}, tmp / "retry");
    EXPECT_EQ(retry.code, 0) << retry.err;
    EXPECT_NE(retry.out.find("1 failed task back to pending"), std::string::npos) << retry.out;
    EXPECT_EQ(scalar(c, "SELECT COUNT(*) FROM tasks WHERE state = 'pending' AND attempts = 0 AND kind = 'fill'"), 1);
}

TEST(CampaignRun, FakeGpusAreAssignedRoundRobin) {
    TempDir tmp;
    const fs::path dir = init_dir(tmp, "gpus", test::tiny_campaign({0.0, 0.5}));
    ASSERT_EQ(run_to_end(dir, tmp / "run", {"--backend", "cuda", "--gpus", "all"}, {"SILO_FAKE_GPUS=0,1"}), 0);
    db::Connection c = open_db(dir);
    EXPECT_EQ(scalar(c, "SELECT COUNT(*) FROM tasks WHERE state = 'done'"), 3);
    std::map<std::string, std::set<std::string>> devices_by_worker;
    db::Statement s = c.prepare("SELECT worker, message FROM events WHERE kind = 'started'");
    const std::regex device(", device ([0-9]+)");
    while (s.step()) {
        std::smatch m;
        const std::string message = s.get<std::string>(1);
        ASSERT_TRUE(std::regex_search(message, m, device)) << message;
        devices_by_worker[s.get<std::string>(0)].insert(m[1]);
    }
    // --gpus all with two devices: two workers, w0 on device 0 and w1 on device 1, always.
    std::set<std::string> all;
    for (const auto& [worker, devices] : devices_by_worker) {
        EXPECT_EQ(devices.size(), 1u) << worker;
        const std::string index = worker.substr(worker.rfind(":w") + 2);
        EXPECT_EQ(*devices.begin(), index) << worker;
        all.insert(devices.begin(), devices.end());
    }
    EXPECT_LE(all.size(), 2u);
    // Each child got --device K.
    int with_device = 0;
    for (const auto& task : fs::directory_iterator(dir / "tasks"))
        with_device += test::read_file(task.path() / "simulate.log").find("--device ") != std::string::npos;
    EXPECT_EQ(with_device, 3);
    // A list naming an invisible device is refused.
    const auto bad = test::run_silo({"campaign", "run", dir.string(), "--backend", "cuda", "--gpus", "0,3"},
                                    tmp / "bad", {"SILO_FAKE_GPUS=0,1"});
    EXPECT_EQ(bad.code, 2);
    EXPECT_NE(bad.err.find("device 3 is not visible"), std::string::npos) << bad.err;
}

TEST(CampaignRun, GpusOnAMachineWithoutGpusIsAClearError) {
    if (!visible_devices().indices.empty()) GTEST_SKIP() << "this machine has GPUs";
    TempDir tmp;
    const fs::path dir = init_dir(tmp, "nogpu", test::tiny_campaign({0.0}));
    const auto r = test::run_silo({"campaign", "run", dir.string(), "--backend", "cuda", "--gpus", "all"}, tmp / "run");
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("no GPU is visible"), std::string::npos) << r.err;
    const auto cpu = test::run_silo({"campaign", "run", dir.string(), "--gpus", "0"}, tmp / "cpu");
    EXPECT_EQ(cpu.code, 2);
    db::Connection c = open_db(dir);
    EXPECT_EQ(scalar(c, "SELECT COUNT(*) FROM events WHERE kind = 'claimed'"), 0) << "nothing may run";
}

TEST(CampaignCli, ABadFileExitsTwoNamingTheFieldAndCreatesNothing) {
    TempDir tmp;
    json campaign = test::tiny_campaign();
    campaign["matrix"]["orifice_mm"] = {30, 36, -5};
    test::write_file(tmp / "bad.json", campaign.dump());
    const auto r = test::run_silo({"campaign", "init", (tmp / "bad.json").string(), "--dir", (tmp / "dir").string()},
                                  tmp / "init");
    EXPECT_EQ(r.code, 2);
    EXPECT_EQ(r.err, "silo: campaign: 'matrix.orifice_mm[2]' = -5: must be > 0 (orifice diameters in mm)\n");
    EXPECT_FALSE(fs::exists(tmp / "dir"));
    const auto missing = test::run_silo({"campaign", "status", (tmp / "nowhere").string()}, tmp / "status");
    EXPECT_EQ(missing.code, 2);
    EXPECT_NE(missing.err.find("silo campaign init"), std::string::npos) << missing.err;
    EXPECT_FALSE(fs::exists(tmp / "nowhere"));
}

}  // namespace
}  // namespace silo::campaign
