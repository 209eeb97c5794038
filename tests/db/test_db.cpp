// Tests of the campaign database: schema and migrations, the task queue and its state machine,
// atomic results, crash-style rollbacks, several processes claiming from one file, export and
// checksums.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <thread>

#include "db/campaign_db.hpp"
#include "db/schema.hpp"
#include "db/sha256.hpp"
#include "db/sqlite.hpp"
#include "db/timestamp.hpp"

#include "tests/common/temp_dir.hpp"

namespace silo::db {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using nlohmann::json;

using silo::test::TempDir;

// A clock the test moves by hand, for heartbeats and staleness.
struct FakeClock {
    std::shared_ptr<TimePoint> now =
        std::make_shared<TimePoint>(from_iso8601("2024-05-01T12:00:00.000Z"));
    void advance(Clock::duration by) { *now += by; }
    CampaignDbOptions options() const {
        CampaignDbOptions options;
        options.clock = [now = now] { return *now; };
        return options;
    }
};

TaskSpec fill_spec(const std::string& shape, int64_t seed) {
    TaskSpec spec;
    spec.id = "fill-" + shape + "-s" + std::to_string(seed);
    spec.kind = TaskKind::fill;
    spec.params = {{"shape", shape}, {"seed", seed}, {"N", 1000}};
    spec.point.shape = shape;
    spec.point.aspect_ratio = shape == "sphere" ? 1.0 : 2.5;
    spec.point.seed = seed;
    return spec;
}

TaskSpec discharge_spec(const TaskSpec& fill, double orifice_mm, double rotation_hz) {
    TaskSpec spec = fill;
    spec.kind = TaskKind::discharge;
    spec.id = fill.id + "-D" + std::to_string(orifice_mm) + "-f" + std::to_string(rotation_hz);
    spec.id.replace(0, 4, "dis");
    spec.params["D_mm"] = orifice_mm;
    spec.params["f_hz"] = rotation_hz;
    spec.point.orifice_mm = orifice_mm;
    spec.point.rotation_hz = rotation_hz;
    spec.depends_on = fill.id;
    return spec;
}

// fills x discharges: every (shape, seed) fill with its (D, f) discharges, fills listed first.
std::vector<TaskSpec> small_campaign(int seeds, const std::vector<double>& orifices,
                                     const std::vector<double>& rotations) {
    std::vector<TaskSpec> specs;
    for (const std::string shape : {"sphere", "rod"})
        for (int seed = 0; seed < seeds; ++seed) specs.push_back(fill_spec(shape, seed));
    const std::vector<TaskSpec> fills = specs;
    for (const TaskSpec& fill : fills)
        for (double d : orifices)
            for (double f : rotations) specs.push_back(discharge_spec(fill, d, f));
    return specs;
}

TaskOutput sample_output(double q) {
    TaskOutput out;
    out.result.q_kg_s = q;
    out.result.q_err_kg_s = 0.01 * q;
    out.result.q_particles_s = 1000 * q;
    out.result.window_begin = 2.0;
    out.result.window_end = 12.5;
    out.result.excluded_time = 1.25;
    out.result.clog_count = 1;
    out.result.flowing_fraction = 0.9;
    out.result.exits = 4321;
    out.result.classification = "intermittent";  // the analysis module's names
    out.result.wall_time_s = 60.0;
    out.result.particle_steps_per_s = 2.5e7;
    out.result.json = {{"note", "sample"}};
    out.orifice_averages = {{"phi", 0.55, 0.01}, {"v_z", -0.12, std::nullopt}};
    out.aeff_profile = {{0.5, 0.8, 120}, {1.0, 0.6, 90}};
    out.artifacts = {{"exit_log", "runs/x/exits.bin", 1234, std::string(64, 'a')}};
    return out;
}

int64_t count_rows(CampaignDb& db, const std::string& table) {
    // Table names come from the test itself; values would be bound.
    Statement query = db.connection().prepare("SELECT COUNT(*) FROM " + table);
    query.step();
    return query.get<int64_t>(0);
}

int events_of_kind(const std::vector<Event>& events, const std::string& kind) {
    int n = 0;
    for (const Event& e : events) n += e.kind == kind;
    return n;
}

// ---- Timestamps and checksums -----------------------------------------------------------------

TEST(Timestamp, RoundTripsAndSortsAsText) {
    const TimePoint t = from_iso8601("2024-02-29T23:59:59.123Z");
    EXPECT_EQ(to_iso8601(t), "2024-02-29T23:59:59.123Z");
    EXPECT_EQ(to_iso8601(t + 877ms), "2024-03-01T00:00:00.000Z");
    EXPECT_EQ(from_iso8601("2024-02-29T23:59:59Z") + 123ms, t);
    EXPECT_LT(to_iso8601(t), to_iso8601(t + 1ms));
    EXPECT_THROW(from_iso8601("2024-02-30T00:00:00Z"), std::invalid_argument);
    EXPECT_THROW(from_iso8601("2024-01-01 00:00:00"), std::invalid_argument);
}

TEST(Sha256, KnownVectors) {
    // FIPS 180-4 examples and the NIST one-million-'a' vector.
    EXPECT_EQ(sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
    EXPECT_EQ(sha256_hex("abc"),
              "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
    EXPECT_EQ(sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
              "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
    EXPECT_EQ(sha256_hex(std::string(1'000'000, 'a')),
              "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST(Sha256, StreamingInOddPiecesAndFilesAgree) {
    std::string data;
    for (int i = 0; i < 10'000; ++i) data += static_cast<char>(i * 7 + i / 13);
    Sha256 pieces;
    for (size_t at = 0, step = 1; at < data.size(); at += step, step = step % 97 + 1)
        pieces.update(std::string_view(data).substr(at, step));
    EXPECT_EQ(Sha256::to_hex(pieces.finish()), sha256_hex(data));

    TempDir dir;
    std::ofstream(dir / "blob.bin", std::ios::binary) << data;
    EXPECT_EQ(sha256_file_hex(dir / "blob.bin"), sha256_hex(data));
    const Artifact artifact = describe_artifact("checkpoint", dir.path(), "blob.bin");
    EXPECT_EQ(artifact.size_bytes, 10'000);
    EXPECT_EQ(artifact.path, "blob.bin");
    EXPECT_EQ(artifact.sha256, sha256_hex(data));
    EXPECT_THROW(sha256_file_hex(dir / "missing"), std::runtime_error);
}

// ---- Connection and schema --------------------------------------------------------------------

TEST(Sqlite, ErrorsCarryMessageAndSql) {
    TempDir dir;
    Connection connection = Connection::open(dir / "x.db");
    try {
        connection.prepare("SELECT * FROM no_such_table");
        FAIL() << "expected an error";
    } catch (const SqliteError& e) {
        EXPECT_NE(e.sqlite_message().find("no_such_table"), std::string::npos);
        EXPECT_EQ(e.sql(), "SELECT * FROM no_such_table");
    }
    // Bound text is data, never SQL.
    connection.exec("CREATE TABLE t (v TEXT)");
    const std::string hostile = "x'); DROP TABLE t; --";
    connection.prepare("INSERT INTO t (v) VALUES (?1)").bind_all(hostile).run();
    Statement read = connection.prepare("SELECT v FROM t");
    ASSERT_TRUE(read.step());
    EXPECT_EQ(read.get<std::string>(0), hostile);
}

TEST(Sqlite, TransactionRollsBackUnlessCommitted) {
    TempDir dir;
    Connection connection = Connection::open(dir / "x.db");
    connection.exec("CREATE TABLE t (v INTEGER)");
    try {
        Transaction transaction(connection);
        connection.prepare("INSERT INTO t VALUES (?1)").bind_all(1).run();
        throw std::runtime_error("boom");
    } catch (const std::runtime_error&) {
    }
    {
        Transaction transaction(connection);
        connection.prepare("INSERT INTO t VALUES (?1)").bind_all(2).run();
        transaction.commit();
    }
    Statement read = connection.prepare("SELECT group_concat(v) FROM t");
    read.step();
    EXPECT_EQ(read.get<std::string>(0), "2");
    EXPECT_FALSE(connection.in_transaction());
}

TEST(Schema, MigratesAnEmptyFile) {
    TempDir dir;
    const fs::path path = dir / "campaign.db";
    ASSERT_FALSE(fs::exists(path));
    CampaignDb db = CampaignDb::open(path);
    EXPECT_EQ(schema_version(db.connection()), latest_schema_version());

    const std::vector<std::string> tables = db.exportable_tables();
    for (const char* name : {"campaign", "tasks", "results", "orifice_averages", "aeff_profiles",
                             "artifacts", "events", "results_with_params"})
        EXPECT_NE(std::find(tables.begin(), tables.end(), name), tables.end()) << name;

    Statement mode = db.connection().prepare("PRAGMA journal_mode");
    mode.step();
    EXPECT_EQ(mode.get<std::string>(0), "wal");
    Statement keys = db.connection().prepare("PRAGMA foreign_keys");
    keys.step();
    EXPECT_EQ(keys.get<int>(0), 1);
    EXPECT_TRUE(db.integrity_ok());
}

TEST(Schema, ReopeningIsIdempotentAndKeepsData) {
    TempDir dir;
    const fs::path path = dir / "campaign.db";
    {
        CampaignDb db = CampaignDb::open(path);
        EXPECT_EQ(db.upsert_tasks(small_campaign(1, {10}, {0})), 4);
    }
    CampaignDb db = CampaignDb::open(path);
    const MigrationResult again = apply_migrations(db.connection());
    EXPECT_EQ(again.from_version, latest_schema_version());
    EXPECT_EQ(again.to_version, latest_schema_version());
    EXPECT_EQ(db.counts_by_state().pending, 4);
}

TEST(Schema, RefusesAFileFromANewerBuild) {
    TempDir dir;
    const fs::path path = dir / "campaign.db";
    CampaignDb::open(path).connection().exec("PRAGMA user_version = 999");
    EXPECT_THROW(CampaignDb::open(path), SqliteError);
}

TEST(Schema, MigrationsApplyInOrderAndAllOrNothing) {
    TempDir dir;
    Connection connection = Connection::open(dir / "m.db");
    const Migration v1{1, "a", "CREATE TABLE a (x INTEGER);"};
    const Migration v2{2, "b", "CREATE TABLE b (y INTEGER);"};
    const Migration broken{3, "broken", "CREATE TABLE c (z INTEGER); CREATE TABLE a (x);"};

    const Migration first[] = {v1};
    EXPECT_EQ(apply_migrations(connection, first).to_version, 1);
    const Migration both[] = {v1, v2};
    const MigrationResult upgrade = apply_migrations(connection, both);
    EXPECT_EQ(upgrade.from_version, 1);
    EXPECT_EQ(schema_version(connection), 2);

    // The third fails half-way: table c must not survive, the version must stay 2.
    const Migration all[] = {v1, v2, broken};
    EXPECT_THROW(apply_migrations(connection, all), SqliteError);
    EXPECT_EQ(schema_version(connection), 2);
    Statement c = connection.prepare("SELECT COUNT(*) FROM sqlite_master WHERE name = 'c'");
    c.step();
    EXPECT_EQ(c.get<int>(0), 0);
}

// ---- Campaign row and tasks -------------------------------------------------------------------

TEST(CampaignDb, CampaignRowIsSetAndReplaced) {
    TempDir dir;
    FakeClock clock;
    CampaignDb db = CampaignDb::open(dir / "c.db", clock.options());
    EXPECT_FALSE(db.campaign());
    db.set_campaign({"demo", json{{"N", 500}}, "v0.1.0-abc", "host1"});
    clock.advance(1h);
    db.set_campaign({"demo", json{{"N", 600}}, "v0.1.0-def", "host2"});
    const auto info = db.campaign();
    ASSERT_TRUE(info);
    EXPECT_EQ(info->config["N"], 600);
    EXPECT_EQ(info->code_version, "v0.1.0-def");
    EXPECT_EQ(info->updated_at - info->created_at, 1h);
    EXPECT_EQ(count_rows(db, "campaign"), 1);
}

TEST(CampaignDb, UpsertAddsOnlyNewIdsAndNeverTouchesFinishedWork) {
    TempDir dir;
    CampaignDb db = CampaignDb::open(dir / "c.db");
    std::vector<TaskSpec> specs = small_campaign(1, {10}, {0, 0.32});  // 2 fills + 4 discharges
    EXPECT_EQ(db.upsert_tasks(specs), 6);

    const auto fill = db.claim_next("w");
    ASSERT_TRUE(fill);
    ASSERT_TRUE(db.complete(fill->id, "w", sample_output(0)));

    EXPECT_EQ(db.upsert_tasks(specs), 0);  // nothing new, the done fill stays done
    EXPECT_EQ(db.task(fill->id)->state, TaskState::done);

    // A new value in the matrix adds exactly its tasks.
    const std::vector<TaskSpec> wider = small_campaign(1, {10, 20}, {0, 0.32});
    EXPECT_EQ(db.upsert_tasks(wider), 4);
    EXPECT_EQ(db.counts_by_state().total(), 10);
    EXPECT_EQ(db.task(fill->id)->state, TaskState::done);
    EXPECT_EQ(count_rows(db, "results"), 1);

    // An old id with other parameters is a broken id function: refused, nothing inserted.
    std::vector<TaskSpec> clash = {specs[0]};
    clash[0].params["N"] = 2000;
    clash.push_back(fill_spec("cube", 0));
    EXPECT_THROW(db.upsert_tasks(clash), std::invalid_argument);
    EXPECT_FALSE(db.task("fill-cube-s0"));
}

TEST(CampaignDb, TaskPointsRoundTripAndAFillHasNoOrificeOrRotation) {
    TempDir dir;
    CampaignDb db = CampaignDb::open(dir / "c.db");
    TaskSpec fill = fill_spec("rod", 7);
    fill.point.orifice_mm = 99;  // a fill has neither: stored as NULL whatever the point says
    fill.point.rotation_hz = 9;
    const TaskSpec discharge = discharge_spec(fill_spec("rod", 7), 36.5, 0.16);
    db.upsert_tasks({fill, discharge});

    const auto stored_fill = db.task(fill.id), stored_discharge = db.task(discharge.id);
    ASSERT_TRUE(stored_fill && stored_discharge);
    EXPECT_EQ(stored_fill->point, (silo::CampaignPoint{"rod", 2.5, 0.0, 0.0, 7}));
    EXPECT_EQ(stored_discharge->point, (silo::CampaignPoint{"rod", 2.5, 36.5, 0.16, 7}));
    Statement q = db.connection().prepare("SELECT orifice_mm IS NULL, rotation_hz IS NULL FROM tasks WHERE id = ?1");
    q.bind_all(fill.id);
    ASSERT_TRUE(q.step());
    EXPECT_EQ(q.get<int>(0), 1);
    EXPECT_EQ(q.get<int>(1), 1);
}

TEST(CampaignDb, UpsertChecksDependenciesAtCommit) {
    TempDir dir;
    CampaignDb db = CampaignDb::open(dir / "c.db");
    const TaskSpec fill = fill_spec("rod", 0);
    // A discharge listed before its fill is fine: the key is checked at commit.
    EXPECT_EQ(db.upsert_tasks({discharge_spec(fill, 10, 0), fill}), 2);
    // A dependency on nothing is refused as a whole.
    TaskSpec orphan = discharge_spec(fill_spec("rod", 7), 10, 0);
    EXPECT_THROW(db.upsert_tasks({fill_spec("sphere", 3), orphan}), SqliteError);
    EXPECT_EQ(db.counts_by_state().total(), 2);
}

TEST(CampaignDb, ClaimsRespectDependenciesAndKindFilter) {
    TempDir dir;
    CampaignDb db = CampaignDb::open(dir / "c.db");
    // Discharges inserted first, so "oldest" alone would pick one of them.
    std::vector<TaskSpec> specs = small_campaign(1, {10}, {0, 0.32});
    std::rotate(specs.begin(), specs.begin() + 2, specs.end());
    db.upsert_tasks(specs);

    EXPECT_FALSE(db.claim_next("w", TaskKind::discharge));  // no fill is done yet
    const auto first = db.claim_next("w");
    const auto second = db.claim_next("w");
    ASSERT_TRUE(first && second);
    EXPECT_EQ(first->kind, TaskKind::fill);
    EXPECT_EQ(second->kind, TaskKind::fill);
    EXPECT_EQ(first->state, TaskState::running);
    EXPECT_EQ(first->attempts, 1);
    EXPECT_EQ(first->worker, "w");
    EXPECT_FALSE(db.claim_next("w"));  // both fills running: every discharge waits

    ASSERT_TRUE(db.complete(second->id, "w", sample_output(0)));
    std::set<std::string> discharges;
    while (const auto next = db.claim_next("w")) {
        EXPECT_EQ(next->kind, TaskKind::discharge);
        EXPECT_EQ(next->depends_on, second->id);
        discharges.insert(next->id);
    }
    EXPECT_EQ(discharges.size(), 2u);
    EXPECT_FALSE(db.claim_next("w", TaskKind::fill));
}

// Three discharges of one fill, added largest first: the oldest first, or the fewest grains
// first (equal counts in the order added); a fill of more grains still comes before them.
TEST(CampaignDb, ClaimOrderOldestOrFewestParticles) {
    for (const ClaimOrder order : {ClaimOrder::oldest, ClaimOrder::fewest_particles}) {
        TempDir dir;
        CampaignDb db = CampaignDb::open(dir / "c.db");
        TaskSpec fill = fill_spec("rod", 0);
        fill.params["run"] = {{"particles", {{"count", 50000}}}};
        std::vector<TaskSpec> specs = {fill};
        for (const auto& [d, count] : std::vector<std::pair<double, int>>{{60, 22500}, {54, 10000}, {48, 10000}}) {
            TaskSpec t = discharge_spec(fill, d, 0.32);
            t.params["run"] = {{"particles", {{"count", count}}}};
            specs.push_back(t);
        }
        db.upsert_tasks(specs);
        const auto first = db.claim_next("w", std::nullopt, nullptr, order);
        ASSERT_TRUE(first);
        EXPECT_EQ(first->kind, TaskKind::fill);
        ASSERT_TRUE(db.complete(first->id, "w", sample_output(0)));
        std::vector<double> orifices;
        while (const auto next = db.claim_next("w", std::nullopt, nullptr, order))
            orifices.push_back(next->point.orifice_mm);
        if (order == ClaimOrder::oldest)
            EXPECT_EQ(orifices, (std::vector<double>{60, 54, 48}));
        else
            EXPECT_EQ(orifices, (std::vector<double>{54, 48, 60}));
    }
}

TEST(CampaignDb, CompleteWritesResultsAndStateTogether) {
    TempDir dir;
    CampaignDb db = CampaignDb::open(dir / "c.db");
    db.upsert_tasks({fill_spec("rod", 0)});
    const auto task = db.claim_next("w1");
    ASSERT_TRUE(task);

    EXPECT_FALSE(db.complete(task->id, "w2", sample_output(1)));  // not its task
    EXPECT_FALSE(db.complete("no-such-task", "w1", sample_output(1)));
    EXPECT_EQ(count_rows(db, "results"), 0);

    ASSERT_TRUE(db.complete(task->id, "w1", sample_output(0.25)));
    EXPECT_FALSE(db.complete(task->id, "w1", sample_output(1)));  // done already
    EXPECT_EQ(db.task(task->id)->state, TaskState::done);
    ASSERT_TRUE(db.task(task->id)->finished_at);

    const std::vector<ResultRow> rows = db.results();
    ASSERT_EQ(rows.size(), 1u);
    EXPECT_EQ(rows[0].task.id, task->id);
    EXPECT_EQ(rows[0].task.point.shape, "rod");
    EXPECT_EQ(rows[0].result.q_kg_s, 0.25);
    EXPECT_EQ(rows[0].result.exits, 4321);
    EXPECT_EQ(rows[0].result.classification, "intermittent");
    EXPECT_EQ(rows[0].result.json["note"], "sample");
    EXPECT_EQ(db.orifice_averages(task->id).size(), 2u);
    EXPECT_FALSE(db.orifice_averages(task->id)[1].error);  // v_z had none
    EXPECT_EQ(db.aeff_profile(task->id).size(), 2u);
    EXPECT_EQ(db.artifacts(task->id).at(0).size_bytes, 1234);
    EXPECT_EQ(events_of_kind(db.events(task->id), "complete_refused"), 2);
}

TEST(CampaignDb, AFailureInsideCompleteLeavesNothingBehind) {
    TempDir dir;
    CampaignDb db = CampaignDb::open(dir / "c.db");
    db.upsert_tasks({fill_spec("rod", 0)});
    const auto task = db.claim_next("w");
    ASSERT_TRUE(task);
    const auto nothing_written = [&] {
        EXPECT_EQ(db.task(task->id)->state, TaskState::running);
        for (const char* table : {"results", "orifice_averages", "aeff_profiles", "artifacts"})
            EXPECT_EQ(count_rows(db, table), 0) << table;
        EXPECT_EQ(events_of_kind(db.events(task->id), "done"), 0);
    };

    // A crash after every write, just before COMMIT.
    db.set_fault_hook([](std::string_view operation) {
        if (operation == "complete") throw std::runtime_error("injected failure");
    });
    EXPECT_THROW(db.complete(task->id, "w", sample_output(1)), std::runtime_error);
    nothing_written();

    // A constraint violation half-way through (a quantity twice).
    db.set_fault_hook(nullptr);
    TaskOutput duplicate = sample_output(1);
    duplicate.orifice_averages.push_back({"phi", 0.6, std::nullopt});
    EXPECT_THROW(db.complete(task->id, "w", duplicate), SqliteError);
    nothing_written();

    // The task is still the worker's, and completes normally.
    EXPECT_TRUE(db.complete(task->id, "w", sample_output(1)));
    EXPECT_EQ(count_rows(db, "results"), 1);
    EXPECT_TRUE(db.integrity_ok());
}

TEST(CampaignDb, FailuresRetryUntilMaxAttempts) {
    TempDir dir;
    CampaignDb db = CampaignDb::open(dir / "c.db");
    TaskSpec spec = fill_spec("rod", 0);
    spec.max_attempts = 2;
    db.upsert_tasks({spec});

    auto task = db.claim_next("w");
    EXPECT_FALSE(db.fail(task->id, "other", "not mine"));  // refused, nothing changes
    EXPECT_EQ(db.fail(task->id, "w", "NaN in velocities"), TaskState::pending);
    EXPECT_EQ(db.task(task->id)->attempts, 1);
    EXPECT_EQ(db.task(task->id)->error, "NaN in velocities");

    task = db.claim_next("w");
    ASSERT_TRUE(task);
    EXPECT_EQ(task->attempts, 2);
    EXPECT_EQ(db.fail(task->id, "w", "out of disk"), TaskState::failed);
    EXPECT_FALSE(db.claim_next("w"));
    EXPECT_EQ(db.counts_by_state().failed, 1);
    EXPECT_EQ(db.tasks(TaskState::failed).at(0).error, "out of disk");
    EXPECT_FALSE(db.fail(task->id, "w", "again"));  // no longer running

    EXPECT_EQ(db.retry_failed(), 1);
    const Task retried = *db.task(task->id);
    EXPECT_EQ(retried.state, TaskState::pending);
    EXPECT_EQ(retried.attempts, 0);
    EXPECT_EQ(db.retry_failed(), 0);
    EXPECT_TRUE(db.claim_next("w"));
}

TEST(CampaignDb, StaleTasksGoBackToPending) {
    TempDir dir;
    FakeClock clock;
    CampaignDb db = CampaignDb::open(dir / "c.db", clock.options());
    db.upsert_tasks({fill_spec("rod", 0), fill_spec("rod", 1), fill_spec("rod", 2)});
    const auto dead = db.claim_next("dead-worker");
    const auto alive = db.claim_next("live-worker");
    const auto also_dead = db.claim_next("other-dead-worker");
    ASSERT_TRUE(dead && alive && also_dead);

    clock.advance(50s);
    EXPECT_TRUE(db.heartbeat(alive->id, "live-worker"));
    EXPECT_FALSE(db.heartbeat(alive->id, "dead-worker"));
    clock.advance(20s);  // dead: 70 s without a heartbeat, alive: 20 s

    EXPECT_TRUE(db.requeue_stale(5min).empty());
    const std::vector<std::string> requeued = db.requeue_stale(60s);
    ASSERT_EQ(requeued, (std::vector<std::string>{dead->id, also_dead->id}));

    const Task back = *db.task(dead->id);
    EXPECT_EQ(back.state, TaskState::pending);
    EXPECT_EQ(back.attempts, 0);  // the dead worker's attempt is not held against the task
    EXPECT_NE(back.error->find("dead-worker"), std::string::npos);
    EXPECT_EQ(events_of_kind(db.events(dead->id), "requeued_stale"), 1);
    EXPECT_EQ(db.task(alive->id)->state, TaskState::running);

    // The presumed-dead worker wakes up: it has lost the task and cannot record results.
    EXPECT_FALSE(db.heartbeat(dead->id, "dead-worker"));
    EXPECT_FALSE(db.complete(dead->id, "dead-worker", sample_output(1)));
    const auto again = db.claim_next("new-worker");
    ASSERT_TRUE(again);
    EXPECT_EQ(again->id, dead->id);
    EXPECT_EQ(again->attempts, 1);
}

TEST(CampaignDb, ThreadsSharingOneConnectionTakeTurns) {
    TempDir dir;
    CampaignDb db = CampaignDb::open(dir / "c.db");
    db.upsert_tasks(small_campaign(2, {10, 20}, {0, 0.5}));
    std::atomic<int> completed = 0;
    std::vector<std::thread> threads;
    for (int t = 0; t < 4; ++t)
        threads.emplace_back([&, t] {
            const std::string worker = "thread-" + std::to_string(t);
            for (int idle = 0; idle < 1000;) {
                if (const auto task = db.claim_next(worker)) {
                    completed += db.complete(task->id, worker, sample_output(1));
                } else if (db.counts_by_state().pending == 0) {
                    break;
                } else {
                    ++idle;
                    std::this_thread::sleep_for(1ms);
                }
            }
        });
    for (std::thread& thread : threads) thread.join();
    EXPECT_EQ(completed, 20);
    EXPECT_EQ(db.counts_by_state().done, 20);
}

// ---- Several processes on one file ------------------------------------------------------------

// Claims and completes until nothing is left; the exit code says how it went.
int claim_until_empty(const fs::path& path, const std::string& worker) {
    try {
        CampaignDb db = CampaignDb::open(path);
        for (int idle = 0; idle < 5000;) {
            if (const auto task = db.claim_next(worker)) {
                ::usleep(2000);  // "work", so that the processes interleave
                TaskOutput out;
                out.result.json = {{"claimed_by", worker}, {"attempts", task->attempts}};
                if (!db.complete(task->id, worker, out)) return 2;
            } else if (db.counts_by_state().pending == 0) {
                return 0;
            } else {
                ++idle;  // fills still running elsewhere
                ::usleep(500);
            }
        }
        return 3;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "%s: %s\n", worker.c_str(), e.what());
        return 1;
    }
}

// Forks `count` children running `body(i)`, released together, and returns their exit codes.
template <typename Body>
std::vector<int> run_processes(int count, Body body) {
    int gate[2];
    EXPECT_EQ(::pipe(gate), 0);
    std::fflush(nullptr);  // or buffered output would be written once per child
    std::vector<pid_t> children;
    for (int i = 0; i < count; ++i) {
        const pid_t pid = ::fork();
        if (pid == 0) {
            ::close(gate[1]);
            char byte;
            (void)!::read(gate[0], &byte, 1);  // returns at EOF, when the parent opens the gate
            ::_exit(body(i));                  // no destructors, no gtest in the child
        }
        children.push_back(pid);
    }
    ::close(gate[0]);
    ::close(gate[1]);
    std::vector<int> codes;
    for (pid_t pid : children) {
        int status = 0;
        ::waitpid(pid, &status, 0);
        codes.push_back(WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status));
    }
    return codes;
}

TEST(ConcurrentProcesses, EveryTaskIsClaimedExactlyOnce) {
    TempDir dir;
    const fs::path path = dir / "campaign.db";
    const std::vector<TaskSpec> specs = small_campaign(3, {10, 20, 30}, {0, 0.32, 0.64});
    {
        // Closed before fork(): SQLite connections must not cross a fork.
        CampaignDb db = CampaignDb::open(path);
        ASSERT_EQ(db.upsert_tasks(specs), 60);
    }
    const int workers = 6;
    const std::vector<int> codes = run_processes(workers, [&](int i) {
        return claim_until_empty(path, "proc-" + std::to_string(i));
    });
    for (int code : codes) EXPECT_EQ(code, 0);

    CampaignDb db = CampaignDb::open(path);
    EXPECT_EQ(db.counts_by_state().done, 60);
    std::map<std::string, std::string> claimed_by;  // task -> worker, from the event log
    std::map<std::string, int64_t> claimed_at, done_at;  // event ids: the order of commits
    for (const Event& e : db.events()) {
        if (e.kind == "claimed") {
            EXPECT_FALSE(claimed_by.count(*e.task_id)) << *e.task_id << " claimed twice";
            claimed_by[*e.task_id] = *e.worker;
            claimed_at[*e.task_id] = e.id;
        } else if (e.kind == "done") {
            done_at[*e.task_id] = e.id;
        }
    }
    EXPECT_EQ(claimed_by.size(), specs.size());
    std::set<std::string> workers_seen;
    for (const ResultRow& row : db.results()) {
        EXPECT_EQ(row.task.attempts, 1);
        EXPECT_EQ(row.result.json["claimed_by"], claimed_by[row.task.id]);  // recorded by the child
        workers_seen.insert(claimed_by[row.task.id]);
        if (row.task.depends_on) {  // a discharge starts only after its fill was done
            EXPECT_GT(claimed_at[row.task.id], done_at[*row.task.depends_on]);
        }
    }
    std::printf("tasks spread over %zu of %d processes\n", workers_seen.size(), workers);
    EXPECT_TRUE(db.integrity_ok());
}

TEST(ConcurrentProcesses, OpeningANewFileTogetherMigratesOnceAndInsertsOnce) {
    TempDir dir;
    const fs::path path = dir / "campaign.db";
    const std::vector<TaskSpec> specs = small_campaign(1, {10, 20}, {0, 1});  // 10 tasks
    const std::vector<int> added = run_processes(6, [&](int) {
        try {
            return CampaignDb::open(path).upsert_tasks(specs);  // the exit code: tasks added
        } catch (const std::exception& e) {
            std::fprintf(stderr, "%s\n", e.what());
            return 100;
        }
    });
    int total = 0;
    for (int n : added) {
        EXPECT_LE(n, 10);
        total += n;
    }
    EXPECT_EQ(total, 10);
    CampaignDb db = CampaignDb::open(path);
    EXPECT_EQ(db.counts_by_state().pending, 10);
    EXPECT_EQ(schema_version(db.connection()), latest_schema_version());
    EXPECT_TRUE(db.integrity_ok());
}

TEST(ConcurrentProcesses, AWorkerKilledInsideCompleteLosesNothingCommitted) {
    TempDir dir;
    const fs::path path = dir / "campaign.db";
    FakeClock clock;
    CampaignDb::open(path, clock.options()).upsert_tasks({fill_spec("rod", 0)});

    // The child dies with SIGKILL holding the write transaction, every result row written.
    const std::vector<int> codes = run_processes(1, [&](int) {
        CampaignDb db = CampaignDb::open(path, clock.options());
        const auto task = db.claim_next("doomed");
        db.set_fault_hook([](std::string_view operation) {
            if (operation == "complete") ::raise(SIGKILL);
        });
        db.complete(task->id, "doomed", sample_output(1));
        return 0;
    });
    EXPECT_EQ(codes, std::vector<int>{128 + SIGKILL});

    CampaignDb db = CampaignDb::open(path, clock.options());
    EXPECT_TRUE(db.integrity_ok());
    const Task task = *db.task("fill-rod-s0");
    EXPECT_EQ(task.state, TaskState::running);  // the claim was committed, the completion not
    for (const char* table : {"results", "orifice_averages", "aeff_profiles", "artifacts"})
        EXPECT_EQ(count_rows(db, table), 0) << table;
    clock.advance(1h);
    EXPECT_EQ(db.requeue_stale(60s), std::vector<std::string>{task.id});
    ASSERT_TRUE(db.claim_next("survivor"));
    EXPECT_TRUE(db.complete(task.id, "survivor", sample_output(1)));
}

// ---- Export -----------------------------------------------------------------------------------

// RFC 4180 reader, independent of the writer under test.
std::vector<std::vector<std::string>> parse_csv(const std::string& text) {
    std::vector<std::vector<std::string>> rows(1);
    std::string field;
    bool quoted = false, field_started = false;
    for (size_t i = 0; i < text.size(); ++i) {
        const char c = text[i];
        if (quoted) {
            if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') field += '"', ++i;
            else if (c == '"') quoted = false;
            else field += c;
        } else if (c == '"' && !field_started) {
            quoted = field_started = true;
        } else if (c == ',') {
            rows.back().push_back(field), field.clear(), field_started = false;
        } else if (c == '\n') {
            rows.back().push_back(field), field.clear(), field_started = false;
            rows.emplace_back();
        } else {
            field += c, field_started = true;
        }
    }
    if (rows.back().empty()) rows.pop_back();
    return rows;
}

TEST(Export, CsvFieldQuoting) {
    EXPECT_EQ(csv_field("plain"), "plain");
    EXPECT_EQ(csv_field(""), "");
    EXPECT_EQ(csv_field("a,b"), "\"a,b\"");
    EXPECT_EQ(csv_field("say \"hi\""), "\"say \"\"hi\"\"\"");
    EXPECT_EQ(csv_field("two\nlines"), "\"two\nlines\"");
    EXPECT_EQ(csv_field("cr\r"), "\"cr\r\"");
}

// What a spreadsheet would run as a formula is written as text (docs/security.md, rule 6); the
// same characters inside a cell, or a cell that only looks like a number, stay as they are.
TEST(Export, CsvFormulasAreWrittenAsText) {
    EXPECT_EQ(csv_field("=HYPERLINK(\"http://x\")"), "\"'=HYPERLINK(\"\"http://x\"\")\"");
    EXPECT_EQ(csv_field("+1+2"), "\"'+1+2\"");
    EXPECT_EQ(csv_field("-2+3"), "\"'-2+3\"");
    EXPECT_EQ(csv_field("@SUM(A1)"), "\"'@SUM(A1)\"");
    EXPECT_EQ(csv_field("\t=1"), "\"'\t=1\"");
    EXPECT_EQ(csv_field("a=b+c@d-e"), "a=b+c@d-e");
    EXPECT_EQ(csv_field("3.3"), "3.3");
}

TEST(Export, CsvRoundTripsAwkwardText) {
    TempDir dir;
    CampaignDb db = CampaignDb::open(dir / "c.db");
    const std::vector<std::string> messages = {"comma, inside", "a \"quoted\" word",
                                               "line one\nline two", "all, \"of\"\r\nthem", ""};
    for (const std::string& m : messages) db.log_event("note", m);

    std::ostringstream out;
    db.export_table("events", ExportFormat::csv, out);
    const auto rows = parse_csv(out.str());
    ASSERT_EQ(rows.size(), messages.size() + 1);
    EXPECT_EQ(rows[0], (std::vector<std::string>{"id", "at", "task_id", "worker", "kind",
                                                 "message"}));
    for (size_t i = 0; i < messages.size(); ++i) {
        ASSERT_EQ(rows[i + 1].size(), 6u);
        EXPECT_EQ(rows[i + 1][5], messages[i]);
        EXPECT_EQ(rows[i + 1][2], "");  // NULL task_id
    }
}

TEST(Export, JsonIsAnArrayOfObjectsWithJsonColumnsEmbedded) {
    TempDir dir;
    CampaignDb db = CampaignDb::open(dir / "c.db");
    db.upsert_tasks(small_campaign(1, {10}, {0.32}));
    while (const auto task = db.claim_next("w")) db.complete(task->id, "w", sample_output(0.125));

    std::ostringstream tasks_out, results_out, empty_out;
    db.export_table("tasks", ExportFormat::json, tasks_out);
    const json tasks = json::parse(tasks_out.str());
    ASSERT_TRUE(tasks.is_array());
    ASSERT_EQ(tasks.size(), 4u);
    EXPECT_EQ(tasks[0]["params"]["N"], 1000);  // an object, not a string
    EXPECT_TRUE(tasks[0]["orifice_mm"].is_null());
    EXPECT_EQ(tasks[2]["orifice_mm"], 10.0);

    db.export_table("results_with_params", ExportFormat::json, results_out);
    const json results = json::parse(results_out.str());
    ASSERT_EQ(results.size(), 4u);
    EXPECT_EQ(results[0]["q_kg_s"], 0.125);
    EXPECT_EQ(results[0]["json"]["note"], "sample");

    db.export_table("campaign", ExportFormat::json, empty_out);
    EXPECT_EQ(json::parse(empty_out.str()), json::array());
    std::ostringstream csv;
    db.export_table("results_with_params", ExportFormat::csv, csv);
    EXPECT_EQ(parse_csv(csv.str()).size(), 5u);

    std::ostringstream ignored;
    EXPECT_THROW(db.export_table("tasks; DROP TABLE tasks", ExportFormat::csv, ignored),
                 std::invalid_argument);
    EXPECT_THROW(db.export_table("sqlite_sequence", ExportFormat::csv, ignored),
                 std::invalid_argument);
    EXPECT_EQ(export_format_from_string("json"), ExportFormat::json);
    EXPECT_THROW(export_format_from_string("xml"), std::invalid_argument);
}

TEST(Integrity, FreshAndBusyDatabasesAreOk) {
    TempDir dir;
    CampaignDb db = CampaignDb::open(dir / "c.db");
    EXPECT_TRUE(db.integrity_ok());
    db.upsert_tasks(small_campaign(2, {10, 20}, {0, 1}));
    while (const auto task = db.claim_next("w")) db.complete(task->id, "w", sample_output(1));
    EXPECT_TRUE(db.integrity_ok());
    // A dangling reference (possible only with foreign keys switched off) is reported.
    db.connection().exec("PRAGMA foreign_keys = OFF");
    db.connection().exec("INSERT INTO results (task_id) VALUES ('ghost')");
    EXPECT_FALSE(db.integrity_ok());
}

}  // namespace
}  // namespace silo::db
