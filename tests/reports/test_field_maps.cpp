// The field maps from field bins (reports/field_bin_figures.cpp) on beds whose fields are known
// without the code: spheres of diameter d on a simple cubic lattice of spacing d fill pi / 6 of
// the space, nothing lies more than a cutoff above the top layer, and a bed moving as a block has
// its speed at every node holding material. A run's bed is lowered bin by bin, so the map of each
// window shows the bed of that window's bins. Also a run file without snapshots asked for
// instants that its CG file lacks (the maps' frames, reports/field_frames.cpp).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <map>
#include <sstream>

#include "analysis/cg_output.hpp"
#include "analysis/field_bins.hpp"
#include "engine/io/run_file.hpp"
#include "engine/physics/shape.hpp"
#include "reports/campaign_data.hpp"
#include "reports/field_bin_figures.hpp"
#include "reports/summary.hpp"
#include "synthetic_campaign.hpp"
#include "tests/common/temp_dir.hpp"

namespace silo::reports {
namespace {

namespace fs = std::filesystem;
using silo::test::TempDir;
using testing::SyntheticCampaign;

constexpr double kD = 0.0099;      // sphere diameter (m), the synthetic campaign's
constexpr double kR = 0.06;        // silo radius of the bins' grid (m)
constexpr double kWidth = 0.25;    // bin width (s)
constexpr double kInstant = 0.05;  // analysis interval (s)
const double kLatticePhi = M_PI / 6;

analysis::CgOptions grid_options() { return analysis::column_cg_options(kD, 2 * kR, 11.5 * kD, 0.0, 0.5 * kD, 24, 60); }

// `layers` layers of a simple cubic lattice filling the silo, all moving down at `speed`.
const analysis::CgFields& lattice_bed(int layers, double speed) {
    static std::map<std::pair<int, double>, analysis::CgFields> done;
    if (auto at = done.find({layers, speed}); at != done.end()) return at->second;
    analysis::CgSnapshot bed{0.0, {}, {}};
    const double volume = M_PI * kD * kD * kD / 6;
    const int n = static_cast<int>(kR / kD);
    for (int k = 0; k < layers; ++k)
        for (int i = -n; i <= n; ++i)
            for (int j = -n; j <= n; ++j)
                if (std::hypot(i * kD, j * kD) <= kR - 0.5 * kD)
                    bed.particles.push_back({static_cast<long>(bed.particles.size()),
                                             {i * kD, j * kD, (k + 0.5) * kD},
                                             {0, 0, -speed},
                                             {0, 0, 1},
                                             volume,
                                             620 * volume});
    return done[{layers, speed}] = analysis::coarse_grain(bed, grid_options());
}

// A run's bins: instants every 50 ms up to `end`, the bed of each bin given by `layers_of_bin`.
analysis::FieldBins run_bins(double width, double end, double speed, int (*layers_of_bin)(int)) {
    analysis::FieldBins bins(grid_options(), width, 240);
    for (int k = 0; k * kInstant < end - 1e-9; ++k) {
        analysis::CgFields fields = lattice_bed(layers_of_bin(static_cast<int>(k * kInstant / kWidth + 1e-9)), speed);
        fields.time = fields.time_first = fields.time_last = k * kInstant;
        bins.add(fields.time, fields);
    }
    return bins;
}

int lowered_bed(int bin) { return bin < 2 ? 12 : bin < 4 ? 9 : bin < 6 ? 6 : 5; }

// D = 60 mm: f = 0 (to 1.5 s, with a stationary-window map) and 0.32 Hz (to 2 s, twice as fast)
// have bins of 0.25 s, 1.28 Hz none. D = 70 mm: f = 0 has bins of 0.25 s, 1.28 Hz of 0.5 s.
std::vector<std::pair<std::string, fs::path>> bin_outputs(const fs::path& dir, const CampaignPoint& p) {
    const std::string stem =
        "runs/D" + std::to_string(static_cast<int>(p.orifice_mm)) + "_f" + std::to_string(p.rotation_hz);
    std::vector<std::pair<std::string, fs::path>> out;
    const auto keep = [&](const analysis::FieldBins& bins) {
        bins.write(dir / (stem + "_bins.h5"));
        out.emplace_back(kFieldBinsArtifact, stem + "_bins.h5");
    };
    if (p.rotation_hz == 0.0) {
        const analysis::FieldBins bins = run_bins(kWidth, 1.5, 0.05, lowered_bed);
        keep(bins);
        if (p.orifice_mm == 60) {
            analysis::write_cg_fields(dir / (stem + "_window.h5"), bins.window(0.5, 1.5)->result());
            out.emplace_back(kWindowMapArtifact, stem + "_window.h5");
        }
    } else if (p.rotation_hz == 0.32 && p.orifice_mm == 60) {
        keep(run_bins(kWidth, 2.0, 0.1, lowered_bed));
    } else if (p.rotation_hz == 1.28 && p.orifice_mm == 70) {
        keep(run_bins(2 * kWidth, 1.5, 0.1, lowered_bed));
    }
    return out;
}

CampaignSummary bins_campaign(const fs::path& dir) {
    SyntheticCampaign spec;
    spec.shapes = {{"spheres", 1.0}};
    spec.orifices_mm = {60, 70};
    spec.frequencies_hz = {0, 0.32, 1.28};
    spec.seeds = 1;
    spec.extra_artifacts = bin_outputs;
    testing::build_synthetic_campaign(dir, spec);
    return summarize(load_campaign(dir), {});
}

struct Block {
    std::string title;
    std::vector<std::array<double, 3>> rows;  // r (mm), z (mm), value
};

std::vector<Block> blocks_of(const std::string& data) {
    std::vector<Block> blocks;
    std::istringstream in(data);
    for (std::string line; std::getline(in, line);) {
        if (line.rfind("# [", 0) == 0) {
            blocks.push_back({line, {}});
            continue;
        }
        std::istringstream row(line);
        std::array<double, 3> v{};
        if (!blocks.empty() && row >> v[0] >> v[1] >> v[2]) blocks.back().rows.push_back(v);
    }
    return blocks;
}

const Figure* figure(const FigurePlan& plan, const std::string& name) {
    for (const Figure& f : plan.figures)
        if (f.name == name) return &f;
    return nullptr;
}

const Block* block(const std::vector<Block>& blocks, const std::string& part) {
    for (const Block& b : blocks)
        if (b.title.find(part) != std::string::npos) return &b;
    return nullptr;
}

// The bed of `layers` layers: pi / 6 inside (two diameters from its bounds), nothing two
// diameters above its top, and phi falling through half of pi / 6 within d / 2 of the top.
void expect_lattice_bed(const Block& map, int layers) {
    const double top_mm = 1e3 * layers * kD, d_mm = 1e3 * kD, R_mm = 1e3 * kR;
    // One column of nodes, near half the radius, scanned upwards for the fall through pi / 12.
    const double column_mm = 1e3 * grid_options().grid.r(12);
    int inside = 0;
    double crossing = NAN, previous_z = 0, previous_phi = 0;
    for (const auto& [r, z, phi] : map.rows) {
        if (std::abs(r) < R_mm - 3 * d_mm && z > 2 * d_mm && z < top_mm - 2 * d_mm) {
            EXPECT_GT(phi, 0.50) << map.title << " r " << r << " z " << z;
            EXPECT_LT(phi, 0.55) << map.title << " r " << r << " z " << z;
            ++inside;
        }
        if (z > top_mm + 2 * d_mm) EXPECT_EQ(phi, 0.0) << map.title << " z " << z;
        if (std::abs(r - column_mm) > 1e-6) continue;
        if (std::isnan(crossing) && previous_phi >= kLatticePhi / 2 && phi < kLatticePhi / 2)
            crossing = previous_z + (previous_phi - kLatticePhi / 2) / (previous_phi - phi) * (z - previous_z);
        previous_z = z;
        previous_phi = phi;
    }
    EXPECT_GT(inside, 50) << map.title;
    EXPECT_NEAR(crossing, top_mm, 0.5 * d_mm) << map.title;
}

TEST(FieldBinMaps, CommonInstantsShowEachWindowsBedForEveryRow) {
    TempDir dir;
    const CampaignSummary s = bins_campaign(dir.path());
    FieldMapOptions options;
    options.half_width = 0.25;
    FigurePlan plan;
    add_field_bin_maps(s, plan, options);

    const Figure* phi = figure(plan, "figT_phi_s0_D60");
    ASSERT_NE(phi, nullptr);
    const std::vector<Block> maps = blocks_of(phi->data);
    // The instants every row holds whole: f = 0 ends at 1.5 s, so 0.25, 0.75 and 1.25 s.
    for (const char* t : {"{/:Italic t} = 0.25 s", "{/:Italic t} = 0.75 s", "{/:Italic t} = 1.25 s", "'stationary'"})
        EXPECT_NE(phi->body.find(t), std::string::npos) << t;
    EXPECT_EQ(phi->body.find("1.75 s"), std::string::npos);
    const std::pair<const char*, int> beds[] = {{"t = 0.25 s", 12}, {"t = 0.75 s", 9}, {"t = 1.25 s", 6}};
    for (const char* f : {"f = 0 Hz", "f = 0.32 Hz"})
        for (const auto& [t, layers] : beds) {
            const Block* map = block(maps, std::string(f) + ", " + t);
            ASSERT_NE(map, nullptr) << f << " " << t;
            expect_lattice_bed(*map, layers);
        }
    EXPECT_NE(block(maps, "(stationary window)"), nullptr);
    EXPECT_EQ(block(maps, "f = 1.28 Hz"), nullptr);
    EXPECT_NE(phi->caption.find("f = 1.28 Hz left out (no field bins"), std::string::npos) << phi->caption;

    // A bed moving as a block has that speed wherever it holds material: each row is its own run.
    const std::vector<Block> speeds = blocks_of(figure(plan, "figT_speed_s0_D60")->data);
    for (const auto& [f, speed] :
         {std::pair{"f = 0 Hz, t = 0.75 s", 0.05}, std::pair{"f = 0.32 Hz, t = 0.75 s", 0.1}}) {
        const Block* map = block(speeds, f);
        ASSERT_NE(map, nullptr) << f;
        for (const auto& [r, z, v] : map->rows)
            if (z < 1e3 * 9 * kD) EXPECT_NEAR(v, speed, 1e-9) << f << " z " << z;
    }
    // Spheres: no orientation maps.
    EXPECT_EQ(figure(plan, "figT_ozz_s0_D60"), nullptr);
}

TEST(FieldBinMaps, BinsOfAnotherWidthAreNotMixedIn) {
    TempDir dir;
    const CampaignSummary s = bins_campaign(dir.path());
    FieldMapOptions options;
    options.half_width = 0.25;
    FigurePlan plan;
    add_field_bin_maps(s, plan, options);
    const Figure* phi = figure(plan, "figT_phi_s0_D70");
    ASSERT_NE(phi, nullptr);
    const std::vector<Block> maps = blocks_of(phi->data);
    EXPECT_NE(block(maps, "f = 0 Hz, t = 0.75 s"), nullptr);
    EXPECT_EQ(block(maps, "f = 1.28 Hz"), nullptr);
    EXPECT_NE(phi->caption.find("f = 1.28 Hz left out"), std::string::npos) << phi->caption;
    EXPECT_NE(phi->caption.find("bins of 0.5 s, not the 0.25 s of the first row"), std::string::npos) << phi->caption;
    EXPECT_NE(phi->caption.find("f = 0.32 Hz left out (no field bins"), std::string::npos) << phi->caption;
}

TEST(FieldBinMaps, InstantsTheBinsCannotGiveWholeHaveNoMap) {
    TempDir dir;
    const CampaignSummary s = bins_campaign(dir.path());
    FieldMapOptions options;
    options.half_width = 0.25;
    // 1.75 s: f = 0 ended at 1.5 s. 0.4 s: [0.15, 0.65) would cut two bins.
    options.times = {1.75, 0.4};
    FigurePlan plan;
    add_field_bin_maps(s, plan, options);
    const Figure* phi = figure(plan, "figT_phi_s0_D60");
    ASSERT_NE(phi, nullptr);
    const std::vector<Block> maps = blocks_of(phi->data);
    const Block* late = block(maps, "f = 0.32 Hz, t = 1.75 s");
    ASSERT_NE(late, nullptr);
    expect_lattice_bed(*late, 5);
    EXPECT_EQ(block(maps, "f = 0 Hz, t = 1.75 s"), nullptr);
    EXPECT_EQ(block(maps, "t = 0.4 s"), nullptr);
    EXPECT_NE(phi->body.find("no data"), std::string::npos);
    EXPECT_NE(phi->caption.find("'no data'"), std::string::npos);
}

TEST(FieldBinMaps, ACampaignWithoutFieldBinsHasNoFigureAndNothingMissing) {
    TempDir dir;
    SyntheticCampaign spec;
    spec.shapes = {{"spheres", 1.0}};
    spec.orifices_mm = {60};
    spec.frequencies_hz = {0, 0.32};
    spec.seeds = 1;
    testing::build_synthetic_campaign(dir.path(), spec);
    FigurePlan plan;
    add_field_bin_maps(summarize(load_campaign(dir.path()), {}), plan, {});
    EXPECT_TRUE(plan.figures.empty());
    EXPECT_TRUE(plan.missing.empty());
}

// A campaign without snapshots whose CG frames lie at other instants than asked: the run file
// has no snapshot to coarse grain, so those instants are simply left out.
TEST(FieldFrames, InstantsNeitherTheCgFileNorASnapshotFreeRunFileHoldAreLeftOut) {
    TempDir dir;
    analysis::CgFields frame = lattice_bed(6, 0.05);
    frame.time = frame.time_first = frame.time_last = 0.25;
    analysis::write_cg_fields(dir / "cg_fields.h5", frame);
    const ShapeProperties p = spherocylinder_properties(kD, 0.0, 620.0);
    {
        RunFileWriter::create(dir.sub("run.h5"), "{}", {p.radius, p.half_axis, p.volume, p.mass, p.equivalent_diameter},
                              {"time"});
    }
    const CgFile file = frames_at({dir / "cg_fields.h5", dir / "run.h5"}, {0.25, 1.0, 2.0}, 0.25);
    ASSERT_EQ(file.frames.size(), 1u);
    EXPECT_DOUBLE_EQ(file.frames[0].time, 0.25);
}

}  // namespace
}  // namespace silo::reports
