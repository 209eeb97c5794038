// The per-run HDF5 file: everything written reads back bit for bit, finished files are never
// overwritten, a resumed file equals one written straight through, and the XDMF sidecar points
// at datasets that exist.
#include "engine/io/run_file.hpp"
#include "engine/version.hpp"

#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <bit>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "tests/common/temp_dir.hpp"

namespace fs = std::filesystem;
using namespace silo;

namespace {

using silo::test::TempDir;

// ---- Exact comparison: doubles by their bits, so -0.0, denormals and the last ulp count.

std::uint64_t bits(double x) { return std::bit_cast<std::uint64_t>(x); }
std::array<std::uint64_t, 3> bits(Vec3 v) { return {bits(v.x), bits(v.y), bits(v.z)}; }

template <class T>
auto bits(const std::vector<T>& values) {
    std::vector<decltype(bits(values.front()))> out;
    for (const T& v : values) out.push_back(bits(v));
    return out;
}

void expect_same(const ExitRecord& a, const ExitRecord& b) {
    EXPECT_EQ(a.particle, b.particle);
    EXPECT_EQ(bits(a.time), bits(b.time));
    EXPECT_EQ(bits(a.mass), bits(b.mass));
    EXPECT_EQ(bits(a.velocity), bits(b.velocity));
}

void expect_same(const std::vector<ExitRecord>& a, const std::vector<ExitRecord>& b) {
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t k = 0; k < a.size(); ++k) expect_same(a[k], b[k]);
}

void expect_same(const Snapshot& a, const Snapshot& b) {
    EXPECT_EQ(bits(a.time), bits(b.time));
    EXPECT_EQ(a.step, b.step);
    EXPECT_EQ(a.id, b.id);
    EXPECT_EQ(bits(a.position), bits(b.position));
    EXPECT_EQ(bits(a.velocity), bits(b.velocity));
    EXPECT_EQ(bits(a.axis), bits(b.axis));
    EXPECT_EQ(bits(a.angular_velocity), bits(b.angular_velocity));
    ASSERT_EQ(a.contacts.size(), b.contacts.size());
    for (std::size_t k = 0; k < a.contacts.size(); ++k) {
        EXPECT_EQ(a.contacts[k].i, b.contacts[k].i);
        EXPECT_EQ(a.contacts[k].j, b.contacts[k].j);
        EXPECT_EQ(bits(a.contacts[k].point), bits(b.contacts[k].point));
        EXPECT_EQ(bits(a.contacts[k].force), bits(b.contacts[k].force));
    }
}

// ---- Test data

const std::vector<std::string> kColumns = {"time", "kinetic_energy", "contacts"};
const ParticleAttributes kParticle{0.0025, 0.004125, 2.1e-7, 5.5e-4, 0.0073};
const std::string kConfig =
    R"({"protocol": "discharge", "particle": {"d": 0.005, "L_over_d": 3.3}, "note": "ünïcode ✓"})";

// Awkward doubles mixed into the random ones: a lossy write would change at least one.
double awkward(std::mt19937_64& rng, int k) {
    switch (k % 7) {
        case 0: return -0.0;
        case 1: return std::numeric_limits<double>::denorm_min();
        case 2: return std::numeric_limits<double>::max();
        case 3: return 0.1 + 0.2;
        default: return std::uniform_real_distribution<double>(-1.0, 1.0)(rng);
    }
}

Vec3 random_vec(std::mt19937_64& rng, int& k) {
    return {awkward(rng, k++), awkward(rng, k++), awkward(rng, k++)};
}

std::vector<ExitRecord> make_exits(std::uint64_t seed, int count) {
    std::mt19937_64 rng(seed);
    int k = 0;
    std::vector<ExitRecord> exits;
    for (int e = 0; e < count; ++e)
        exits.push_back({static_cast<std::int64_t>(rng() % 100000), awkward(rng, k++),
                         awkward(rng, k++), random_vec(rng, k)});
    return exits;
}

std::vector<std::vector<double>> make_rows(std::uint64_t seed, int count) {
    std::mt19937_64 rng(seed);
    int k = 0;
    std::vector<std::vector<double>> rows;
    for (int r = 0; r < count; ++r) {
        std::vector<double> row;
        for (std::size_t c = 0; c < kColumns.size(); ++c) row.push_back(awkward(rng, k++));
        rows.push_back(row);
    }
    return rows;
}

