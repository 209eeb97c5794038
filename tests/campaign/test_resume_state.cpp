// What a runner does with an unfinished run before its child starts (campaign/resume_state.hpp,
// used by the local runner and the Slurm worker alike): a run whose checkpoint state is gone or
// unreadable is archived with a note saying so, and `silo simulate --resume` then starts afresh
// in an empty directory; a run with nothing to resume is left as it is.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "campaign/layout.hpp"
#include "campaign/resume_state.hpp"
#include "tests/common/temp_dir.hpp"

namespace silo::campaign {
namespace {

namespace fs = std::filesystem;

void write(const fs::path& path, const std::string& text) {
    fs::create_directories(path.parent_path());
    std::ofstream(path) << text;
}

TEST(PrepareResume, AFreshOrFinishedRunIsLeftAlone) {
    test::TempDir dir("prepare_resume_plain");
    const fs::path task = dir.path() / "task";
    fs::create_directories(task);
    EXPECT_TRUE(prepare_resume(task).event.empty());  // no run directory yet
    write(layout::run_dir(task) / "result.json", "{}");
    EXPECT_TRUE(prepare_resume(task).event.empty());
    EXPECT_TRUE(fs::exists(layout::run_dir(task) / "result.json"));
}

TEST(PrepareResume, ARunWithoutCheckpointsIsArchivedSayingSo) {
    test::TempDir dir("prepare_resume_missing");
    const fs::path task = dir.path() / "task";
    for (int k = 1; k <= 2; ++k) {
        write(layout::run_dir(task) / "run.h5", "run file " + std::to_string(k));
        write(layout::run_dir(task) / "progress.json", "{}");
        const ResumePreparation done = prepare_resume(task);
        EXPECT_EQ(done.event, "resume_failed");
        EXPECT_NE(done.note.find("checkpoint missing"), std::string::npos) << done.note;
        EXPECT_NE(done.note.find("unresumable-" + std::to_string(k)), std::string::npos) << done.note;
        EXPECT_FALSE(fs::exists(layout::run_dir(task) / "run.h5")) << "the next start would resume nothing";
        EXPECT_TRUE(fs::exists(task / ("unresumable-" + std::to_string(k))));
    }
}

TEST(PrepareResume, ARunWhoseCheckpointsAllFailToReadIsArchived) {
    test::TempDir dir("prepare_resume_unreadable");
    const fs::path task = dir.path() / "task";
    write(layout::run_dir(task) / "run.h5", "run file");
    write(layout::run_dir(task) / "checkpoints" / "ckpt_000000001000.ckpt", "not a checkpoint");
    const ResumePreparation done = prepare_resume(task);
    EXPECT_EQ(done.event, "resume_failed");
    EXPECT_NE(done.note.find("no checkpoint can be read"), std::string::npos) << done.note;
    EXPECT_TRUE(fs::exists(task / "unresumable-1" / "checkpoints" / "ckpt_000000001000.ckpt"));
}

}  // namespace
}  // namespace silo::campaign
