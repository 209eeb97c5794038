// Random mutations of what `silo` reads back from disk (docs/security.md, "What comes back from
// disk"): run files whose datasets are replaced by others of random rank, shape, length and
// element type, and campaign packs whose entries have random names, kinds and sizes. Each must
// be read (or unpacked) or refused with an exception; nothing may crash, read out of bounds,
// or write outside the target. The seed is fixed, so a failure repeats.
#include <archive.h>
#include <archive_entry.h>
#include <gtest/gtest.h>
#include <hdf5.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "../common/temp_dir.hpp"
#include "campaign/campaign_pack.hpp"
#include "engine/io/run_file.hpp"

namespace {

using silo::test::TempDir;
namespace fs = std::filesystem;

void write_valid_run_file(const std::string& path) {
    silo::RunFileWriter w = silo::RunFileWriter::create(path, R"({"protocol": "discharge"})",
                                                        {0.005, 0.004, 5e-7, 1e-3, 0.01}, {"time", "exits"});
    silo::Snapshot s;
    s.time = 0.5;
    for (int p = 0; p < 6; ++p) {
        s.id.push_back(p);
        s.position.push_back({0.001 * p, 0.002, 0.01});
        s.velocity.push_back({0, 0, -0.1});
        s.axis.push_back({0, 0, 1});
        s.angular_velocity.push_back({0, 1, 0});
    }
    s.contacts = {{0, 1, {0, 0, 0}, {0, 0, 1}}, {2, silo::kWallSide, {0, 0, 0}, {1, 0, 0}}};
    w.write_snapshot(s);
    w.append_exits({{7, 0.1, 1e-3, {0, 0, -1}}});
    w.append_timeseries({0.0, 0.0});
    w.flush();
}

const std::vector<std::string> kDatasets = {
    "/snapshots/000000/id",       "/snapshots/000000/position", "/snapshots/000000/velocity",
    "/snapshots/000000/axis",     "/snapshots/000000/angular_velocity", "/snapshots/000000/contacts/i",
    "/snapshots/000000/contacts/j", "/snapshots/000000/contacts/point", "/snapshots/000000/contacts/force",
    "/exits/particle",            "/exits/time", "/exits/velocity", "/timeseries/time"};

// Replaces one dataset by a random one: rank 0 to 3, small or huge extents, written or left as
// fill values, integers, floats or strings; the values random, small integers included.
void mutate_run_file(const std::string& path, std::mt19937_64& rng) {
    const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(file, 0);
    const std::string target = kDatasets[rng() % kDatasets.size()];
    H5Ldelete(file, target.c_str(), H5P_DEFAULT);
    const int rank = static_cast<int>(rng() % 4);
    std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
    static const hsize_t kExtents[] = {0, 1, 2, 3, 5, 6, 7, 3000, 1ull << 40};
    for (hsize_t& d : dims) d = kExtents[rng() % std::size(kExtents)];
    hsize_t total = 1;
    bool huge = false;
    for (hsize_t d : dims) {
        huge = huge || d > 100000;
        total *= std::min<hsize_t>(d, 100000);
    }
    const hid_t types[] = {H5T_IEEE_F64LE, H5T_STD_I64LE, H5T_STD_I32LE, H5T_STD_U8LE};
    hid_t type = types[rng() % std::size(types)];
    hid_t string_type = -1;
    if (rng() % 8 == 0) {
        string_type = H5Tcopy(H5T_C_S1);
        H5Tset_size(string_type, 4);
        type = string_type;
    }
    const hid_t space = rank == 0 ? H5Screate(H5S_SCALAR) : H5Screate_simple(rank, dims.data(), nullptr);
    const hid_t plist = H5Pcreate(H5P_DATASET_CREATE);
    if (rank > 0 && (huge || rng() % 3 == 0)) {
        std::vector<hsize_t> chunk(dims.size(), 1);
        for (std::size_t k = 0; k < dims.size(); ++k) chunk[k] = std::max<hsize_t>(1, std::min<hsize_t>(dims[k], 64));
        H5Pset_chunk(plist, rank, chunk.data());
    }
    const hid_t set = H5Dcreate2(file, target.c_str(), type, space, H5P_DEFAULT, plist, H5P_DEFAULT);
    if (set >= 0 && !huge && string_type < 0 && total > 0 && total < 1000000) {
        std::vector<double> values(total);
        for (double& v : values) v = rng() % 2 ? static_cast<double>(static_cast<int>(rng() % 20) - 5) : 1e300;
        H5Dwrite(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data());
    }
    if (set >= 0) H5Dclose(set);
    H5Pclose(plist);
    H5Sclose(space);
    if (string_type >= 0) H5Tclose(string_type);
    H5Fclose(file);
}

TEST(FuzzFiles, RunFilesAreReadOrRefused) {
    TempDir dir("fuzz_run_files");
    const std::string valid = dir.sub("valid.h5");
    write_valid_run_file(valid);
    std::mt19937_64 rng(41);
    int refused = 0;
    constexpr int kCases = 300;
    for (int c = 0; c < kCases; ++c) {
        const std::string path = dir.sub("case.h5");
        fs::copy_file(valid, path, fs::copy_options::overwrite_existing);
        for (int m = 0, n = 1 + static_cast<int>(rng() % 2); m < n; ++m) mutate_run_file(path, rng);
        try {
            silo::RunFileReader r(path);
            (void)r.exits();
            (void)r.snapshot_times();
            const silo::Snapshot s = r.snapshot(0);
            // What was read is consistent: every table as long as the ids, every contact inside.
            ASSERT_EQ(s.position.size(), s.id.size());
            ASSERT_EQ(s.velocity.size(), s.id.size());
            ASSERT_EQ(s.axis.size(), s.id.size());
            ASSERT_EQ(s.angular_velocity.size(), s.id.size());
            for (const silo::ContactRecord& k : s.contacts) {
                ASSERT_GE(k.i, 0);
                ASSERT_LT(k.i, static_cast<int>(s.id.size()));
                ASSERT_GE(k.j, silo::kWallRim);
                ASSERT_LT(k.j, static_cast<int>(s.id.size()));
            }
        } catch (const std::runtime_error&) {
            ++refused;
        }
    }
    EXPECT_GT(refused, kCases / 2);  // most mutations break the file; the rest must read consistently
}

// A tar.zst of random entries: names inside, with "..", absolute, empty parts; plain files,
// directories, symbolic and hard links; sizes from 0 to 64 MiB of zeros (declared and written).
void write_random_archive(const fs::path& path, std::mt19937_64& rng, bool with_database) {
    archive* a = archive_write_new();
    archive_write_add_filter_zstd(a);
    archive_write_set_format_pax_restricted(a);
    ASSERT_EQ(archive_write_open_filename(a, path.c_str()), ARCHIVE_OK);
    static const char* const kNames[] = {"campaign.json", "tasks/a/task.json", "../escape", "/tmp/abs", "tasks/../../x",
                                         "tasks//b", "tasks/a/run/run.h5", "tasks/a", "./campaign.json", "tasks/a/task.json"};
    const int entries = 1 + static_cast<int>(rng() % 4);
    std::vector<char> zeros(1 << 20, 0);
    for (int k = 0; k < entries; ++k) {
        archive_entry* e = archive_entry_new();
        archive_entry_set_pathname(e, kNames[rng() % std::size(kNames)]);
        const int kind = static_cast<int>(rng() % 6);
        const la_int64_t size = kind == 5 ? (la_int64_t(rng() % 64) << 20) : la_int64_t(rng() % 100);
        if (kind == 3) {
            archive_entry_set_filetype(e, AE_IFLNK);
            archive_entry_set_symlink(e, "/etc/passwd");
        } else if (kind == 4) {
            archive_entry_set_filetype(e, AE_IFDIR);
        } else {
            archive_entry_set_filetype(e, AE_IFREG);
            archive_entry_set_size(e, size);
        }
        archive_entry_set_perm(e, 0644);
        archive_write_header(a, e);
        if (kind != 3 && kind != 4)
            for (la_int64_t left = size; left > 0;) {
                const la_int64_t n = std::min<la_int64_t>(left, static_cast<la_int64_t>(zeros.size()));
                archive_write_data(a, zeros.data(), static_cast<std::size_t>(n));
                left -= n;
            }
        archive_entry_free(e);
    }
    if (with_database) {
        archive_entry* e = archive_entry_new();
        archive_entry_set_pathname(e, "campaign.db");
        archive_entry_set_filetype(e, AE_IFREG);
        archive_entry_set_size(e, 16);
        archive_entry_set_perm(e, 0644);
        archive_write_header(a, e);
        archive_write_data(a, "SQLite format 3", 16);
        archive_entry_free(e);
    }
    archive_write_close(a);
    archive_write_free(a);
}

TEST(FuzzFiles, ArchivesAreUnpackedOrRefusedInsideTheirTarget) {
    TempDir dir("fuzz_archives");
    std::mt19937_64 rng(4141);
    constexpr int kCases = 60;
    for (int c = 0; c < kCases; ++c) {
        const fs::path work = dir / ("case" + std::to_string(c));
        fs::create_directories(work / "inside");
        const fs::path pack = work / "inside" / "p.tar.zst";
        write_random_archive(pack, rng, rng() % 2 == 0);
        const fs::path target = work / "inside" / "new";
        try {
            // 16 MiB: the large entries hit the cap.
            silo::campaign::unpack_campaign(pack, rng() % 2 ? target : fs::path(target.string() + "/"), 16ull << 20);
        } catch (const std::exception&) {
        }
        // Nothing beside the target: no staging left, nothing outside `inside/`.
        std::vector<std::string> beside;
        for (const auto& entry : fs::directory_iterator(work / "inside")) beside.push_back(entry.path().filename().string());
        for (const std::string& name : beside) EXPECT_TRUE(name == "p.tar.zst" || name == "new") << name << " in case " << c;
        std::vector<std::string> outside;
        for (const auto& entry : fs::directory_iterator(work)) outside.push_back(entry.path().filename().string());
        EXPECT_EQ(outside, std::vector<std::string>{"inside"}) << "case " << c;
        EXPECT_FALSE(fs::exists("/tmp/abs/campaign.json"));
        fs::remove_all(work);
    }
}

}  // namespace

