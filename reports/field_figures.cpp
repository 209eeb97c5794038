#include "reports/field_figures.hpp"

#include <hdf5.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "engine/io/run_file.hpp"
#include "reports/text_escape.hpp"

namespace silo::reports {

namespace fs = std::filesystem;

namespace {

// HDF5 prints its error stack to stderr by default; a missing dataset is an ordinary outcome
// here, reported as an exception, so the printing is off while this file reads.
class QuietHdf5 {
public:
    QuietHdf5() {
        H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
        H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    }
    ~QuietHdf5() { H5Eset_auto2(H5E_DEFAULT, func_, data_); }
    QuietHdf5(const QuietHdf5&) = delete;
    QuietHdf5& operator=(const QuietHdf5&) = delete;

private:
    H5E_auto2_t func_ = nullptr;
    void* data_ = nullptr;
};

// Closes an HDF5 handle on scope exit; a negative id throws.
class Handle {
public:
    Handle(hid_t id, herr_t (*close)(hid_t), const std::string& what) : id_(id), close_(close) {
        if (id_ < 0) throw std::runtime_error("CG file: cannot open " + what);
    }
    ~Handle() { close_(id_); }
    Handle(const Handle&) = delete;
    Handle& operator=(const Handle&) = delete;
    operator hid_t() const { return id_; }

private:
    hid_t id_;
    herr_t (*close_)(hid_t);
};

std::vector<double> read_doubles(hid_t file, const std::string& path, std::size_t expected) {
    const Handle set(H5Dopen2(file, path.c_str(), H5P_DEFAULT), H5Dclose, path);
    const Handle space(H5Dget_space(set), H5Sclose, path + " (dataspace)");
    const hssize_t n = H5Sget_simple_extent_npoints(space);
    if (n < 0 || (expected && static_cast<std::size_t>(n) != expected))
        throw std::runtime_error("CG file: " + path + " has " + std::to_string(n) + " values, expected " +
                                 std::to_string(expected));
    std::vector<double> values(static_cast<std::size_t>(n));
    if (H5Dread(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()) < 0)
        throw std::runtime_error("CG file: cannot read " + path);
    return values;
}

double read_double_attribute(hid_t object, const char* name, double fallback) {
    if (H5Aexists(object, name) <= 0) return fallback;
    const Handle attribute(H5Aopen(object, name, H5P_DEFAULT), H5Aclose, name);
    double v = fallback;
    if (H5Aread(attribute, H5T_NATIVE_DOUBLE, &v) < 0) return fallback;
    return v;
}

std::string frame_group(int k) {
    char b[32];
    std::snprintf(b, sizeof b, "/frame_%04d", k);
    return b;
}

// Viridis, as a gnuplot palette (perceptually uniform, readable in grey).
constexpr const char* kPalette =
    "set palette defined (0 '#440154', 1 '#3b528b', 2 '#21918c', 3 '#5ec962', 4 '#fde725')\n";

struct MapQuantity {
    const char* key;
    const char* figure;  // name prefix
    const char* title;
    const char* label;
};
constexpr MapQuantity kMaps[] = {
    {"phi", "fig06_phi", "Packing fraction phi(r, z) (paper Fig. 6)", "φ"},
    {"speed", "fig07_speed", "In-plane speed with velocity arrows (paper Fig. 7)", "|{/:Italic v}| (m s^{-1})"},
    {"o_zz", "figS_ozz", "Orientation O_zz(r, z) (supplement)", "{/:Italic O}_{zz}"},
    {"s", "figS_nematic", "Nematic order S(r, z) (supplement)", "{/:Italic S}"},
};

double map_value(const CgFrame& frame, const std::string& key, std::size_t node) {
    if (key == "phi") return frame.phi[node];
    if (key == "speed") return std::hypot(frame.v_r[node], frame.v_z[node]);
    if (key == "o_zz") return frame.o_zz[node];
    return frame.s[node];
}

// The chosen run of each frequency row of a (shape, D) group.
struct MapRun {
    double rotation_hz;
    fs::path file;
};

// The run's CG file: its 'cg_fields' artifact, else a cg_fields.h5 that `silo cg RUN_DIR` wrote
// beside the run file (or in the task's run_dir) without registering it.
std::optional<fs::path> cg_file_of(const RunData& run, const fs::path& campaign_dir) {
    if (const db::Artifact* a = run.artifact(kCgFieldsArtifact)) return campaign_dir / a->path;
    std::vector<fs::path> candidates;
    for (const char* kind : kRunFileArtifacts)
        if (const db::Artifact* a = run.artifact(kind)) candidates.push_back(campaign_dir / fs::path(a->path).parent_path() / "cg_fields.h5");
    if (run.run_dir) candidates.push_back(campaign_dir / *run.run_dir / "cg_fields.h5");
    for (const fs::path& p : candidates)
        if (fs::is_regular_file(p)) return p;
    return std::nullopt;
}

}  // namespace

CgFile read_cg_file(const fs::path& path, const std::vector<int>& frames) {
    QuietHdf5 quiet;
    if (!fs::is_regular_file(path)) throw std::runtime_error("CG file " + path.string() + " does not exist");
    const Handle file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose, path.string());
    CgFile out;
    out.r = read_doubles(file, "/grid/r", 0);
    out.z = read_doubles(file, "/grid/z", 0);
    while (H5Lexists(file, frame_group(out.frame_count).c_str() + 1, H5P_DEFAULT) > 0) ++out.frame_count;
    const std::size_t nodes = out.r.size() * out.z.size();
    std::set<int> done;
    for (int k : frames) {
        if (k < 0) k += out.frame_count;
        if (k < 0 || k >= out.frame_count || !done.insert(k).second) continue;
        const std::string g = frame_group(k);
        const Handle group(H5Gopen2(file, g.c_str(), H5P_DEFAULT), H5Gclose, g);
        CgFrame f;
        f.time = read_double_attribute(group, "time", 0.0);
        f.phi = read_doubles(file, g + "/packing_fraction", nodes);
        f.v_r = read_doubles(file, g + "/velocity_r", nodes);
        f.v_z = read_doubles(file, g + "/velocity_z", nodes);
        f.o_zz = read_doubles(file, g + "/orientation_zz", nodes);
        f.s = read_doubles(file, g + "/nematic_order", nodes);
        out.frames.push_back(std::move(f));
    }
    return out;
}