Snapshot make_snapshot(std::uint64_t seed, int particles, int contacts, double time,
                       std::int64_t step) {
    std::mt19937_64 rng(seed);
    int k = 0;
    Snapshot s;
    s.time = time;
    s.step = step;
    for (int p = 0; p < particles; ++p) {
        s.id.push_back(1000 + 3 * p);
        s.position.push_back(random_vec(rng, k));
        s.velocity.push_back(random_vec(rng, k));
        s.axis.push_back(random_vec(rng, k));
        s.angular_velocity.push_back(random_vec(rng, k));
    }
    for (int c = 0; c < contacts; ++c) {
        const int i = static_cast<int>(rng() % static_cast<unsigned>(particles));
        // Every third contact is with a wall, the others with another particle.
        const int j = c % 3 == 0 ? -1 - c % 9 / 3
                                 : static_cast<int>(rng() % static_cast<unsigned>(particles));
        s.contacts.push_back({i, j, random_vec(rng, k), random_vec(rng, k)});
    }
    return s;
}

// A run's worth of output, written in two parts so that a resume can happen in between.
struct RunData {
    std::vector<ExitRecord> exits_before, exits_after;
    std::vector<std::vector<double>> rows_before, rows_after;
    std::vector<Snapshot> snapshots_before, snapshots_after;
};

RunData make_run_data() {
    RunData d;
    d.exits_before = make_exits(1, 5);
    d.exits_after = make_exits(2, 9000);  // crosses the 4096-row chunk boundary
    d.rows_before = make_rows(3, 7);
    d.rows_after = make_rows(4, 11);
    d.snapshots_before = {make_snapshot(5, 40, 120, 0.05, 50000),
                          make_snapshot(6, 37, 100, 0.1, 100000)};
    d.snapshots_after = {make_snapshot(7, 20, 30, 0.15, 150000)};
    return d;
}

void write_part(RunFileWriter& writer, const std::vector<ExitRecord>& exits,
                const std::vector<std::vector<double>>& rows,
                const std::vector<Snapshot>& snapshots) {
    writer.append_exits(exits);
    for (const auto& row : rows) writer.append_timeseries(row);
    for (const Snapshot& s : snapshots) writer.write_snapshot(s);
}

RunFileWriter create_run_file(const std::string& path) {
    return RunFileWriter::create(path, kConfig, kParticle, kColumns);
}

void expect_same_content(const std::string& path_a, const std::string& path_b) {
    RunFileReader a(path_a), b(path_b);
    EXPECT_EQ(a.config_json(), b.config_json());
    EXPECT_EQ(bits(a.particle().mass), bits(b.particle().mass));
    expect_same(a.exits(), b.exits());
    ASSERT_EQ(a.timeseries_columns(), b.timeseries_columns());
    for (const std::string& column : a.timeseries_columns())
        EXPECT_EQ(bits(a.timeseries(column)), bits(b.timeseries(column))) << column;
    ASSERT_EQ(a.snapshot_count(), b.snapshot_count());
    for (std::int64_t k = 0; k < a.snapshot_count(); ++k) expect_same(a.snapshot(k), b.snapshot(k));
}

std::string read_text(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
}

// ---- Tests

TEST(RunFile, RoundTripsEverythingExactly) {
    TempDir dir;
    const std::string path = dir.sub("run.h5");
    const RunData d = make_run_data();
    {
        RunFileWriter writer = create_run_file(path);
        write_part(writer, d.exits_before, d.rows_before, d.snapshots_before);
        writer.append_exits(d.exits_after);
        const RunFileExtent e = writer.extent();
        EXPECT_EQ(e.exits, 5 + 9000);
        EXPECT_EQ(e.timeseries_rows, 7);
        EXPECT_EQ(e.snapshots, 2);
        writer.flush();
    }
    RunFileReader reader(path);
    EXPECT_EQ(reader.config_json(), kConfig);
    const ParticleAttributes p = reader.particle();
    EXPECT_EQ(bits(p.radius), bits(kParticle.radius));
    EXPECT_EQ(bits(p.half_axis), bits(kParticle.half_axis));
    EXPECT_EQ(bits(p.volume), bits(kParticle.volume));
    EXPECT_EQ(bits(p.mass), bits(kParticle.mass));
    EXPECT_EQ(bits(p.equivalent_diameter), bits(kParticle.equivalent_diameter));

    std::vector<ExitRecord> exits = d.exits_before;
    exits.insert(exits.end(), d.exits_after.begin(), d.exits_after.end());
    expect_same(reader.exits(), exits);

    ASSERT_EQ(reader.timeseries_columns(), kColumns);  // in the order given, not by name
    for (std::size_t c = 0; c < kColumns.size(); ++c) {
        std::vector<double> expected;
        for (const auto& row : d.rows_before) expected.push_back(row[c]);
        EXPECT_EQ(bits(reader.timeseries(kColumns[c])), bits(expected)) << kColumns[c];
    }
    EXPECT_THROW(reader.timeseries("no_such_column"), std::runtime_error);

    ASSERT_EQ(reader.snapshot_count(), 2);
    expect_same(reader.snapshot(0), d.snapshots_before[0]);
    expect_same(reader.snapshot(1), d.snapshots_before[1]);
    EXPECT_EQ(reader.snapshot_times(), (std::vector<double>{0.05, 0.1}));
    EXPECT_THROW(reader.snapshot(2), std::out_of_range);
}

