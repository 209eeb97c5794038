#include "reports/field_bin_figures.hpp"

#include <algorithm>
#include <climits>
#include <cmath>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "analysis/field_bins.hpp"
#include "reports/field_map_grid.hpp"

namespace silo::reports {

namespace fs = std::filesystem;

namespace {

constexpr MapQuantity kBinMaps[] = {
    {"phi", "figT_phi", "Packing fraction phi(r, z) at common instants, from field bins", "packing fraction φ"},
    {"speed", "figT_speed", "In-plane speed at common instants, from field bins",
     "in-plane speed |{/:Italic v}| (m s^{-1})"},
    {"o_zz", "figT_ozz", "Orientation O_zz(r, z) at common instants, from field bins",
     "vertical orientation {/:Italic O}_{zz}"},
    {"s", "figT_nematic", "Nematic order S(r, z) at common instants, from field bins", "nematic order {/:Italic S}"},
};

// The run's file of this artifact kind, else the file of that name in its run directory.
std::optional<fs::path> run_output(const RunData& run, const fs::path& campaign_dir, const char* kind,
                                   const char* name) {
    if (const db::Artifact* a = run.artifact(kind); a && fs::is_regular_file(campaign_dir / a->path))
        return campaign_dir / a->path;
    if (run.run_dir && fs::is_regular_file(campaign_dir / *run.run_dir / name))
        return campaign_dir / *run.run_dir / name;
    return std::nullopt;
}

std::string hz_text(double f) { return "f = " + number_text(f) + " Hz"; }

struct BinRow {
    double rotation_hz;
    const RunData* run;
    analysis::FieldBins bins;
};

// The rows' bins, lowest f first. A row that cannot be read, or whose bins have another width or
// grid than the first row's (their windows would not be the same), is left out with a note.
std::vector<BinRow> read_rows(const std::map<double, const RunData*>& by_f, const std::vector<double>& wanted_f,
                              const fs::path& campaign_dir, std::vector<std::string>& notes) {
    std::vector<BinRow> rows;
    for (double f : wanted_f) {
        const RunData* run = by_f.at(f);
        try {
            BinRow row{f, run,
                       analysis::FieldBins::read(
                           *run_output(*run, campaign_dir, kFieldBinsArtifact, analysis::kFieldBinsFile))};
            if (row.bins.empty()) throw std::runtime_error("no bin holds an instant");
            if (!rows.empty() && std::abs(row.bins.width() - rows.front().bins.width()) > analysis::kBinEdgeSlack)
                throw std::runtime_error("bins of " + number_text(row.bins.width()) + " s, not the " +
                                         number_text(rows.front().bins.width()) + " s of the first row");
            if (!rows.empty() && !(row.bins.options().grid == rows.front().bins.options().grid))
                throw std::runtime_error("bins on another grid than the first row's");
            rows.push_back(std::move(row));
        } catch (const std::exception& e) {
            notes.push_back(hz_text(f) + " left out (" + run->task_id + ": " + e.what() + ")");
        }
    }
    return rows;
}

// A run's last bin may hold only the instants before the run ended: it counts as whole when it
// holds as many as the bin before it.
bool whole_bin(const analysis::FieldBins& bins, int k) {
    const auto& all = bins.bins();
    const auto at = all.find(k);
    if (at == all.end()) return false;
    if (std::next(at) != all.end() || at == all.begin()) return true;
    return at->second.count() >= std::prev(at)->second.count();
}

// The row's map over [t - half_width, t + half_width): its bins there, when both bounds are bin edges and the row
// holds every bin between them whole; none otherwise (the run did not reach the instant, or
// the window would cut a bin).
std::optional<CgFrame> frame_at_instant(const analysis::FieldBins& bins, double t, double half_width) {
    const double w = bins.width(), a = (t - half_width) / w, b = (t + half_width) / w;
    const long first = std::lround(a), end = std::lround(b);
    if (std::abs(a - first) * w > analysis::kBinEdgeSlack || std::abs(b - end) * w > analysis::kBinEdgeSlack ||
        end <= first)
        return std::nullopt;
    for (long k = first; k < end; ++k)
        if (!whole_bin(bins, static_cast<int>(k))) return std::nullopt;
    const std::optional<analysis::CgAverager> sum = bins.window(t - half_width, t + half_width);
    if (!sum) return std::nullopt;
    return frame_of(sum->result(), t, "field bins");
}

int bins_per_window(double width, double half_width) {
    return std::max(1, static_cast<int>(std::lround(2 * half_width / width)));
}

// Three instants evenly spread over the windows of n bins that every row holds whole (rounded
// to whole bins); none when the rows share no such window.
std::vector<double> common_instants(const std::vector<BinRow>& rows, int n) {
    const double w = rows.front().bins.width();
    int first = INT_MIN, last_start = INT_MAX;
    for (const BinRow& row : rows) {
        const auto& bins = row.bins.bins();
        first = std::max(first, bins.begin()->first);
        const int last = whole_bin(row.bins, bins.rbegin()->first) ? bins.rbegin()->first : bins.rbegin()->first - 1;
        last_start = std::min(last_start, last - n + 1);
    }
    std::vector<double> times;
    for (int j = 0; j < 3 && last_start >= first; ++j) {
        const double t = (first + std::lround(0.5 * j * (last_start - first))) * w + 0.5 * n * w;
        if (times.empty() || !same_value(times.back(), t)) times.push_back(t);
    }
    return times;
}

// The map of the run's stationary window (cg_window.h5), on the rows' grid, if it has one.
std::optional<CgFrame> stationary_window(const RunData& run, const fs::path& campaign_dir, const CgFile& grid,
                                         std::vector<std::string>& notes) {
    const auto path = run_output(run, campaign_dir, kWindowMapArtifact, "cg_window.h5");
    if (!path) return std::nullopt;
    try {
        CgFile file = read_cg_file(*path, {0});
        if (file.frames.empty() || file.r.size() != grid.r.size() || file.z.size() != grid.z.size())
            throw std::runtime_error("not one frame on the bins' grid");
        file.frames.front().source = "stationary window";
        return std::move(file.frames.front());
    } catch (const std::exception& e) {
        notes.push_back(hz_text(run.point.rotation_hz) + ": stationary window not drawn (" + e.what() + ")");
        return std::nullopt;
    }
}

CgFile grid_file(const analysis::CgGrid& grid) {
    CgFile file;
    for (int ir = 0; ir < grid.nr; ++ir) file.r.push_back(grid.r(ir));
    for (int iz = 0; iz < grid.nz; ++iz) file.z.push_back(grid.z(iz));
    return file;
}

// "f = 0 Hz: 1.2-4.85 s", the instants the run's stationary-window map holds (results.json
// fields.window), or just the frequency where the run recorded none.
std::string window_text(const RunData& run) {
    std::string text = hz_text(run.point.rotation_hz);
    const nlohmann::json& j = run.result.json;
    if (j.contains("fields") && j["fields"].contains("window") && j["fields"]["window"].value("written", false)) {
        const nlohmann::json& w = j["fields"]["window"];
        text += ": " + number_text(w.value("t_begin", 0.0)) + "-" + number_text(w.value("t_end", 0.0)) + " s";
    }
    return text;
}

// Adds the frame to the row's file and the cell that shows it (or an empty cell).
void add_cell(MapRow& row, std::optional<CgFrame> frame) {
    if (!frame) {
        row.cells.emplace_back();
        return;
    }
    row.file.frames.push_back(std::move(*frame));
    row.cells.emplace_back(row.file.frames.size() - 1);
}

// The rows' maps at the instants, then, where some run has one, its stationary window's map.
MapGrid bin_map_grid(const std::vector<BinRow>& rows, const std::vector<double>& times, double half_width,
                     const fs::path& campaign_dir, std::vector<std::string>& notes, std::vector<std::string>& windows) {
    std::vector<std::optional<CgFrame>> window_maps;
    for (const BinRow& row : rows)
        window_maps.push_back(stationary_window(*row.run, campaign_dir, grid_file(row.bins.options().grid), notes));
    const bool window_column =
        std::any_of(window_maps.begin(), window_maps.end(), [](const auto& m) { return m.has_value(); });
    MapGrid grid;
    for (double t : times) grid.column_titles.push_back("{/:Italic t} = " + number_text(t) + " s");
    if (window_column) grid.column_titles.push_back("stationary");  // the caption says which window
    for (std::size_t i = 0; i < rows.size(); ++i) {
        MapRow row{rows[i].rotation_hz, grid_file(rows[i].bins.options().grid), {}};
        for (double t : times) add_cell(row, frame_at_instant(rows[i].bins, t, half_width));
        if (window_maps[i]) windows.push_back(window_text(*rows[i].run));
        if (window_column) add_cell(row, std::move(window_maps[i]));
        grid.rows.push_back(std::move(row));
    }
    return grid;
}

std::string bin_caption(double width, double half_width, const std::vector<std::string>& windows,
                        const std::vector<std::string>& notes, const MapGridDrawing& drawing, const std::string& key) {
    std::string caption =
        "Azimuthally averaged coarse-grained field in the (r, z) plane, mirrored about the axis, true aspect ratio, "
        "formed after the run from its field bins (" +
        number_text(width) +
        " s wide); rows: rotation frequency of the "
        "bottom, columns: the same instants for every row, each the average of the analysis instants in [t - " +
        number_text(half_width) + " s, t + " + number_text(half_width) + " s) (lowest seed).";
    if (!windows.empty()) {
        caption += " Column 'stationary': each run's stationary-window map, the bins inside its flow-rate window (";
        for (std::size_t i = 0; i < windows.size(); ++i) caption += (i ? "; " : "") + windows[i];
        caption += ").";
    }
    caption += " Tick values of r are distances from the axis on either side. One colour scale for all panels, " +
               number_text(drawing.lo) + " to " + number_text(drawing.hi) + (key == "s" ? " (1/3: isotropic)" : "") +
               ".";
    if (drawing.some_missing) caption += " 'no data': that run's bins do not hold that window whole (it ended before).";
    if (key == "speed")
        caption +=
            " White: streamlines of (v_r, v_z), RK4 on the grid from seeds at 3/4 of the column's height. "
            "Colour scale capped at the 98th percentile of the material's speed.";
    for (const std::string& note : notes) caption += " " + note + ".";
    return caption;
}

// Rows of the group's frequencies that have no field bins, as notes for the captions.
std::vector<std::string> rows_without_bins(const std::map<double, const RunData*>& all,
                                           const std::map<double, const RunData*>& with_bins) {
    std::vector<std::string> notes;
    for (double f : row_frequencies(all))
        if (!with_bins.count(f))
            notes.push_back(hz_text(f) + " left out (no field bins: analysis.fields.bin_width = 0)");
    return notes;
}

}  // namespace

void add_field_bin_maps(const CampaignSummary& summary, FigurePlan& plan, const FieldMapOptions& options) {
    const fs::path& dir = summary.data.directory;
    const MapRunGroups all = lowest_seed_runs(summary.data, [](const RunData&) { return true; });
    const MapRunGroups with_bins = lowest_seed_runs(summary.data, [&](const RunData& run) {
        return run_output(run, dir, kFieldBinsArtifact, analysis::kFieldBinsFile).has_value();
    });
    std::vector<std::string> problems;
    int drawn = 0;
    for (const MapGroupKey& key : drawing_order(with_bins, summary.data.shapes)) {
        if (drawn >= options.max_groups) break;
        const std::map<double, const RunData*>& by_f = with_bins.at(key);
        const ShapeInfo& shape = summary.data.shapes.at(key.first);
        const std::string group = shape.label + ", D = " + number_text(key.second) + " mm";
        std::vector<std::string> notes = rows_without_bins(all.at(key), by_f);
        const std::vector<BinRow> rows = read_rows(by_f, row_frequencies(by_f), dir, notes);
        if (rows.empty()) {
            problems.push_back(group + ": " + notes.back());
            continue;
        }
        const double w = rows.front().bins.width();
        const int n = bins_per_window(w, options.half_width);
        const double half_width = options.times.empty() ? 0.5 * n * w : options.half_width;
        const std::vector<double> times = options.times.empty() ? common_instants(rows, n) : options.times;
        if (times.empty()) {
            problems.push_back(group + ": the rows share no window of " + std::to_string(n) + " whole bins");
            continue;
        }
        std::vector<std::string> windows;
        MapGrid grid = bin_map_grid(rows, times, half_width, dir, notes, windows);
        grid.block_title = group;
        ++drawn;
        for (const MapQuantity& q : kBinMaps) {
            // A sphere has no axis: its orientation maps would show the noise of random axes.
            if (shape.is_sphere && (std::string(q.key) == "o_zz" || std::string(q.key) == "s")) continue;
            const MapGridDrawing drawing = draw_map_grid(grid, q.key, q.label);
            plan.add({std::string(q.figure) + "_s" + std::to_string(key.first) + "_D" + number_slug(key.second),
                      std::string(q.title) + ": " + group, bin_caption(w, half_width, windows, notes, drawing, q.key),
                      drawing.width_cm, drawing.height_cm, drawing.data, drawing.body});
        }
    }
    if (drawn == 0 && !problems.empty())
        for (const MapQuantity& q : kBinMaps)
            plan.skip(q.figure, q.title, "the field bins give no map: " + problems.front());
}

}  // namespace silo::reports
