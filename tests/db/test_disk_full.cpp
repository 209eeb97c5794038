// A write that finds no space, as the database sees it (docs/security.md, rule 5): the one rule
// that tells a full disk (db/disk_full.hpp) from every other failure, SQLite's errors carrying
// the system's reason that "disk I/O error" leaves out, and the writes of results from elsewhere
// (a Slurm element's) that a full disk must leave as they were.
#include <gtest/gtest.h>
#include <sqlite3.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <stdexcept>
#include <string>

#include "db/campaign_db.hpp"
#include "db/disk_full.hpp"
#include "db/sqlite.hpp"
#include "tests/common/temp_dir.hpp"

namespace silo::db {
namespace {

using silo::test::TempDir;

TEST(DiskFull, TheSystemsAndSqlitesWordsForNoSpace) {
    for (const char* text : {"cannot write 'x': No space left on device", "write failed: Disk quota exceeded",
                             "cannot flush out/run.h5 (HDF5: file write failed: File too large)",
                             "sqlite error 13 (database or disk is full): database or disk is full"})
        EXPECT_TRUE(is_disk_full(std::string_view(text))) << text;
    for (const char* text : {"cannot write 'x': Permission denied", "disk I/O error", "Input/output error",
                             "run failed: the particles overlap", ""})
        EXPECT_FALSE(is_disk_full(std::string_view(text))) << text;
}

TEST(DiskFull, SqliteErrorsByTheirCodesAndTheSystemsErrno) {
    EXPECT_TRUE(is_disk_full(SqliteError(SQLITE_FULL, "database or disk is full", "COMMIT")));
    EXPECT_TRUE(is_disk_full(SqliteError(SQLITE_IOERR_WRITE, "disk I/O error", "COMMIT", EFBIG)));
    EXPECT_TRUE(is_disk_full(SqliteError(SQLITE_IOERR_SHMSIZE, "disk I/O error", "", ENOSPC)));
    EXPECT_TRUE(is_disk_full(SqliteError(SQLITE_IOERR_FSYNC, "disk I/O error", "", EDQUOT)));
    // A write refused for no reason the system gave: no retry succeeds before someone acts.
    EXPECT_TRUE(is_disk_full(SqliteError(SQLITE_IOERR_WRITE, "disk I/O error", "COMMIT")));
    // A disk that is broken, not full; a busy or read-only database; a read that failed.
    EXPECT_FALSE(is_disk_full(SqliteError(SQLITE_IOERR_WRITE, "disk I/O error", "COMMIT", EIO)));
    EXPECT_FALSE(is_disk_full(SqliteError(SQLITE_IOERR_READ, "disk I/O error", "SELECT 1")));
    EXPECT_FALSE(is_disk_full(SqliteError(SQLITE_BUSY, "database is locked", "BEGIN IMMEDIATE")));
    EXPECT_FALSE(is_disk_full(SqliteError(SQLITE_READONLY, "attempt to write a readonly database", "")));
    EXPECT_FALSE(is_disk_full(std::runtime_error("runner error: no such task")));
    EXPECT_TRUE(
        is_disk_full(std::runtime_error("analysis failed: cannot write 'cg_fields.h5': No space left on device")));
}

// A write past a file-size limit (`ulimit -f`, SIGXFSZ ignored: EFBIG, as a full disk gives
// ENOSPC) reaches SQLite as SQLITE_IOERR_WRITE, "disk I/O error"; the error names the system's
// reason and is a full disk. In a child process: the limit would hold for the whole test binary.
TEST(DiskFull, AWritePastAFileSizeLimitIsAFullDiskWithTheSystemsReason) {
    TempDir dir("disk_full");
    CampaignDb::open(dir / "c.db");  // the file and its schema, before the limit
    const pid_t child = fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
        std::signal(SIGXFSZ, SIG_IGN);
        CampaignDb db = CampaignDb::open(dir / "c.db");
        const rlimit limit{64 << 10, 64 << 10};
        setrlimit(RLIMIT_FSIZE, &limit);
        try {
            db.log_event("note", std::string(1 << 20, 'x'));
            _exit(10);  // written: no limit
        } catch (const SqliteError& e) {
            const bool named = std::string(e.what()).find("File too large") != std::string::npos;
            _exit(e.system_errno() == EFBIG && named && is_disk_full(e) ? 0 : 11);
        } catch (...) {
            _exit(12);
        }
    }
    int status = 0;
    ASSERT_EQ(waitpid(child, &status, 0), child);
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 0) << "10: written past the limit; 11: no EFBIG in the error; 12: another error";
}