TEST(RunFile, StoresTheVersionAndCompressesInChunks) {
    TempDir dir;
    const std::string path = dir.sub("run.h5");
    {
        RunFileWriter writer = create_run_file(path);
        writer.write_snapshot(make_snapshot(1, 10, 5, 0.0, 0));
    }
    hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    ASSERT_GE(file, 0);
    {
        hid_t attribute = H5Aopen(file, "silo_version", H5P_DEFAULT);
        ASSERT_GE(attribute, 0);
        hid_t type = H5Aget_type(attribute);
        char* version = nullptr;
        ASSERT_GE(H5Aread(attribute, type, &version), 0);
        EXPECT_STREQ(version, kSiloVersion);
        H5free_memory(version);
        H5Tclose(type);
        H5Aclose(attribute);
    }
    for (const char* name : {"/exits/velocity", "/timeseries/time", "/snapshots/000000/position",
                             "/snapshots/000000/contacts/force"}) {
        hid_t dataset = H5Dopen2(file, name, H5P_DEFAULT);
        ASSERT_GE(dataset, 0) << name;
        hid_t properties = H5Dget_create_plist(dataset);
        EXPECT_EQ(H5Pget_layout(properties), H5D_CHUNKED) << name;
        bool deflate = false;
        for (int f = 0; f < H5Pget_nfilters(properties); ++f) {
            unsigned flags = 0, config = 0;
            std::size_t count = 0;
            if (H5Pget_filter2(properties, static_cast<unsigned>(f), &flags, &count, nullptr, 0,
                               nullptr, &config) == H5Z_FILTER_DEFLATE)
                deflate = true;
        }
        EXPECT_TRUE(deflate) << name;
        H5Pclose(properties);
        H5Dclose(dataset);
    }
    H5Fclose(file);
}

TEST(RunFile, CreateRefusesAnExistingFile) {
    TempDir dir;
    const std::string path = dir.sub("run.h5");
    {
        RunFileWriter writer = create_run_file(path);
        writer.append_exits(make_exits(1, 3));
    }
    try {
        create_run_file(path);
        FAIL() << "create overwrote an existing run file";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    }
    EXPECT_EQ(RunFileReader(path).exits().size(), 3u);  // untouched

    const std::string other = dir.sub("notes.h5");
    std::ofstream(other) << "not an HDF5 file";
    EXPECT_THROW(create_run_file(other), std::runtime_error);
    EXPECT_EQ(read_text(other), "not an HDF5 file");
}

TEST(RunFile, BadArgumentsLeaveNoFileBehind) {
    TempDir dir;
    const std::string path = dir.sub("run.h5");
    EXPECT_THROW(RunFileWriter::create(path, kConfig, kParticle, {"time", "time"}),
                 std::invalid_argument);
    EXPECT_THROW(RunFileWriter::create(path, kConfig, kParticle, {"time", "a/b"}),
                 std::invalid_argument);
    EXPECT_THROW(RunFileWriter::create(path, kConfig, kParticle, {}), std::invalid_argument);
    EXPECT_FALSE(fs::exists(path));

    RunFileWriter writer = create_run_file(path);
    EXPECT_THROW(writer.append_timeseries({1.0}), std::invalid_argument);
    Snapshot bad = make_snapshot(1, 4, 2, 0.0, 0);
    bad.contacts[0].i = 4;
    EXPECT_THROW(writer.write_snapshot(bad), std::invalid_argument);
    bad = make_snapshot(1, 4, 2, 0.0, 0);
    bad.axis.pop_back();
    EXPECT_THROW(writer.write_snapshot(bad), std::invalid_argument);
    EXPECT_EQ(writer.extent().snapshots, 0);
    EXPECT_EQ(writer.extent().timeseries_rows, 0);
}

