#include "reports/field_figures.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>

#include "analysis/streamlines.hpp"
#include "reports/text_escape.hpp"

namespace silo::reports {

namespace fs = std::filesystem;

namespace {

struct MapQuantity {
    const char* key;
    const char* figure;  // name prefix
    const char* title;
    const char* label;   // colour bar label, with the unit
};
constexpr MapQuantity kMaps[] = {
    {"phi", "fig06_phi", "Packing fraction phi(r, z) (paper Fig. 6)", "packing fraction φ"},
    {"speed", "fig07_speed", "In-plane speed with streamlines (paper Fig. 7)",
     "in-plane speed |{/:Italic v}| (m s^{-1})"},
    {"o_zz", "figS_ozz", "Orientation O_zz(r, z) (supplement Fig. S1a)", "vertical orientation {/:Italic O}_{zz}"},
    {"s", "figS_nematic", "Nematic order S(r, z) (supplement Fig. S1b)", "nematic order {/:Italic S}"},
};

double map_value(const CgFrame& frame, const std::string& key, std::size_t node) {
    if (key == "phi") return frame.phi[node];
    if (key == "speed") return std::hypot(frame.v_r[node], frame.v_z[node]);
    if (key == "o_zz") return frame.o_zz[node];
    return frame.s[node];
}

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

FrameSources sources_of(const RunData& run, const fs::path& campaign_dir) {
    FrameSources s;
    s.cg_file = cg_file_of(run, campaign_dir);
    if (const db::Artifact* a = run_file_artifact(run); a && fs::is_regular_file(campaign_dir / a->path))
        s.run_file = campaign_dir / a->path;
    return s;
}

// Tic step for the mirrored r axis: ticks at -step, 0, step (1, 2 or 5 times a power of ten, at
// most 0.8 R so that the values of neighbouring panels do not touch), three values in mm.
double radius_step(double R_mm) {
    const double limit = 0.8 * R_mm, magnitude = std::pow(10.0, std::floor(std::log10(limit)));
    double best = magnitude;
    for (double m : {1.0, 2.0, 5.0})
        if (m * magnitude <= limit * 1.0001) best = m * magnitude;
    return best;
}

// The colour scale's top: the largest value, or for the speed (whose jet below the orifice is
// an order of magnitude faster than the bulk) the 98th percentile of the nodes holding material.
double colour_top(const std::vector<const CgFrame*>& frames, const std::string& key) {
    std::vector<double> values;
    double hi = 0;
    for (const CgFrame* f : frames)
        for (std::size_t n = 0; n < f->phi.size(); ++n) {
            const double v = map_value(*f, key, n);
            hi = std::max(hi, v);
            if (f->phi[n] > 0.1) values.push_back(v);
        }
    if (key == "speed" && values.size() > 10) {
        std::sort(values.begin(), values.end());
        hi = values[static_cast<std::size_t>(0.98 * (values.size() - 1))];
    }
    return hi > 0 ? hi : 1.0;
}

// White streamlines over the speed map: seeds along a horizontal line at 3/4 of this frame's
// column height, each traced up to the surface and down to the orifice, mirrored to the left half.
int add_streamlines(DataBlocks& data, const CgFile& file, const CgFrame& frame) {
    const analysis::PlaneField field{file.r, file.z, frame.v_r, frame.v_z, frame.phi, 0.1};
    const double R = grid_radius(file);
    double z_column = 0;
    for (std::size_t n = 0; n < frame.phi.size(); ++n)
        if (frame.phi[n] > 0.1) z_column = std::max(z_column, file.z[n / file.r.size()]);
    const auto lines = analysis::streamlines_from_line(field, {0.1 * R, 0.75 * z_column}, {0.9 * R, 0.75 * z_column}, 6);
    if (lines.empty()) return -1;
    const int block = data.begin("streamlines of (v_r, v_z): r (mm), z (mm); one line per paragraph, both halves");
    for (double side : {-1.0, 1.0})
        for (const analysis::Polyline& line : lines) {
            for (const analysis::Point2& p : line) data.row({side * 1e3 * p.r, 1e3 * p.z});
            data.blank_line();
        }
    return block;
}

struct Row {
    double rotation_hz;
    CgFile file;
};

}  // namespace

const db::Artifact* run_file_artifact(const RunData& run) {
    for (const char* kind : kRunFileArtifacts)
        if (const db::Artifact* a = run.artifact(kind)) return a;
    return nullptr;
}

FieldFigureResult add_field_maps(const CampaignSummary& s, FigurePlan& plan, const FieldMapOptions& options) {
    FieldFigureResult result;
    // (shape index, D) -> f -> the run of the lowest seed with a CG file or a run file.
    std::map<std::pair<std::size_t, double>, std::map<double, const RunData*>> groups;
    std::map<const RunData*, FrameSources> sources;
    for (const RunData& run : s.data.runs) {
        FrameSources src = sources_of(run, s.data.directory);
        if (!src.cg_file && !(src.run_file && !options.times.empty())) continue;
        sources[&run] = src;
        std::size_t k = 0;
        while (k < s.data.shapes.size() && s.data.shapes[k].label != run.point.shape) ++k;
        auto& slot = groups[{k, run.point.orifice_mm}][run.point.rotation_hz];
        if (!slot || run.point.seed < slot->point.seed) slot = &run;
    }
    if (groups.empty()) {
        for (const MapQuantity& q : kMaps)
            plan.skip(q.figure, q.title,
                      "no finished run has a coarse-grained field file (artifact kind 'cg_fields', or cg_fields.h5 "
                      "beside its run.h5: `silo cg RUN_DIR` writes one), nor a run file to coarse grain at --times");
        return result;
    }
    std::vector<std::string> problems;
    int drawn = 0;
    for (const auto& [key, by_f] : groups) {
        const ShapeInfo& shape = s.data.shapes.at(key.first);
        const double D = key.second;
        // Rows: f = 0, the paper's 0.32 Hz and the fastest, where present; else the first three.
        std::vector<double> wanted_f;
        for (double want : {0.0, 0.32, by_f.rbegin()->first})
            if (by_f.count(want) && std::find(wanted_f.begin(), wanted_f.end(), want) == wanted_f.end()) wanted_f.push_back(want);
        for (const auto& [f, run] : by_f)
            if (wanted_f.size() < 3 && std::find(wanted_f.begin(), wanted_f.end(), f) == wanted_f.end()) wanted_f.push_back(f);
        std::sort(wanted_f.begin(), wanted_f.end());

        // Columns: the instants asked for, else the CG frames of the shortest run (so that every
        // row reaches them); the other rows match or coarse grain them.
        std::vector<double> times = options.times;
        if (times.empty()) {
            double shortest = INFINITY;
            for (double f : wanted_f) {
                try {
                    const CgFile file = frames_at(sources.at(by_f.at(f)), {}, options.half_width);
                    if (!file.frames.empty() && file.frames.back().time < shortest) {
                        shortest = file.frames.back().time;
                        times.clear();
                        for (const CgFrame& fr : file.frames) times.push_back(fr.time);
                    }
                } catch (const std::exception&) {
                }
            }
        }
        std::vector<Row> rows;
        for (double f : wanted_f) {
            const RunData* run = by_f.at(f);
            try {
                CgFile file = frames_at(sources.at(run), times, options.half_width);
                if (file.frames.empty()) throw std::runtime_error("no frame at the instants asked for");
                const CgFrame& centre = file.frames[file.frames.size() / 2];
                result.mass_flow.push_back({run->point, mass_flow_index(file, centre)});
                const TopSurface top = top_surface(file, centre);
                if (top.found) result.surfaces.push_back({run->point, top.depression / grid_radius(file)});
                rows.push_back({f, std::move(file)});
            } catch (const std::exception& e) {
                problems.push_back(run->task_id + ": " + e.what());
            }
        }
        if (rows.empty() || drawn >= options.max_groups) continue;
        ++drawn;
        const CgFile& grid = rows.front().file;
        const double R = grid_radius(grid);
        // Crop at the top of the column: the highest node with phi > 0.05 in any frame shown.
        double z_top = grid.z.front();
        std::vector<const CgFrame*> all_frames;
        for (const Row& row : rows)
            for (const CgFrame& fr : row.file.frames) {
                all_frames.push_back(&fr);
                for (std::size_t n = 0; n < fr.phi.size(); ++n)
                    if (fr.phi[n] > 0.05) z_top = std::max(z_top, row.file.z[n / row.file.r.size()]);
            }
        z_top = std::min(grid.z.back(), z_top + 0.01);

        const int nrows = static_cast<int>(rows.size()), ncols = static_cast<int>(times.size());
        // Room: y tick values and label left, the row's f right, the instants above, the x tick
        // values, label and the horizontal colour bar with its label below.
        const PanelMargins margins{1.75, 0.85, 2.85, 0.6, 0.2, 0.2};
        const double width = ncols > 3 ? kDoubleColumnCm : kSingleColumnCm;
        const double panel_w = (width - margins.left_cm - margins.right_cm - (ncols - 1) * margins.x_spacing_cm) / ncols;
        const double panel_h = panel_w * z_top / (2 * R);
        const double height = std::min(24.0, grid_height(nrows, panel_h, margins));
        const PanelGrid layout{nrows, ncols, width, height, margins};
        const double x_step = radius_step(1e3 * R), y_step = nice_step(1e3 * z_top, 3);

        // The panel that carries the figure's one colour bar: the last one with a frame (gnuplot
        // draws a colour box only with a plot that uses the palette).
        int carrier = -1;
        for (int row = 0; row < nrows; ++row)
            for (int col = 0; col < ncols; ++col)
                if (std::any_of(rows[row].file.frames.begin(), rows[row].file.frames.end(),
                                [&](const CgFrame& fr) { return same_value(fr.time, times[col]); }))
                    carrier = row * ncols + col;
        bool some_missing = false;
        for (int row = 0; row < nrows; ++row) some_missing = some_missing || static_cast<int>(rows[row].file.frames.size()) < ncols;
        // Mirrored r: the tick values are distances from the axis on both sides, as the paper draws them.
        // Explicit tic labels ignore `set format`: the rows above the bottom one get empty ones.
        const auto x_tics = [&](bool labelled) {
            const std::string a = labelled ? number_text(x_step) : "", zero = labelled ? "0" : "";
            return "set xtics (\"" + a + "\" " + number_text(-x_step) + ", \"" + zero + "\" 0, \"" + a + "\" " + number_text(x_step) + ")\n";
        };

        for (const MapQuantity& q : kMaps) {
            const std::string quantity = q.key;
            // A sphere has no axis: its orientation maps would show the noise of random axes.
            if (shape.is_sphere && (quantity == "o_zz" || quantity == "s")) continue;
            DataBlocks data;
            const double lo = quantity == "s" ? 1.0 / 3.0 : 0.0;
            const double hi = quantity == "o_zz" || quantity == "s" ? 1.0 : colour_top(all_frames, quantity);
            std::string body = layout.layout();
            for (int row = 0; row < nrows; ++row) {
                const auto& [f, file] = rows[row];
                for (int col = 0; col < ncols; ++col) {
                    body += panel_reset();
                    body += "set size ratio -1\nset xrange [" + number_text(-1e3 * R) + ":" + number_text(1e3 * R) + "]\n";
                    body += "set yrange [0:" + number_text(1e3 * z_top) + "]\nset cbrange [" + number_text(lo) + ":" + number_text(hi) + "]\n";
                    body += "set tics font \",6\" front\n" + x_tics(row == nrows - 1) + "set ytics 0, " + number_text(y_step) + ", " +
                            // no value at the very top: it would touch the 0 of the panel above
                            number_text(1e3 * z_top - 0.3 * y_step) + "\n";
                    body += row == nrows - 1 ? layout.xlabel("{/:Italic r} (mm)") : "set format x ''\n";
                    body += col == 0 ? layout.ylabel("{/:Italic z} (mm)") : "set format y ''\n";
                    if (row == 0)
                        body += "set label 5 " + gnuplot_quote("{/:Italic t} = " + number_text(times[col]) + " s") +
                                " at graph 0.5, graph 1 center offset 0, 0.7 font \",7\"\n";
                    if (col == ncols - 1)
                        body += "set label 6 " + gnuplot_quote(number_text(f) + " Hz") +
                                " at graph 1, graph 0.5 center rotate by -90 offset 2.0, 0 font \",7\"\n";
                    if (row * ncols + col == carrier) {
                        // One horizontal colour bar under the whole grid.
                        const double x0 = margins.left_cm / width, w = 1 - (margins.left_cm + margins.right_cm) / width;
                        body += "set colorbox horizontal user origin screen " + number_text(x0 + 0.15 * w) + ", screen " +
                                number_text(1.25 / height) + " size screen " + number_text(0.7 * w) + ", screen " +
                                number_text(0.22 / height) + "\nset cblabel " + gnuplot_quote(q.label) +
                                " font \",7\" offset 0, 0.4\nset cbtics font \",6\" scale 0.5\n";
                        body += "set cbtics " + number_text(nice_step(hi - lo, 4)) + "\n";
                    } else {
                        body += "unset colorbox\n";
                    }
                    const auto at = std::find_if(file.frames.begin(), file.frames.end(),
                                                 [&](const CgFrame& fr) { return same_value(fr.time, times[col]); });
                    if (at == file.frames.end()) {
                        body += "set label 2 'no data' at graph 0.5, graph 0.5 center font \",6\"\nplot NaN notitle\n";
                        continue;
                    }
                    const CgFrame& frame = *at;
                    const int block = data.begin(shape.label + ", D = " + number_text(D) + " mm, f = " + number_text(f) +
                                                 " Hz, t = " + number_text(frame.time) + " s (" + frame.source +
                                                 "): r (mm), z (mm), " + quantity);
                    const std::size_t nr = file.r.size();
                    for (std::size_t iz = 0; iz < file.z.size() && file.z[iz] <= z_top; ++iz) {
                        // Mirrored: -r ... r, each row one scan line of the image.
                        for (std::size_t k = nr; k-- > 0;) data.row({-1e3 * file.r[k], 1e3 * file.z[iz], map_value(frame, quantity, iz * nr + k)});
                        for (std::size_t k = 0; k < nr; ++k) data.row({1e3 * file.r[k], 1e3 * file.z[iz], map_value(frame, quantity, iz * nr + k)});
                        data.blank_line();
                    }
                    std::string plot = "plot data index " + std::to_string(block) + " using 1:2:3 with image notitle";
                    if (quantity == "speed") {
                        const int lines = add_streamlines(data, file, frame);
                        if (lines >= 0)
                            plot += ", data index " + std::to_string(lines) + " using 1:2 with lines lc rgb '#ffffff' lw 0.6 notitle";
                    }
                    body += plot + "\n";
                }
            }
            body += "unset multiplot\n";
            const std::string name = std::string(q.figure) + "_s" + std::to_string(key.first) + "_D" + number_slug(D);
            std::string caption =
                "Azimuthally averaged coarse-grained field in the (r, z) plane, mirrored about the axis, true aspect "
                "ratio; rows: rotation frequency of the bottom, columns: time since the discharge started, each the "
                "average over ±" + number_text(options.half_width) + " s around it (lowest seed). Tick values of r are "
                "distances from the axis on either side. One colour scale for all panels, " + number_text(lo) + " to " +
                number_text(hi) + (quantity == "s" ? " (1/3: isotropic)" : "") + ".";
            if (some_missing)
                caption += " 'no data': that run has no frame centred on this instant (it ended before, or its CG "
                           "frames lie at other instants of its own discharge).";
            if (quantity == "speed")
                caption += " White: streamlines of (v_r, v_z), RK4 on the grid from seeds at 3/4 of the column's height. "
                           "Colour scale capped at the 98th percentile of the material's speed (the jet below the "
                           "orifice is faster).";
            plan.add({name, std::string(q.title) + ": " + shape.label + ", D = " + number_text(D) + " mm", caption, width,
                      height, data.str(), body});
        }
    }
    if (drawn == 0)
        for (const MapQuantity& q : kMaps)
            plan.skip(q.figure, q.title, "the CG files could not be read: " + (problems.empty() ? std::string("?") : problems.front()));
    return result;
}

}  // namespace silo::reports