double mass_flow_index(const CgFile& file, const CgFrame& frame) {
    if (file.r.empty() || file.z.empty()) return 0.0;
    const double R = file.r.back() + 0.5 * (file.r.size() > 1 ? file.r[1] - file.r[0] : file.r[0]);
    double wall = 0, wall_w = 0, axis = 0, axis_w = 0;
    for (std::size_t iz = 0; iz < file.z.size(); ++iz) {
        if (file.z[iz] < 0.5 * R || file.z[iz] > 1.5 * R) continue;
        for (std::size_t ir = 0; ir < file.r.size(); ++ir) {
            const std::size_t n = iz * file.r.size() + ir;
            const double w = frame.phi[n] * file.r[ir];  // phi dV, dV ~ r dr dz
            if (file.r[ir] > 0.6 * R) wall += w * std::abs(frame.v_z[n]), wall_w += w;
            else if (file.r[ir] < 0.3 * R) axis += w * std::abs(frame.v_z[n]), axis_w += w;
        }
    }
    if (wall_w <= 0 || axis_w <= 0 || axis <= 0) return 0.0;
    return (wall / wall_w) / (axis / axis_w);
}

FieldFigureResult add_field_maps(const CampaignSummary& s, FigurePlan& plan, int max_groups) {
    FieldFigureResult result;
    // (shape index, D) -> f -> the run of the lowest seed with a CG file.
    std::map<std::pair<std::size_t, double>, std::map<double, const RunData*>> groups;
    std::map<const RunData*, fs::path> cg_path;
    for (const RunData& run : s.data.runs) {
        const std::optional<fs::path> path = cg_file_of(run, s.data.directory);
        if (!path) continue;
        cg_path[&run] = *path;
        std::size_t k = 0;
        while (k < s.data.shapes.size() && s.data.shapes[k].label != run.shape) ++k;
        auto& slot = groups[{k, run.orifice_mm}][run.rotation_hz];
        if (!slot || run.seed < slot->seed) slot = &run;
    }
    if (groups.empty()) {
        for (const MapQuantity& q : kMaps)
            plan.skip(q.figure, q.title,
                      "no finished run has a coarse-grained field file (artifact kind 'cg_fields', or cg_fields.h5 "
                      "beside its run.h5: `silo cg RUN_DIR` writes one)");
        return result;
    }
    std::vector<std::string> problems;
    int drawn = 0;
    for (const auto& [key, by_f] : groups) {
        const ShapeInfo& shape = s.data.shapes.at(key.first);
        const double D = key.second;
        // Rows: f = 0, the paper's 0.32 Hz and the fastest, where present; else the first three.
        std::vector<double> rows;
        for (double want : {0.0, 0.32, by_f.rbegin()->first})
            for (const auto& [f, run] : by_f)
                if (same_value(f, want) && std::find(rows.begin(), rows.end(), f) == rows.end()) rows.push_back(f);
        for (const auto& [f, run] : by_f)
            if (rows.size() < 3 && std::find(rows.begin(), rows.end(), f) == rows.end()) rows.push_back(f);
        std::sort(rows.begin(), rows.end());

        std::vector<std::pair<double, CgFile>> files;
        for (double f : rows) {
            const RunData* run = by_f.at(f);
            const fs::path path = cg_path.at(run);
            try {
                CgFile file = read_cg_file(path, {0, -1});  // first and last; the middle needs the count
                if (file.frame_count > 2) {
                    CgFile middle = read_cg_file(path, {file.frame_count / 2});
                    file.frames.insert(file.frames.begin() + 1, middle.frames.begin(), middle.frames.end());
                }
                if (file.frames.empty()) throw std::runtime_error("no frames");
                const CgFrame& centre = file.frames[file.frames.size() / 2];
                result.mass_flow.push_back({shape.label, D, f, mass_flow_index(file, centre)});
                files.emplace_back(f, std::move(file));
            } catch (const std::exception& e) {
                problems.push_back(path.string() + ": " + e.what());
            }
        }
        if (files.empty() || drawn >= max_groups) continue;
        ++drawn;
        const CgFile& grid = files.front().second;
        const double R = grid.r.back() + 0.5 * (grid.r.size() > 1 ? grid.r[1] - grid.r[0] : grid.r[0]);
        // Crop at the top of the column: the highest node with phi > 0.05 in any frame shown.
        double z_top = grid.z.front();
        for (const auto& [f, file] : files)
            for (const CgFrame& fr : file.frames)
                for (std::size_t n = 0; n < fr.phi.size(); ++n)
                    if (fr.phi[n] > 0.05) z_top = std::max(z_top, file.z[n / file.r.size()]);
        z_top = std::min(grid.z.back(), z_top + 0.02);

        const int nrows = static_cast<int>(files.size());
        int ncols = 0;
        for (const auto& [f, file] : files) ncols = std::max(ncols, static_cast<int>(file.frames.size()));
        // Panels mirrored about the axis (the silo's cross-section), drawn at true aspect ratio.
        const PanelMargins margins{1.6, 1.7, 1.1, 0.45, 0.25, 0.5};
        const double panel_w = (kSingleColumnCm - margins.left_cm - margins.right_cm - (ncols - 1) * margins.x_spacing_cm) / ncols;
        const double panel_h = panel_w * z_top / (2 * R);
        const double height = std::min(24.0, nrows * panel_h + (nrows - 1) * margins.y_spacing_cm + margins.bottom_cm + margins.top_cm);

        for (const MapQuantity& q : kMaps) {
            const std::string quantity = q.key;
            DataBlocks data;
            double lo = quantity == "s" ? 1.0 / 3.0 : 0.0, hi = quantity == "o_zz" || quantity == "s" ? 1.0 : 0.0;
            if (quantity == "phi" || quantity == "speed") {
                for (const auto& [f, file] : files)
                    for (const CgFrame& fr : file.frames)
                        for (std::size_t n = 0; n < fr.phi.size(); ++n) hi = std::max(hi, map_value(fr, quantity, n));
                if (!(hi > 0)) hi = 1;
            }
            const PanelGrid grid{nrows, ncols, kSingleColumnCm, height, margins};
            std::string body = grid.layout() + kPalette;
            int panel = 0;
            for (int row = 0; row < nrows; ++row) {
                const auto& [f, file] = files[row];
                for (int col = 0; col < ncols; ++col, ++panel) {
                    body += panel_reset();
                    body += "set size ratio -1\nset xrange [" + number_text(-1e3 * R) + ":" + number_text(1e3 * R) + "]\n";
                    body += "set yrange [0:" + number_text(1e3 * z_top) + "]\nset cbrange [" + number_text(lo) + ":" + number_text(hi) + "]\n";
                    body += "set tics font \",6\"\nset xtics 50\nset ytics 100\n";
                    body += row == nrows - 1 ? grid.xlabel("{/:Italic r} (mm)") : "set format x ''\n";
                    body += col == 0 ? grid.ylabel("{/:Italic z} (mm)") : "set format y ''\n";
                    if (panel == nrows * ncols - 1)
                        body += "set colorbox user origin screen " + number_text(1 - 1.45 / kSingleColumnCm) +
                                ", screen 0.2 size screen 0.025, screen 0.6\nset cblabel " + gnuplot_quote(q.label) +
                                " font \",7\"\nset cbtics font \",6\"\n";
                    else
                        body += "unset colorbox\n";
                    if (col >= static_cast<int>(file.frames.size())) {
                        body += "plot NaN notitle\n";
                        continue;
                    }
                    const CgFrame& frame = file.frames[col];
                    const int block = data.begin(shape.label + ", D = " + number_text(D) + " mm, f = " + number_text(f) +
                                                 " Hz, t = " + number_text(frame.time) + " s: r (mm), z (mm), " + quantity);
                    const std::size_t nr = file.r.size();
                    for (std::size_t iz = 0; iz < file.z.size() && file.z[iz] <= z_top; ++iz) {
                        // Mirrored: -r ... r, each row one scan line of the image.
                        for (std::size_t k = nr; k-- > 0;) data.row({-1e3 * file.r[k], 1e3 * file.z[iz], map_value(frame, quantity, iz * nr + k)});
                        for (std::size_t k = 0; k < nr; ++k) data.row({1e3 * file.r[k], 1e3 * file.z[iz], map_value(frame, quantity, iz * nr + k)});
                        data.blank_line();
                    }
                    body += "set label 1 " + gnuplot_quote(number_text(f) + " Hz, " + number_text(frame.time) + " s") +
                            " at graph 0.5,1.06 center font \",6\" noenhanced\n";
                    std::string plot = "plot data index " + std::to_string(block) + " using 1:2:3 with image notitle";
                    if (quantity == "speed") {
                        // Arrows of (v_r, v_z) on a coarse subset of nodes, longest = 8 % of the width.
                        double vmax = 0;
                        for (std::size_t n = 0; n < frame.v_r.size(); ++n) vmax = std::max(vmax, std::hypot(frame.v_r[n], frame.v_z[n]));
                        const int arrows = data.begin("velocity arrows: r, z, dr, dz (mm)");
                        const double scale = vmax > 0 ? 0.16 * 1e3 * R / vmax : 0.0;
                        const std::size_t step_r = std::max<std::size_t>(1, nr / 5), step_z = std::max<std::size_t>(1, file.z.size() / 14);
                        for (std::size_t iz = step_z / 2; iz < file.z.size() && file.z[iz] <= z_top; iz += step_z)
                            for (std::size_t k = step_r / 2; k < nr; k += step_r) {
                                const std::size_t n = iz * nr + k;
                                if (frame.phi[n] < 0.05) continue;
                                for (double side : {-1.0, 1.0})
                                    data.row({side * 1e3 * file.r[k], 1e3 * file.z[iz], side * scale * frame.v_r[n], scale * frame.v_z[n]});
                            }
                        plot += ", data index " + std::to_string(arrows) +
                                " using 1:2:3:4 with vectors head size screen 0.006,25 lc rgb '#ffffff' lw 0.6 notitle";
                    }
                    body += plot + "\n";
                }
            }
            body += "unset multiplot\n";
            const std::string name = std::string(q.figure) + "_s" + std::to_string(key.first) + "_D" + number_slug(D);
            plan.add({name, std::string(q.title) + ": " + shape.label + ", D = " + number_text(D) + " mm",
                      "Azimuthally averaged coarse-grained field in the (r, z) plane, mirrored about the axis; rows: "
                      "rotation frequency, columns: first, middle and last frame of the run's CG file (lowest seed).",
                      kSingleColumnCm, height, data.str(), body});
        }
    }
    if (drawn == 0)
        for (const MapQuantity& q : kMaps)
            plan.skip(q.figure, q.title, "the CG files could not be read: " + (problems.empty() ? std::string("?") : problems.front()));
    return result;
}

