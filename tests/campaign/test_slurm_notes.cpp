// The Slurm worker's notes (campaign/slurm_notes.hpp): written beside a task's run, moved into the
// database's events by `campaign sync`, each once. The file comes back from disk, so it is read
// as input: a link, a FIFO, an oversized file, a shape or kind the worker never writes is refused
// (and removed, with an event saying why); control characters and ANSI escapes in its text are
// removed before the text reaches the database.
#include "campaign/slurm_notes.hpp"

#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "db/campaign_db.hpp"
#include "tests/common/temp_dir.hpp"

namespace silo::campaign::slurm {
namespace {

namespace fs = std::filesystem;
using silo::test::TempDir;

void write_file(const fs::path& path, const std::string& text) { std::ofstream(path) << text; }

std::string note_file(const std::string& kind, const std::string& message,
                      const std::string& at = "2024-05-01T12:00:00.000Z") {
    return R"({"notes": [{"at": ")" + at + R"(", "worker": "slurm:1_0:node", "kind": ")" + kind + R"(", "message": ")" +
           message + R"("}]})";
}

class WorkerNotes : public ::testing::Test {
protected:
    TempDir dir{"slurm_notes"};
    fs::path task_dir = dir / "tasks" / "t1";
    fs::path file = task_dir / "slurm_notes.json";
    db::CampaignDb db = [this] {
        fs::create_directories(task_dir);
        db::CampaignDb d = db::CampaignDb::open(dir / "campaign.db");
        db::TaskSpec spec;
        spec.id = "t1";
        spec.kind = db::TaskKind::fill;
        spec.point.shape = "sphere";
        spec.point.aspect_ratio = 1.0;
        d.upsert_tasks({spec});
        return d;
    }();
    std::ostringstream out;

    std::vector<db::Event> events_of(const std::string& kind) {
        std::vector<db::Event> found;
        for (const db::Event& e : db.events("t1"))
            if (e.kind == kind) found.push_back(e);
        return found;
    }
    // Imports the file and expects it refused with `words` said, nothing imported, the file gone.
    void expect_refused(const std::string& words) {
        import_worker_notes(db, task_dir, "t1", out);
        EXPECT_NE(out.str().find("refused: tasks/t1/slurm_notes.json"), std::string::npos) << out.str();
        EXPECT_NE(out.str().find(words), std::string::npos) << out.str();
        const auto refused = events_of("slurm_notes_refused");
        ASSERT_EQ(refused.size(), 1u);
        EXPECT_NE(refused[0].message.find(words), std::string::npos) << refused[0].message;
        EXPECT_TRUE(events_of("resume_failed").empty());
        EXPECT_FALSE(fs::exists(fs::symlink_status(file)));
        EXPECT_FALSE(fs::exists(fs::symlink_status(task_dir / "slurm_notes.syncing.json")));
    }
};

TEST_F(WorkerNotes, WrittenByTheWorkerTheyBecomeEventsOnce) {
    add_worker_note(task_dir, "slurm:7_0:node", {"resume_failed", "checkpoint missing: starts afresh"});
    add_worker_note(task_dir, "slurm:7_0:node", {"resume_fallback", "resumes from the older one"});
    std::ostringstream written;
    written << std::ifstream(file).rdbuf();
    import_worker_notes(db, task_dir, "t1", out);
    EXPECT_EQ(out.str(), "");
    const auto failed = events_of("resume_failed");
    ASSERT_EQ(failed.size(), 1u);
    EXPECT_EQ(failed[0].message, "checkpoint missing: starts afresh");
    EXPECT_EQ(failed[0].worker, "slurm:7_0:node");
    EXPECT_EQ(events_of("resume_fallback").size(), 1u);
    EXPECT_FALSE(fs::exists(file));
    // A sync that stopped after its commit leaves its copy (and a worker may have written more
    // meanwhile): read again, nothing is added twice.
    write_file(task_dir / "slurm_notes.syncing.json", written.str());
    write_file(file, note_file("resume_failed", "a later note"));
    import_worker_notes(db, task_dir, "t1", out);
    EXPECT_EQ(events_of("resume_failed").size(), 2u);
    EXPECT_EQ(events_of("resume_fallback").size(), 1u);
    EXPECT_EQ(events_of("resume_failed").back().message, "a later note");
    import_worker_notes(db, task_dir, "t1", out);
    EXPECT_EQ(events_of("resume_failed").size(), 2u);
}

TEST_F(WorkerNotes, ControlCharactersAndEscapesAreRemovedFromTheirText) {
    write_file(file, note_file("resume_failed", R"(\u001b[31mred\u001b[0m\u0007 bell\u009b2J\ttab\nline é)"));
    import_worker_notes(db, task_dir, "t1", out);
    const auto notes = events_of("resume_failed");
    ASSERT_EQ(notes.size(), 1u);
    EXPECT_EQ(notes[0].message, "[31mred[0m bell2J tab line é");
}

TEST_F(WorkerNotes, LongTextIsCutBetweenCharacters) {
    std::string message;
    for (int k = 0; k < 600; ++k) message += "é";  // 2 bytes each
    write_file(file, note_file("resume_failed", "x" + message));
    import_worker_notes(db, task_dir, "t1", out);
    const auto notes = events_of("resume_failed");
    ASSERT_EQ(notes.size(), 1u);
    EXPECT_EQ(notes[0].message, "x" + message.substr(0, 998));
}

TEST_F(WorkerNotes, ALinkIsRefusedAndItsTargetLeftAlone) {
    write_file(dir / "elsewhere.json", note_file("resume_failed", "from elsewhere"));
    fs::create_symlink(dir / "elsewhere.json", file);
    expect_refused("is a symbolic link");
    EXPECT_TRUE(fs::exists(dir / "elsewhere.json"));
}

TEST_F(WorkerNotes, AFifoIsRefusedWithoutBlocking) {
    ASSERT_EQ(mkfifo(file.c_str(), 0600), 0);
    expect_refused("is not a plain file");
}

TEST_F(WorkerNotes, AFileLargerThanAWorkerWritesIsRefused) {
    write_file(file, note_file("resume_failed", std::string(70000, 'x')));
    expect_refused("more than the 65536 a worker writes");
}

TEST_F(WorkerNotes, ShapesAndKindsAWorkerNeverWritesAreRefused) {
    write_file(file, note_file("done", "x"));
    expect_refused("is of kind 'done'");
}

TEST_F(WorkerNotes, ATimeThatIsNoTimeIsRefused) {
    write_file(file, note_file("resume_failed", "x", "yesterday"));
    expect_refused("has the time 'yesterday'");
}

TEST_F(WorkerNotes, MoreNotesThanAWorkerWritesAreRefused) {
    std::string notes = R"({"notes": [)";
    for (int k = 0; k < 101; ++k)
        notes += std::string(k ? "," : "") +
                 R"({"at": "2024-05-01T12:00:00.000Z", "worker": "w", "kind": "resume_failed", "message": "m"})";
    write_file(file, notes + "]}");
    expect_refused("holds 101 notes, at most 100");
}

TEST_F(WorkerNotes, TextThatIsNotJsonIsRefused) {
    write_file(file, R"({"notes": [], "notes": []})");
    expect_refused("is not JSON");
}

}  // namespace
}  // namespace silo::campaign::slurm
