#include "reports/field_figures.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <stdexcept>

#include "reports/field_map_grid.hpp"

namespace silo::reports {

namespace fs = std::filesystem;

namespace {

constexpr MapQuantity kMaps[] = {
    {"phi", "fig06_phi", "Packing fraction phi(r, z)", "packing fraction φ"},
    {"speed", "fig07_speed", "In-plane speed with streamlines", "in-plane speed |{/:Italic v}| (m s^{-1})"},
    {"o_zz", "figS_ozz", "Orientation O_zz(r, z)", "vertical orientation {/:Italic O}_{zz}"},
    {"s", "figS_nematic", "Nematic order S(r, z)", "nematic order {/:Italic S}"},
};

// "Packing fraction phi(r, z) (paper Fig. S2a)", or "(as paper Fig. 6)" for a (shape, D) the
// paper does not map.
std::string map_title(const MapQuantity& q, const ShapeInfo& shape, double D) {
    const std::string own = paper_map_figure(shape, D, q.key);
    return std::string(q.title) + (own.empty() ? " (as paper " + paper_map_kind(q.key) + ")" : " (paper " + own + ")");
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

using SourcesByRun = std::map<const RunData*, FrameSources>;

// How many of `times` a file has a frame centred on.
std::size_t frames_matched(const CgFile& file, const std::vector<double>& times) {
    std::size_t n = 0;
    for (double t : times)
        n += std::any_of(file.frames.begin(), file.frames.end(),
                         [&](const CgFrame& fr) { return same_value(fr.time, t); });
    return n;
}

// Columns: the instants asked for, else the CG frames of one row's run: the set that the most
// panels of the grid have a frame for (runs made with snapshots have frames at instants of their
// own discharge, in-run maps at the campaign's common instants, and a grid of one set cannot show
// both), the shortest run among equals (so that every row reaches them); the other rows match or
// coarse grain them.
std::vector<double> column_times(const std::map<double, const RunData*>& by_f, const std::vector<double>& wanted_f,
                                 const SourcesByRun& sources, const FieldMapOptions& options) {
    if (!options.times.empty()) return options.times;
    std::vector<CgFile> files;
    for (double f : wanted_f) {
        try {
            files.push_back(frames_at(sources.at(by_f.at(f)), {}, options.half_width));
        } catch (const std::exception&) {}
    }
    std::vector<double> best;
    std::size_t best_matched = 0;
    double best_last = INFINITY;
    for (const CgFile& candidate : files) {
        if (candidate.frames.empty()) continue;
        std::vector<double> times;
        for (const CgFrame& fr : candidate.frames) times.push_back(fr.time);
        std::size_t matched = 0;
        for (const CgFile& file : files) matched += frames_matched(file, times);
        const double last = times.back();
        if (matched > best_matched || (matched == best_matched && last < best_last)) {
            best = std::move(times);
            best_matched = matched;
            best_last = last;
        }
    }
    return best;
}

// Each row's frames at the instants, with the claims' measurements on its middle frame; a run
// whose frames cannot be read, or that has none at the instants, is left out and named in
// `problems` and, by its frequency, in `left_out` (for the caption).
std::vector<MapRow> rows_at(const std::map<double, const RunData*>& by_f, const std::vector<double>& wanted_f,
                            const std::vector<double>& times, const SourcesByRun& sources, double half_width,
                            FieldFigureResult& result, std::vector<std::string>& problems,
                            std::vector<std::string>& left_out) {
    std::vector<MapRow> rows;
    for (double f : wanted_f) {
        const RunData* run = by_f.at(f);
        try {
            CgFile file = frames_at(sources.at(run), times, half_width);
            if (file.frames.empty()) throw std::runtime_error("no coarse-grained frame centred on these instants");
            const CgFrame& centre = file.frames[file.frames.size() / 2];
            result.mass_flow.push_back({run->point, mass_flow_index(file, centre)});
            const TopSurface top = top_surface(file, centre);
            if (top.found) result.surfaces.push_back({run->point, top.depression / grid_radius(file)});
            MapRow row{f, std::move(file), {}};
            for (double t : times) {
                const auto at = std::find_if(row.file.frames.begin(), row.file.frames.end(),
                                             [&](const CgFrame& frame) { return same_value(frame.time, t); });
                row.cells.push_back(at == row.file.frames.end()
                                        ? std::nullopt
                                        : std::optional<std::size_t>(at - row.file.frames.begin()));
            }
            rows.push_back(std::move(row));
        } catch (const std::exception& e) {
            problems.push_back(run->task_id + ": " + e.what());
            left_out.push_back("f = " + number_text(f) + " Hz (" + e.what() + ")");
        }
    }
    return rows;
}

// The group's figures, one per quantity (a sphere has no axis: its orientation maps would show
// the noise of random axes).
void add_group_maps(FigurePlan& plan, const ShapeInfo& shape, std::size_t shape_index, double D, const MapGrid& grid,
                    const std::vector<std::string>& left_out, const FieldMapOptions& options) {
    for (const MapQuantity& q : kMaps) {
        const std::string quantity = q.key;
        if (shape.is_sphere && (quantity == "o_zz" || quantity == "s")) continue;
        const MapGridDrawing drawing = draw_map_grid(grid, quantity, q.label);
        const std::string name = std::string(q.figure) + "_s" + std::to_string(shape_index) + "_D" + number_slug(D);
        std::string caption =
            "Azimuthally averaged coarse-grained field in the (r, z) plane, mirrored about the axis, true aspect "
            "ratio; rows: rotation frequency of the bottom, columns: time since the discharge started, each the "
            "average over ±" +
            number_text(options.half_width) +
            " s around it (lowest seed). Tick values of r are "
            "distances from the axis on either side. One colour scale for all panels, " +
            number_text(drawing.lo) + " to " + number_text(drawing.hi) + (quantity == "s" ? " (1/3: isotropic)" : "") +
            ".";
        if (drawing.some_missing)
            caption +=
                " 'no data': that run has no frame centred on this instant (it ended before, or its CG "
                "frames lie at other instants of its own discharge).";
        for (std::size_t i = 0; i < left_out.size(); ++i)
            caption += (i == 0 ? " Runs not shown: " : "; ") + left_out[i] + (i + 1 == left_out.size() ? "." : "");
        if (quantity == "speed")
            caption +=
                " White: streamlines of (v_r, v_z), RK4 on the grid from seeds at 3/4 of the column's height. "
                "Colour scale capped at the 98th percentile of the material's speed (the jet below the "
                "orifice is faster).";
        plan.add({name, map_title(q, shape, D) + ": " + shape.label + ", D = " + number_text(D) + " mm", caption,
                  drawing.width_cm, drawing.height_cm, drawing.data, drawing.body});
    }
}

}  // namespace

const db::Artifact* run_file_artifact(const RunData& run) {
    for (const char* kind : kRunFileArtifacts)
        if (const db::Artifact* a = run.artifact(kind)) return a;
    return nullptr;
}

FieldFigureResult add_field_maps(const CampaignSummary& summary, FigurePlan& plan, const FieldMapOptions& options) {
    FieldFigureResult result;
    SourcesByRun sources;
    const MapRunGroups groups = lowest_seed_runs(summary.data, [&](const RunData& run) {
        FrameSources src = sources_of(run, summary.data.directory);
        if (!src.cg_file && !(src.run_file && !options.times.empty())) return false;
        sources[&run] = src;
        return true;
    });
    if (groups.empty()) {
        for (const MapQuantity& q : kMaps)
            plan.skip(q.figure, q.title,
                      "no finished run has a coarse-grained field file (artifact kind 'cg_fields', or cg_fields.h5 "
                      "beside its run.h5: `silo cg RUN_DIR` writes one), nor a run file to coarse grain at --times");
        return result;
    }
    std::vector<std::string> problems;
    int drawn = 0;
    for (const MapGroupKey& key : drawing_order(groups, summary.data.shapes)) {
        const std::map<double, const RunData*>& by_f = groups.at(key);
        const std::vector<double> wanted_f = row_frequencies(by_f);
        const std::vector<double> times = column_times(by_f, wanted_f, sources, options);
        MapGrid grid;
        std::vector<std::string> left_out;
        grid.rows = rows_at(by_f, wanted_f, times, sources, options.half_width, result, problems, left_out);
        if (grid.rows.empty() || drawn >= options.max_groups) continue;
        ++drawn;
        for (double t : times) grid.column_titles.push_back("{/:Italic t} = " + number_text(t) + " s");
        const ShapeInfo& shape = summary.data.shapes.at(key.first);
        grid.block_title = shape.label + ", D = " + number_text(key.second) + " mm";
        add_group_maps(plan, shape, key.first, key.second, grid, left_out, options);
    }
    if (drawn == 0)
        for (const MapQuantity& q : kMaps)
            plan.skip(q.figure, q.title, "the CG files could not be read: " + (problems.empty() ? std::string("?") : problems.front()));
    return result;
}

}  // namespace silo::reports