void add_silo_picture(const CampaignSummary& s, FigurePlan& plan) {
    const std::string name = "fig01_silo", title = "The silo with its particles (paper Fig. 1)";
    // The run closest to the paper's picture: L/d = 3.3, rotating.
    const auto run_file = [](const RunData& r) -> const db::Artifact* {
        for (const char* kind : kRunFileArtifacts)
            if (const db::Artifact* a = r.artifact(kind)) return a;
        return nullptr;
    };
    const RunData* chosen = nullptr;
    const auto score = [&](const RunData& r) {
        const ShapeInfo* shape = s.data.shape(r.shape);
        return std::abs((shape ? shape->aspect_ratio : 1.0) - 3.3) + (r.rotation_hz > 0 ? 0.0 : 0.5);
    };
    for (const RunData& run : s.data.runs)
        if (run_file(run) && (!chosen || score(run) < score(*chosen))) chosen = &run;
    if (!chosen) return plan.skip(name, title, "no finished run has a run file (artifact kind 'run_file' or 'run_h5')");

    const fs::path path = s.data.directory / run_file(*chosen)->path;
    try {
        RunFileReader reader(path.string());
        const std::int64_t count = reader.snapshot_count();
        if (count == 0) return plan.skip(name, title, "the run file " + path.string() + " holds no snapshot");
        const ParticleAttributes particle = reader.particle();
        const nlohmann::json config = nlohmann::json::parse(reader.config_json(), nullptr, false);
        double R = 0.095, orifice = 1e-3 * chosen->orifice_mm;
        if (config.is_object() && config.contains("silo")) {
            R = 0.5 * config["silo"].value("diameter", 0.19);
            orifice = config["silo"].value("orifice_diameter", orifice);
        }
        // The last snapshot that still holds half the particles of the first (discharges end empty);
        // particle counts only fall, so a binary search finds it.
        const std::size_t full = reader.snapshot(0).id.size();
        std::int64_t lo = 0, hi = count - 1;
        while (lo < hi) {
            const std::int64_t mid = (lo + hi + 1) / 2;
            if (reader.snapshot(mid).id.size() * 2 >= full) lo = mid;
            else hi = mid - 1;
        }
        const Snapshot snap = reader.snapshot(lo);
        const double r = particle.radius, half = particle.half_axis;
        // A cut through the axis, one particle length thick.
        const double slab = std::max(2 * (half + r), 2 * r);
        DataBlocks data;
        const int block = data.begin("cut |y| < " + number_text(1e3 * slab / 2) + " mm: x (mm), z (mm), radius (mm), speed (m/s)");
        double z_top = 0, vmax = 0;
        for (std::size_t i = 0; i < snap.id.size(); ++i) {
            const Vec3& c = snap.position[i];
            if (std::abs(c.y) > slab / 2 || c.z < -0.05) continue;
            const Vec3& v = snap.velocity[i];
            const double speed = std::sqrt(v.x * v.x + v.y * v.y + v.z * v.z);
            vmax = std::max(vmax, speed);
            // The silhouette of a capsule is the union of discs along its projected axis.
            const Vec3& a = snap.axis[i];
            const double projected = 2 * half * std::hypot(a.x, a.z);
            const int discs = 1 + static_cast<int>(std::ceil(projected / (0.5 * r)));
            for (int k = 0; k < discs; ++k) {
                const double t = discs == 1 ? 0.0 : -half + 2 * half * k / (discs - 1);
                data.row({1e3 * (c.x + t * a.x), 1e3 * (c.z + t * a.z), 1e3 * r, speed});
                z_top = std::max(z_top, c.z + half + r);
            }
        }
        z_top = std::max(z_top, 2 * R) + 0.01;
        std::string body = panel_reset() + kPalette;
        body += "set size ratio -1\nset xrange [" + number_text(-1e3 * R - 5) + ":" + number_text(1e3 * R + 5) + "]\n";
        body += "set yrange [-20:" + number_text(1e3 * z_top) + "]\nset cbrange [0:" + number_text(vmax > 0 ? vmax : 1) + "]\n";
        body += "set xlabel '{/:Italic x} (mm)'\nset ylabel '{/:Italic z} (mm)'\nset cblabel '|{/:Italic v}| (m s^{-1})'\n";
        // Walls and the bottom with its orifice.
        const std::string Rm = number_text(1e3 * R), Dh = number_text(0.5e3 * orifice), top = number_text(1e3 * z_top);
        body += "set arrow 1 from -" + Rm + ",0 to -" + Rm + "," + top + " nohead lw 1.5 front\n";
        body += "set arrow 2 from " + Rm + ",0 to " + Rm + "," + top + " nohead lw 1.5 front\n";
        body += "set arrow 3 from -" + Rm + ",0 to -" + Dh + ",0 nohead lw 1.5 front\n";
        body += "set arrow 4 from " + Dh + ",0 to " + Rm + ",0 nohead lw 1.5 front\n";
        body += "set label 1 " + gnuplot_quote(chosen->shape + ", D = " + number_text(chosen->orifice_mm) + " mm, f = " +
                                               number_text(chosen->rotation_hz) + " Hz, t = " + number_text(snap.time) + " s") +
                " at screen 0.02,0.985 left font \",6\" noenhanced\n";
        body += "set style fill solid 1.0 noborder\n";
        body += "plot data index " + std::to_string(block) + " using 1:2:3:4 with circles lc palette notitle\n";
        plan.add({name, title,
                  "Vertical cut through the axis (particles with |y| below half a particle length) of one run, the last "
                  "snapshot still holding half of the particles; colour: speed. Walls and the orifice outlined.",
                  kSingleColumnCm, std::min(14.0, 8.6 * (z_top + 0.03) / (2 * R + 0.03) * 0.8), data.str(), body});
    } catch (const std::exception& e) {
        plan.skip(name, title, "cannot read " + path.string() + ": " + e.what());
    }
}

}  // namespace silo::reports