// A checkpoint records the extent; the run goes on writing, is killed, and resumes from the
// checkpoint. The file must end up as if the run had never been interrupted.
TEST(RunFile, ReopenTruncatesExactlyAndContinuesLikeAStraightRun) {
    TempDir dir;
    const std::string straight = dir.sub("straight.h5");
    const std::string resumed = dir.sub("resumed.h5");
    const RunData d = make_run_data();
    {
        RunFileWriter writer = create_run_file(straight);
        write_part(writer, d.exits_before, d.rows_before, d.snapshots_before);
        write_part(writer, d.exits_after, d.rows_after, d.snapshots_after);
    }

    RunFileExtent checkpoint;
    {
        RunFileWriter writer = create_run_file(resumed);
        write_part(writer, d.exits_before, d.rows_before, d.snapshots_before);
        checkpoint = writer.extent();
        // Output after the checkpoint that the killed run got to write, differing from what
        // the resumed run will write.
        write_part(writer, make_exits(99, 5000), make_rows(98, 4000),
                   {make_snapshot(97, 50, 10, 0.15, 1), make_snapshot(96, 5, 1, 0.2, 2)});
        writer.flush();
    }
    {
        RunFileWriter writer = RunFileWriter::reopen(resumed, checkpoint);
        const RunFileExtent e = writer.extent();
        EXPECT_EQ(e.exits, checkpoint.exits);
        EXPECT_EQ(e.timeseries_rows, checkpoint.timeseries_rows);
        EXPECT_EQ(e.snapshots, checkpoint.snapshots);
    }
    {
        RunFileReader reader(resumed);  // cut back to exactly the checkpoint's content
        expect_same(reader.exits(), d.exits_before);
        EXPECT_EQ(reader.timeseries("time").size(), d.rows_before.size());
        EXPECT_EQ(reader.snapshot_count(), 2);
        expect_same(reader.snapshot(1), d.snapshots_before[1]);
    }
    {
        RunFileWriter writer = RunFileWriter::reopen(resumed, checkpoint);
        write_part(writer, d.exits_after, d.rows_after, d.snapshots_after);
    }
    expect_same_content(straight, resumed);
}

TEST(RunFile, ReopenToZeroAndRefusingAnExtentTheFileNeverReached) {
    TempDir dir;
    const std::string path = dir.sub("run.h5");
    const RunData d = make_run_data();
    {
        RunFileWriter writer = create_run_file(path);
        write_part(writer, d.exits_before, d.rows_before, d.snapshots_before);
    }
    for (RunFileExtent beyond : {RunFileExtent{6, 7, 2}, RunFileExtent{5, 8, 2},
                                 RunFileExtent{5, 7, 3}}) {
        try {
            RunFileWriter::reopen(path, beyond);
            FAIL() << "reopen accepted an extent beyond the file";
        } catch (const std::runtime_error& e) {
            EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
        }
    }
    EXPECT_THROW(RunFileWriter::reopen(dir.sub("missing.h5"), {}), std::runtime_error);
    {
        RunFileWriter writer = RunFileWriter::reopen(path, RunFileExtent{});
        EXPECT_EQ(writer.extent().exits, 0);
        write_part(writer, d.exits_before, d.rows_before, d.snapshots_before);
    }
    const std::string straight = dir.sub("straight.h5");
    {
        RunFileWriter writer = create_run_file(straight);
        write_part(writer, d.exits_before, d.rows_before, d.snapshots_before);
    }
    expect_same_content(straight, path);
}

TEST(RunFile, SameOutputGivesTheSameBytes) {
    TempDir dir;
    const RunData d = make_run_data();
    for (const char* name : {"a.h5", "b.h5"}) {
        RunFileWriter writer = create_run_file(dir.sub(name));
        write_part(writer, d.exits_before, d.rows_before, d.snapshots_before);
    }
    EXPECT_TRUE(read_text(dir.sub("a.h5")) == read_text(dir.sub("b.h5")));
}

// Whether an absolute path names an object of the file, checked link by link (H5Lexists on a
// path needs every intermediate group to exist).
bool h5_path_exists(hid_t file, const std::string& path) {
    if (path.empty() || path[0] != '/') return false;
    for (std::size_t end = path.find('/', 1);; end = path.find('/', end + 1)) {
        const std::string prefix = path.substr(0, end);  // the whole path once end is npos
        if (H5Lexists(file, prefix.c_str(), H5P_DEFAULT) <= 0) return false;
        if (end == std::string::npos) return true;
    }
}

