// Campaigns carried across short allocations, through the `silo` binary on a small system:
//  - `run --for 1s` over and over, each time packed (`campaign pack`), unpacked into a new
//    directory (`campaign unpack`) and continued there, ends with results bit for bit equal to the
//    same campaign run once, in one place; the budget stops pause running tasks (status lists them
//    as paused) and exit 0;
//    and so are the in-run analysis's field maps, whose closed windows travel as files beside the
//    paused runs' checkpoints;
//  - a pack leaves out the run files of finished discharges unless --with-outputs;
//  - carried out as a state-only pack and merged back (`unpack --into`) after each stint, the
//    campaign at home ends with the same results and every finished run's analysis outputs;
//  - bad durations, an existing --out, a non-empty --dir and archives with hostile entries
//    ("../", absolute paths, links) are refused with exit 2, and nothing is written; so are merges
//    of another campaign, of an older pack and of a pack that changes a finished task's files.
#include <gtest/gtest.h>

#include <archive.h>
#include <archive_entry.h>

#include <cstring>
#include <map>
#include <regex>
#include <set>

#include "campaign/layout.hpp"
#include "campaign_test_util.hpp"
#include "db/sqlite.hpp"
#include "tests/common/hdf5_dataset.hpp"

namespace silo::campaign {
namespace {

using nlohmann::json;
using test::TempDir;
using test::init_dir;
namespace fs = std::filesystem;

// Big enough that a discharge takes a few seconds of CPU, so that a one-second budget stops
// runs in the middle. The in-run analysis's field windows [0.05, 0.35) and [0.45, 0.75) are
// under way at some stops and closed at others (their sums then in checkpoints/*.sums).
json movable_campaign() {
    json c = test::tiny_campaign({0.0, 0.5}, 0.2);
    c["name"] = "movable";
    c["base"]["particles"]["count"] = 240;
    c["base"]["silo"]["diameter"] = 0.08;
    c["discharge_runs"]["time"]["max_time"] = 1.0;
    c["analysis"]["in_run"] = {{"interval", 0.05}};
    c["analysis"]["fields"] = {{"times", {0.2, 0.6}}, {"half_width", 0.15}, {"nr", 10}, {"nz", 30}};
    return c;
}

// Whether a run of the campaign holds closed field sums beside its checkpoints.
bool holds_closed_sums(const fs::path& dir) {
    for (const auto& e : fs::recursive_directory_iterator(dir))
        if (e.path().extension() == ".sums" && e.path().parent_path().filename() == "checkpoints") return true;
    return false;
}

// The in-run analysis's outputs of every discharge, dataset by dataset, equal in both campaigns.
void expect_same_in_run_outputs(const fs::path& a, const fs::path& b) {
    int compared = 0;
    for (const auto& task : fs::directory_iterator(a / "tasks"))
        for (const char* file : {"cg_fields.h5", "analysis.h5"}) {
            const fs::path x = task.path() / "run" / file, y = b / "tasks" / task.path().filename() / "run" / file;
            if (!fs::exists(x)) continue;
            ASSERT_TRUE(fs::exists(y)) << y;
            EXPECT_EQ(silo::test::hdf5_dataset_names(x.string()), silo::test::hdf5_dataset_names(y.string())) << y;
            for (const std::string& d : silo::test::hdf5_dataset_names(x.string())) {
                const std::vector<double> u = silo::test::read_hdf5_doubles(x.string(), d);
                const std::vector<double> v = silo::test::read_hdf5_doubles(y.string(), d);
                EXPECT_TRUE(u.size() == v.size() && std::memcmp(u.data(), v.data(), u.size() * sizeof(double)) == 0)
                    << y << d;
            }
            ++compared;
        }
    EXPECT_EQ(compared, 4) << "two discharges, each with its field maps and analysis.h5";
}

long long scalar(const fs::path& dir, const std::string& sql) {
    db::Connection c = db::Connection::open(layout::database(dir));
    db::Statement s = c.prepare(sql);
    return s.step() ? s.get<long long>(0) : -1;
}

// Every number a result holds about the physics, written exactly (test::physics_results).
std::map<std::string, std::string> physics_results(const fs::path& dir) {
    db::Connection c = db::Connection::open(layout::database(dir));
    return test::physics_results(c);
}

std::map<std::string, std::string> checksums_under(const fs::path& dir) {
    std::map<std::string, std::string> out;
    if (!fs::exists(dir)) return out;
    for (const auto& e : fs::recursive_directory_iterator(dir))
        if (e.is_regular_file()) out[e.path().string()] = test::read_file(e.path());
    return out;
}

// A .tar.zst with one entry of the given name and type (for the hostile archives).
void write_archive(const fs::path& file, const std::string& name, bool as_link = false) {
    archive* a = archive_write_new();
    archive_write_add_filter_zstd(a);
    archive_write_set_format_pax_restricted(a);
    ASSERT_EQ(archive_write_open_filename(a, file.c_str()), ARCHIVE_OK);
    archive_entry* e = archive_entry_new();
    archive_entry_set_pathname(e, name.c_str());
    if (as_link) {
        archive_entry_set_filetype(e, AE_IFLNK);
        archive_entry_set_symlink(e, "/etc/passwd");
        archive_write_header(a, e);
    } else {
        archive_entry_set_filetype(e, AE_IFREG);
        archive_entry_set_perm(e, 0644);
        archive_entry_set_size(e, 4);
        archive_write_header(a, e);
        archive_write_data(a, "evil", 4);
    }
    archive_entry_free(e);
    archive_write_close(a);
    archive_write_free(a);
}

std::set<std::string> archive_names(const fs::path& file) {
    std::set<std::string> names;
    archive* a = archive_read_new();
    archive_read_support_filter_zstd(a);
    archive_read_support_format_tar(a);
    if (archive_read_open_filename(a, file.c_str(), 1 << 16) == ARCHIVE_OK) {
        archive_entry* e = nullptr;
        while (archive_read_next_header(a, &e) == ARCHIVE_OK) names.insert(archive_entry_pathname(e));
    }
    archive_read_free(a);
    return names;
}

std::vector<std::string> done_discharges(const fs::path& dir) {
    db::Connection c = db::Connection::open(layout::database(dir));
    db::Statement s = c.prepare("SELECT id FROM tasks WHERE state = 'done' AND kind = 'discharge'");
    std::vector<std::string> ids;
    while (s.step()) ids.push_back(s.get<std::string>(0));
    return ids;
}

}  // namespace

TEST(CampaignPack, PausedPackedMovedAndContinuedEqualsNeverMoved) {
    TempDir tmp;
    const json campaign = movable_campaign();
    const fs::path reference = init_dir(tmp, "reference", campaign);
    ASSERT_EQ(test::run_silo({"campaign", "run", reference.string(), "--threads", "1", "--progress", "none"},
                             tmp / "reference-run").code, 0);

    fs::path here = init_dir(tmp, "site0", campaign);
    int pauses = 0, moves = 0, carried_closed_sums = 0;
    for (int session = 0; session < 60; ++session) {
        const auto r = test::run_silo({"campaign", "run", here.string(), "--threads", "1", "--progress", "none", "--for", "1s"},
                                      tmp / ("run" + std::to_string(session)));
        ASSERT_EQ(r.code, 0) << r.err;
        const bool paused = scalar(here, "SELECT COUNT(*) FROM tasks WHERE state = 'pending' AND error LIKE 'paused:%'") > 0;
        if (paused) {
            ++pauses;
            const auto status = test::run_silo({"campaign", "status", here.string()}, tmp / ("status" + std::to_string(session)));
            EXPECT_NE(status.out.find("paused"), std::string::npos) << status.out;
            EXPECT_NE(status.out.find(" t "), std::string::npos) << "a paused task shows its progress:\n" << status.out;
        }
        if (scalar(here, "SELECT COUNT(*) FROM tasks WHERE state != 'done'") == 0) break;
        // Carry it to a new place, as to the next allocation.
        const fs::path pack = tmp / ("pack" + std::to_string(session) + ".tar.zst");
        const auto p = test::run_silo({"campaign", "pack", here.string(), "--out", pack.string()}, tmp / ("pack" + std::to_string(session)));
        ASSERT_EQ(p.code, 0) << p.err;
        if (paused) EXPECT_NE(p.out.find("checkpoints"), std::string::npos) << p.out;
        carried_closed_sums += holds_closed_sums(here);
        const fs::path there = tmp / ("site" + std::to_string(session + 1));
        const auto u = test::run_silo({"campaign", "unpack", pack.string(), "--dir", there.string()}, tmp / ("unpack" + std::to_string(session)));
        ASSERT_EQ(u.code, 0) << u.err;
        fs::remove_all(here);  // the old place is gone: the pack must hold everything needed
        here = there;
        ++moves;
    }
    std::printf("%d moves, %d budget stops that paused running tasks\n", moves, pauses);
    EXPECT_GE(pauses, 2) << "the budget never stopped a running task: the test did not test the pause";
    EXPECT_EQ(scalar(here, "SELECT COUNT(*) FROM tasks WHERE state = 'done'"), 3);
    EXPECT_EQ(physics_results(here), physics_results(reference)) << "moving the campaign changed its results";
    EXPECT_GE(carried_closed_sums, 1) << "no pack carried a closed field window: the test did not test them";
    expect_same_in_run_outputs(reference, here);
    EXPECT_FALSE(holds_closed_sums(here)) << "a finished run keeps no closed sums";

    // Finished discharges' run files stay behind unless asked for.
    const fs::path lean = tmp / "lean.tar.zst", full = tmp / "full.tar.zst";
    ASSERT_EQ(test::run_silo({"campaign", "pack", here.string(), "--out", lean.string()}, tmp / "lean").code, 0);
    ASSERT_EQ(test::run_silo({"campaign", "pack", here.string(), "--out", full.string(), "--with-outputs"}, tmp / "full").code, 0);
    EXPECT_LT(fs::file_size(lean), fs::file_size(full));
    const fs::path unpacked = tmp / "lean-unpacked";
    ASSERT_EQ(test::run_silo({"campaign", "unpack", lean.string(), "--dir", unpacked.string()}, tmp / "lean-unpack").code, 0);
    int h5 = 0;
    for (const auto& e : fs::recursive_directory_iterator(unpacked)) h5 += e.path().filename() == "run.h5";
    EXPECT_EQ(h5, 0);
    // The report needs no run file: it is made from the database and the analysis outputs.
    EXPECT_EQ(physics_results(unpacked), physics_results(reference));
}

TEST(CampaignPack, CarriedOutStateOnlyAndMergedBackEqualsNeverMoved) {
    TempDir tmp;
    const json campaign = movable_campaign();
    const fs::path reference = init_dir(tmp, "reference", campaign);
    ASSERT_EQ(test::run_silo({"campaign", "run", reference.string(), "--threads", "1", "--progress", "none"},
                             tmp / "reference-run")
                  .code,
              0);

    const fs::path home = init_dir(tmp, "home", campaign);
    int stints = 0, lean_packs = 0;
    fs::path older_pack;
    for (; stints < 60 && scalar(home, "SELECT COUNT(*) FROM tasks WHERE state != 'done'") > 0; ++stints) {
        const std::string k = std::to_string(stints);
        const fs::path out = tmp / ("out" + k + ".tar.zst"), back = tmp / ("back" + k + ".tar.zst");
        const fs::path away = tmp / ("away" + k);
        const auto p =
            test::run_silo({"campaign", "pack", home.string(), "--out", out.string(), "--state-only"}, tmp / ("p" + k));
        ASSERT_EQ(p.code, 0) << p.err;
        // Once a discharge is finished, the state-only pack leaves its outputs at home.
        for (const std::string& id : done_discharges(home)) {
            ASSERT_TRUE(fs::exists(home / "tasks" / id / "run" / "cg_fields.h5")) << id;
            EXPECT_EQ(archive_names(out).count("tasks/" + id + "/run/cg_fields.h5"), 0u) << id;
            ++lean_packs;
        }
        ASSERT_EQ(test::run_silo({"campaign", "unpack", out.string(), "--dir", away.string()}, tmp / ("u" + k)).code,
                  0);
        ASSERT_EQ(
            test::run_silo({"campaign", "run", away.string(), "--threads", "1", "--progress", "none", "--for", "2s"},
                           tmp / ("r" + k))
                .code,
            0);
        ASSERT_EQ(test::run_silo({"campaign", "pack", away.string(), "--out", back.string()}, tmp / ("b" + k)).code, 0);
        const auto m = test::run_silo({"campaign", "unpack", back.string(), "--into", home.string()}, tmp / ("m" + k));
        ASSERT_EQ(m.code, 0) << m.err;
        if (older_pack.empty()) older_pack = back;
        fs::remove_all(away);
    }
    std::printf("%d stints away\n", stints);
    EXPECT_GE(stints, 2) << "the campaign finished in one stint: the test did not test the merge";
    EXPECT_GE(lean_packs, 1) << "no state-only pack was made with a discharge finished";
    EXPECT_EQ(scalar(home, "SELECT COUNT(*) FROM tasks WHERE state = 'done'"), 3);
    EXPECT_EQ(physics_results(home), physics_results(reference)) << "carrying the campaign changed its results";
    expect_same_in_run_outputs(reference, home);
    EXPECT_FALSE(holds_closed_sums(home)) << "a finished run keeps no checkpoints here";
    for (const auto& e : fs::directory_iterator(tmp.path()))
        EXPECT_EQ(e.path().filename().string().find(".home.unpacking"), std::string::npos) << e.path();

    // Refusals, each leaving home as it is: an older pack (its tasks not done that are done here),
    // another campaign, and a pack in which a finished task's files changed.
    const auto before = checksums_under(home);
    auto r = test::run_silo({"campaign", "unpack", older_pack.string(), "--into", home.string()}, tmp / "older");
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("done here"), std::string::npos) << r.err;
    json other_campaign = campaign;
    other_campaign["name"] = "other";
    const fs::path other = init_dir(tmp, "other", other_campaign), other_pack = tmp / "other.tar.zst";
    ASSERT_EQ(test::run_silo({"campaign", "pack", other.string(), "--out", other_pack.string()}, tmp / "op").code, 0);
    r = test::run_silo({"campaign", "unpack", other_pack.string(), "--into", home.string()}, tmp / "other-merge");
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("campaign 'other'"), std::string::npos) << r.err;
    const fs::path copy = tmp / "copy", tampered = tmp / "tampered.tar.zst";
    fs::copy(home, copy, fs::copy_options::recursive);
    fs::path log;
    for (const auto& e : fs::recursive_directory_iterator(copy / "tasks"))
        if (e.path().filename() == "simulate.log") log = e.path();
    ASSERT_FALSE(log.empty());
    test::write_file(log, "rewritten\n");
    ASSERT_EQ(test::run_silo({"campaign", "pack", copy.string(), "--out", tampered.string()}, tmp / "tp").code, 0);
    r = test::run_silo({"campaign", "unpack", tampered.string(), "--into", home.string()}, tmp / "tampered-merge");
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("is done here"), std::string::npos) << r.err;
    r = test::run_silo({"campaign", "unpack", tampered.string()}, tmp / "neither");
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_EQ(checksums_under(home), before) << "a refused merge changed the campaign";

    // A file of the user's beside the campaign (a README) stays as it is here.
    test::write_file(home / "README.md", "mine\n");
    const fs::path theirs = tmp / "theirs", notes = tmp / "notes.tar.zst";
    fs::copy(home, theirs, fs::copy_options::recursive);
    test::write_file(theirs / "README.md", "theirs\n");
    ASSERT_EQ(test::run_silo({"campaign", "pack", theirs.string(), "--out", notes.string()}, tmp / "np").code, 0);
    r = test::run_silo({"campaign", "unpack", notes.string(), "--into", home.string()}, tmp / "notes-merge");
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("kept as it is here: README.md"), std::string::npos) << r.out;
    EXPECT_EQ(test::read_file(home / "README.md"), "mine\n");
}