TaskSpec fill(const std::string& id) {
    TaskSpec spec;
    spec.id = id;
    spec.kind = TaskKind::fill;
    spec.params = {{"label", id}};
    spec.point.shape = "sphere";
    spec.point.aspect_ratio = 1.0;
    spec.max_attempts = 2;
    return spec;
}

ExternalResult slurm_result(bool done) {
    ExternalResult r;
    r.worker = "slurm:1_0:node";
    r.claim_kind = "slurm_ingest";
    r.claim_message = "result of Slurm job 1_0";
    if (done) {
        r.output.emplace();
        r.output->result.q_kg_s = 0.1;
        r.output->orifice_averages = {{"phi", 0.55, 0.01}};
    } else {
        r.reason = "run failed: blew up";
    }
    return r;
}

// The claim and the result in one transaction: a failure before its commit (a full disk) leaves
// the task pending with no attempt, never claimed without its result.
TEST(ExternalResults, AreRecordedWithTheirClaimOrNotAtAll) {
    TempDir dir("disk_full");
    CampaignDb db = CampaignDb::open(dir / "c.db");
    db.upsert_tasks({fill("a"), fill("b")});
    db.set_fault_hook([](std::string_view operation) {
        if (operation == "record_external") throw SqliteError(SQLITE_FULL, "database or disk is full", "COMMIT");
    });
    EXPECT_THROW(db.record_external("a", slurm_result(true)), SqliteError);
    EXPECT_EQ(db.task("a")->state, TaskState::pending);
    EXPECT_EQ(db.task("a")->attempts, 0);
    EXPECT_TRUE(db.results().empty());
    EXPECT_TRUE(db.events("a").empty());

    db.set_fault_hook(nullptr);
    EXPECT_EQ(db.record_external("a", slurm_result(true)), TaskState::done);
    EXPECT_EQ(db.task("a")->attempts, 1);
    EXPECT_EQ(db.task("a")->worker, "slurm:1_0:node");
    EXPECT_EQ(db.orifice_averages("a").size(), 1u);
    EXPECT_FALSE(db.record_external("a", slurm_result(true)));  // not pending: nothing written
    EXPECT_EQ(db.results().size(), 1u);

    EXPECT_EQ(db.record_external("b", slurm_result(false)), TaskState::pending);  // 1 of 2 attempts
    EXPECT_EQ(db.task("b")->error, "run failed: blew up");
    EXPECT_EQ(db.record_external("b", slurm_result(false)), TaskState::failed);
}

TEST(ImportedEvents, AreAddedOnceWithTheirOwnTimesAndWorkers) {
    TempDir dir("disk_full");
    CampaignDb db = CampaignDb::open(dir / "c.db");
    db.upsert_tasks({fill("a")});
    Event note;
    note.at = from_iso8601("2024-05-01T12:00:00.250Z");
    note.task_id = "a";
    note.worker = "slurm:1_0:node";
    note.kind = "resume_failed";
    note.message = "checkpoint missing: starts afresh";
    Event other = note;
    other.message = "another note";
    EXPECT_EQ(db.import_events({note}), 1);
    EXPECT_EQ(db.import_events({note, other}), 1);
    const std::vector<Event> events = db.events("a");
    ASSERT_EQ(events.size(), 2u);
    EXPECT_EQ(to_iso8601(events[0].at), "2024-05-01T12:00:00.250Z");
    EXPECT_EQ(events[0].worker, "slurm:1_0:node");
    EXPECT_EQ(events[0].message, "checkpoint missing: starts afresh");
    EXPECT_EQ(events[1].message, "another note");
}

}  // namespace
}  // namespace silo::db