// Tags open and close in a properly nested way (a cheap stand-in for an XML parser).
bool tags_balance(const std::string& xml) {
    static const std::regex tag(R"(<(/?)([A-Za-z_][\w:.-]*)[^>]*?(/?)>)");
    std::vector<std::string> open;
    for (auto it = std::sregex_iterator(xml.begin(), xml.end(), tag); it != std::sregex_iterator();
         ++it) {
        const bool closing = (*it)[1].length() > 0, self_closing = (*it)[3].length() > 0;
        const std::string name = (*it)[2];
        if (self_closing) continue;
        if (!closing) {
            open.push_back(name);
        } else {
            if (open.empty() || open.back() != name) return false;
            open.pop_back();
        }
    }
    return open.empty();
}

int count_of(const std::string& text, const std::string& what) {
    int n = 0;
    for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1))
        ++n;
    return n;
}

TEST(RunFile, XdmfSidecarListsEverySnapshotWithExistingDatasets) {
    TempDir dir;
    const std::string path = dir.sub("run.h5");
    const std::string xdmf = dir.sub("run.xdmf");
    const RunData d = make_run_data();
    {
        RunFileWriter writer = create_run_file(path);
        write_part(writer, {}, {}, d.snapshots_before);
        writer.write_snapshot(Snapshot{0.125, 125000, {}, {}, {}, {}, {}, {}});  // all gone
        writer.write_snapshot(d.snapshots_after[0]);
        writer.write_xdmf();
    }
    ASSERT_TRUE(fs::exists(xdmf));
    EXPECT_FALSE(fs::exists(xdmf + ".tmp"));
    const std::string xml = read_text(xdmf);
    EXPECT_TRUE(tags_balance(xml)) << xml;
    EXPECT_EQ(count_of(xml, "CollectionType=\"Temporal\""), 1);
    EXPECT_EQ(count_of(xml, "TopologyType=\"Polyvertex\""), 3);  // the empty snapshot is left out
    EXPECT_EQ(count_of(xml, "GridType=\"Uniform\""), 3);
    EXPECT_EQ(count_of(xml, "AttributeType=\"Vector\""), 3 * 3);
    EXPECT_EQ(count_of(xml, "Name=\"axis\""), 3);

    // Times, in order, exactly as stored.
    std::vector<double> times;
    static const std::regex time(R"(<Time Value="([^"]+)\")");
    for (auto it = std::sregex_iterator(xml.begin(), xml.end(), time); it != std::sregex_iterator();
         ++it)
        times.push_back(std::stod((*it)[1]));
    EXPECT_EQ(times, (std::vector<double>{0.05, 0.1, 0.15}));

    // Every heavy-data reference names the sidecar's neighbour and a dataset in it.
    static const std::regex item(R"(Format="HDF">([^:<]+):([^<]+)</DataItem>)");
    hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    ASSERT_GE(file, 0);
    int references = 0;
    for (auto it = std::sregex_iterator(xml.begin(), xml.end(), item); it != std::sregex_iterator();
         ++it, ++references) {
        EXPECT_EQ((*it)[1], "run.h5");
        EXPECT_TRUE(h5_path_exists(file, (*it)[2])) << (*it)[2];
    }
    H5Fclose(file);
    EXPECT_EQ(references, 3 * 5);  // position, 3 vectors, id per grid
    EXPECT_NE(xml.find("run.h5:/snapshots/000003/angular_velocity"), std::string::npos);
    EXPECT_NE(xml.find("Dimensions=\"40 3\""), std::string::npos);

    // Resumed with fewer snapshots, the rewritten sidecar forgets the dropped ones.
    {
        RunFileWriter writer = RunFileWriter::reopen(path, RunFileExtent{0, 0, 1});
        writer.write_xdmf();
    }
    EXPECT_EQ(count_of(read_text(xdmf), "GridType=\"Uniform\""), 1);
}

TEST(RunFile, ErrorsNameTheFileAndTheObject) {
    TempDir dir;
    const std::string missing = dir.sub("missing.h5");
    try {
        RunFileReader reader(missing);
        FAIL();
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find(missing), std::string::npos) << e.what();
    }

    // An HDF5 file that is not a run file.
    const std::string foreign = dir.sub("foreign.h5");
    H5Fclose(H5Fcreate(foreign.c_str(), H5F_ACC_EXCL, H5P_DEFAULT, H5P_DEFAULT));
    RunFileReader reader(foreign);
    try {
        reader.exits();
        FAIL();
    } catch (const std::runtime_error& e) {
        const std::string message = e.what();
        EXPECT_NE(message.find(foreign), std::string::npos) << message;
        EXPECT_NE(message.find("/exits/particle"), std::string::npos) << message;
    }
    EXPECT_THROW(reader.config_json(), std::runtime_error);
    EXPECT_THROW(RunFileWriter::reopen(foreign, {}), std::runtime_error);
}

}  // namespace
