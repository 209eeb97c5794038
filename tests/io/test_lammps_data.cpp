// `silo export --format lammps-data` and its writer (engine/io/lammps_data.hpp), against the
// state it was given:
//  - a settled 2000-sphere bed read back from the file (parsed here, independently of the
//    writer) gives every active particle's position, velocity and angular velocity bit for bit,
//    in the state's order, with the sphere's diameter and density, inside the box; the angular
//    velocity also equals L / (2/5 m r^2), worked out here from the material;
//  - exited and removed particles are left out, and the count says how many;
//  - a spherocylinder state is refused (the message names the shape and what is allowed), and
//    the command then exits 2 and writes nothing;
//  - an --out that exists is never overwritten (exit 2, contents unchanged); an unknown
//    --format is refused the same way.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "engine/io/checkpoint.hpp"
#include "engine/io/lammps_data.hpp"
#include "tests/common/child_runs.hpp"
#include "tests/common/temp_dir.hpp"

using namespace silo;
namespace fs = std::filesystem;
using silo::test::TempDir;

namespace {

const std::string kSphereState = std::string(SILO_SOURCE_DIR) + "/bench/states/spheres_n2000_seed1.ckpt";
const std::string kRodState = std::string(SILO_SOURCE_DIR) + "/bench/states/rods3.3_n2000_seed1.ckpt";


struct DataAtom {
    int id = 0, type = 0;
    double diameter = 0, density = 0;
    double x[3] = {0, 0, 0}, v[3] = {0, 0, 0}, w[3] = {0, 0, 0};
};

struct DataFile {
    long atoms_declared = -1;
    double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
    std::vector<DataAtom> atoms;
};

// A reader of the data-file layout LAMMPS's read_data takes for atom_style sphere: header
// counts and box, then the Atoms and Velocities sections (ids matched between them).
DataFile parse(const std::string& text) {
    DataFile f;
    std::istringstream in(text);
    std::string line, section;
    std::getline(in, line);  // title
    std::vector<DataAtom> by_id;
    while (std::getline(in, line)) {
        const std::string body = line.substr(0, line.find('#'));
        std::istringstream w(body);
        std::string first;
        if (!(w >> first)) continue;
        if (std::isalpha(static_cast<unsigned char>(first[0]))) {
            section = first;
            continue;
        }
        if (section.empty()) {
            std::istringstream h(body);
            double a, b;
            std::string k1, k2;
            if (body.find("atoms") != std::string::npos) f.atoms_declared = std::stol(first);
            for (int k = 0; k < 3; ++k) {
                const std::string tag = std::string(1, "xyz"[k]) + "lo";
                if (body.find(tag) != std::string::npos && (h >> a >> b)) {
                    f.lo[k] = a;
                    f.hi[k] = b;
                }
            }
            continue;
        }
        std::istringstream r(body);
        int id;
        r >> id;
        if (id > static_cast<int>(by_id.size())) by_id.resize(id);
        DataAtom& a = by_id[id - 1];
        a.id = id;
        if (section == "Atoms") r >> a.type >> a.diameter >> a.density >> a.x[0] >> a.x[1] >> a.x[2];
        if (section == "Velocities") r >> a.v[0] >> a.v[1] >> a.v[2] >> a.w[0] >> a.w[1] >> a.w[2];
    }
    f.atoms = by_id;
    return f;
}

std::string read_file(const std::string& path) {
    std::ifstream in(path);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

bool is_inside(const SimState& s, int i) { return (s.status[i] & kActive) && !(s.status[i] & kExited); }

int inside_count(const SimState& s) {
    int n = 0;
    for (int i = 0; i < s.size(); ++i) n += is_inside(s, i);
    return n;
}

int run_silo(std::vector<std::string> args) {
    args.insert(args.begin(), SILO_EXE);
    return silo::test::run_to_end(args).code;
}

TEST(LammpsData, SphereBedReadsBackBitForBit) {
    const SimState s = read_checkpoint_state(kSphereState);
    ASSERT_GT(s.size(), 0);
    const ShapeProperties& shape = s.runs[0].shape;
    const double d = 2.0 * shape.radius;
    const double density = 620.0;
    const double mass = density * M_PI / 6.0 * d * d * d;
    const double inertia = 0.4 * mass * shape.radius * shape.radius;

    LammpsDataSummary sum;
    const DataFile f = parse(lammps_data_text(s, "test", &sum));
    const int inside = inside_count(s);
    ASSERT_EQ(f.atoms_declared, inside);
    ASSERT_EQ(static_cast<int>(f.atoms.size()), inside);
    EXPECT_EQ(sum.atoms, inside);
    int k = 0;
    for (int i = 0; i < s.size(); ++i) {
        if (!is_inside(s, i)) continue;
        const DataAtom& a = f.atoms[k++];
        ASSERT_EQ(a.id, k);
        EXPECT_EQ(a.type, 1);
        EXPECT_EQ(a.diameter, d);
        EXPECT_NEAR(a.density, density, 1e-9 * density);
        const double x[3] = {s.x[i].x, s.x[i].y, s.x[i].z};
        const double v[3] = {s.v[i].x, s.v[i].y, s.v[i].z};
        const double w[3] = {s.omega[i].x, s.omega[i].y, s.omega[i].z};
        const double L[3] = {s.L[i].x, s.L[i].y, s.L[i].z};
        for (int c = 0; c < 3; ++c) {
            EXPECT_EQ(a.x[c], x[c]) << "particle " << i;
            EXPECT_EQ(a.v[c], v[c]) << "particle " << i;
            EXPECT_EQ(a.w[c], w[c]) << "particle " << i;
            EXPECT_NEAR(a.w[c], L[c] / inertia, 1e-9 * (std::fabs(L[c] / inertia) + 1e-6)) << "particle " << i;
            EXPECT_LT(f.lo[c], a.x[c]);
            EXPECT_GT(f.hi[c], a.x[c]);
        }
    }
    // The silo's cross-section fits in the box.
    const double R = s.runs[0].silo.silo_radius;
    EXPECT_LE(f.lo[0], -R);
    EXPECT_GE(f.hi[1], R);
}

TEST(LammpsData, ExitedAndRemovedParticlesAreLeftOut) {
    SimState s = read_checkpoint_state(kSphereState);
    for (int i = 0; i < s.size(); ++i) s.status[i] = kActive;
    for (int i = 0; i < 10; ++i) s.status[i] = kActive | kExited;  // left, still falling
    for (int i = 10; i < 15; ++i) s.status[i] = 0;                  // removed far below
    LammpsDataSummary sum;
    const DataFile f = parse(lammps_data_text(s, "test", &sum));
    EXPECT_EQ(f.atoms_declared, s.size() - 15);
    EXPECT_EQ(sum.skipped, 15);
    ASSERT_FALSE(f.atoms.empty());
    EXPECT_EQ(f.atoms[0].x[2], s.x[15].z);
    EXPECT_EQ(f.atoms.back().x[0], s.x[s.size() - 1].x);

    for (int i = 0; i < s.size(); ++i) s.status[i] = kActive | kExited;
    EXPECT_THROW(lammps_data_text(s, "test"), LammpsExportError);
}

TEST(LammpsData, SpherocylindersAreRefused) {
    const SimState s = read_checkpoint_state(kRodState);
    try {
        lammps_data_text(s, "test");
        FAIL() << "a rod state was written";
    } catch (const LammpsExportError& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find("spherocylinder"), std::string::npos) << what;
        EXPECT_NE(what.find("allowed: sphere"), std::string::npos) << what;
    }
}

TEST(LammpsData, CommandWritesOnlyNewFilesOfSphereStates) {
    TempDir dir("silo_lammps_data");
    const std::string out = dir.sub("bed.data");
    ASSERT_EQ(run_silo({"export", kSphereState, "--format", "lammps-data", "--out", out}), 0);
    const DataFile f = parse(read_file(out));
    const SimState s = read_checkpoint_state(kSphereState);
    ASSERT_EQ(static_cast<int>(f.atoms.size()), inside_count(s));
    int first = 0;
    while (!is_inside(s, first)) ++first;
    EXPECT_EQ(f.atoms[0].x[1], s.x[first].y);

    // An existing --out stays as it was.
    const std::string before = read_file(out);
    EXPECT_EQ(run_silo({"export", kSphereState, "--format", "lammps-data", "--out", out}), 2);
    EXPECT_EQ(read_file(out), before);

    // A rod state and an unknown format: exit 2, nothing written.
    const std::string rods = dir.sub("rods.data");
    EXPECT_EQ(run_silo({"export", kRodState, "--format", "lammps-data", "--out", rods}), 2);
    EXPECT_FALSE(fs::exists(rods));
    const std::string xyz = dir.sub("bed.xyz");
    EXPECT_EQ(run_silo({"export", kSphereState, "--format", "xyz", "--out", xyz}), 2);
    EXPECT_FALSE(fs::exists(xyz));
}

}  // namespace