namespace {

// The default cap: 100 times the archive, at least 256 MiB. 300 MiB of zeros pack into a few
// kB: refused by the declared size before a byte is written, nothing left behind; 2 MiB of
// zeros (above 100 times their pack, below the floor) unpack as far as the database check.
void write_zeros_pack(const fs::path& path, la_int64_t bytes) {
    archive* a = archive_write_new();
    archive_write_add_filter_zstd(a);
    archive_write_set_format_pax_restricted(a);
    ASSERT_EQ(archive_write_open_filename(a, path.c_str()), ARCHIVE_OK);
    archive_entry* e = archive_entry_new();
    archive_entry_set_pathname(e, "campaign.db");
    archive_entry_set_filetype(e, AE_IFREG);
    archive_entry_set_perm(e, 0644);
    archive_entry_set_size(e, bytes);
    archive_write_header(a, e);
    std::vector<char> zeros(1 << 20, 0);
    for (la_int64_t left = bytes; left > 0; left -= static_cast<la_int64_t>(zeros.size()))
        archive_write_data(a, zeros.data(), static_cast<std::size_t>(std::min<la_int64_t>(left, zeros.size())));
    archive_entry_free(e);
    archive_write_close(a);
    archive_write_free(a);
}

TEST(FuzzFiles, TheDefaultCapRefusesAPackOfZeros) {
    TempDir dir("zeros_pack");
    write_zeros_pack(dir / "big.tar.zst", la_int64_t(300) << 20);
    EXPECT_LT(fs::file_size(dir / "big.tar.zst"), 100000u);
    try {
        silo::campaign::unpack_campaign(dir / "big.tar.zst", dir / "new");
        ADD_FAILURE() << "unpacked";
    } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find("unpacks to more than"), std::string::npos) << e.what();
    }
    write_zeros_pack(dir / "small.tar.zst", la_int64_t(2) << 20);
    try {
        silo::campaign::unpack_campaign(dir / "small.tar.zst", dir / "new");
        ADD_FAILURE() << "2 MiB of zeros is no campaign";
    } catch (const std::exception& e) {
        EXPECT_EQ(std::string(e.what()).find("unpacks to more than"), std::string::npos) << e.what();
    }
    std::vector<std::string> left;
    for (const auto& entry : fs::directory_iterator(dir.path())) left.push_back(entry.path().filename().string());
    std::sort(left.begin(), left.end());
    EXPECT_EQ(left, (std::vector<std::string>{"big.tar.zst", "small.tar.zst"}));
}

}  // namespace