TEST(CampaignPack, BadRequestsExitTwoAndWriteNothing) {
    TempDir tmp;
    const fs::path dir = init_dir(tmp, "c", test::tiny_campaign());
    for (const std::string bad : {"0", "5x", "1h30", "-3m", "99999999999s", "1.5h"}) {
        const auto r = test::run_silo({"campaign", "run", dir.string(), "--for", bad}, tmp / "bad-for");
        EXPECT_EQ(r.code, 2) << "--for '" << bad << "': " << r.err;
        EXPECT_NE(r.err.find("--for"), std::string::npos) << r.err;
    }
    EXPECT_EQ(scalar(dir, "SELECT COUNT(*) FROM events WHERE kind = 'started'"), 0);

    const fs::path existing = tmp / "existing.tar.zst";
    test::write_file(existing, "keep me");
    auto r = test::run_silo({"campaign", "pack", dir.string(), "--out", existing.string()}, tmp / "pack-existing");
    EXPECT_EQ(r.code, 2);
    EXPECT_EQ(test::read_file(existing), "keep me");

    const fs::path pack = tmp / "good.tar.zst";
    ASSERT_EQ(test::run_silo({"campaign", "pack", dir.string(), "--out", pack.string()}, tmp / "pack").code, 0);
    const fs::path occupied = tmp / "occupied";
    fs::create_directories(occupied);
    test::write_file(occupied / "mine.txt", "mine");
    r = test::run_silo({"campaign", "unpack", pack.string(), "--dir", occupied.string()}, tmp / "unpack-occupied");
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("not empty"), std::string::npos) << r.err;
    EXPECT_EQ(checksums_under(occupied).size(), 1u);

    int k = 0;
    for (const auto& [name, link] : std::vector<std::pair<std::string, bool>>{
             {"../escaped.txt", false}, {"/tmp/absolute.txt", false}, {"tasks/../../escaped.txt", false}, {"link", true}}) {
        const fs::path evil = tmp / ("evil" + std::to_string(k) + ".tar.zst");
        write_archive(evil, name, link);
        const fs::path target = tmp / ("target" + std::to_string(k++));
        r = test::run_silo({"campaign", "unpack", evil.string(), "--dir", target.string()}, tmp / "unpack-evil");
        EXPECT_EQ(r.code, 2) << name << ": " << r.err;
        EXPECT_FALSE(fs::exists(target)) << name;
        EXPECT_FALSE(fs::exists(tmp.path().parent_path() / "escaped.txt")) << name;
        EXPECT_FALSE(fs::exists("/tmp/absolute.txt")) << name;
    }
}

}  // namespace silo::campaign
