// The picture of the silo (paper Fig. 1) from one run file.
#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>

#include "engine/io/run_file.hpp"
#include "reports/field_figures.hpp"
#include "reports/text_escape.hpp"

namespace silo::reports {

namespace fs = std::filesystem;

namespace {

// What the picture says about its run: from the campaign's point, or from the run file's config.
struct PictureRun {
    fs::path path;
    std::string shape;  // in the paper's notation
    double orifice_mm = 0.0, rotation_hz = 0.0;
    std::string origin;  // for the caption
};

// The snapshot to draw: nearest to `wanted` where the run reaches it, else the last one that
// still holds half the particles of the first (particle counts only fall: a binary search).
std::int64_t chosen_snapshot(const RunFileReader& reader, const std::vector<double>& times, const std::vector<double>& wanted) {
    const std::int64_t count = static_cast<std::int64_t>(times.size());
    if (!wanted.empty() && times.back() >= wanted.front()) {
        std::int64_t best = 0;
        for (std::int64_t i = 1; i < count; ++i)
            if (std::abs(times[i] - wanted.front()) < std::abs(times[best] - wanted.front())) best = i;
        return best;
    }
    const std::size_t full = reader.snapshot(0).id.size();
    std::int64_t lo = 0, hi = count - 1;
    while (lo < hi) {
        const std::int64_t mid = (lo + hi + 1) / 2;
        if (reader.snapshot(mid).id.size() * 2 >= full) lo = mid;
        else hi = mid - 1;
    }
    return lo;
}

}  // namespace

void add_silo_picture(const CampaignSummary& summary, FigurePlan& plan, const std::optional<fs::path>& given,
                      const std::vector<double>& wanted_times) {
    const std::string name = "fig01_silo", title = "The silo with its particles (paper Fig. 1)";
    PictureRun run;
    if (given) {
        run.path = *given;
        run.origin = "the run file given to the report (--picture), not one of the campaign's runs";
    } else {
        // The run closest to the paper's picture: L/d = 3.3, rotating.
        const RunData* chosen = nullptr;
        const auto score = [](const RunData& run) {
            return std::abs(run.point.aspect_ratio - 3.3) + (run.point.rotation_hz > 0 ? 0.0 : 0.5);
        };
        for (const RunData& r : summary.data.runs)
            if (run_file_artifact(r) && (!chosen || score(r) < score(*chosen))) chosen = &r;
        if (!chosen) return plan.skip(name, title, "no finished run has a run file (artifact kind 'run_file' or 'run_h5')");
        run.path = summary.data.directory / run_file_artifact(*chosen)->path;
        run.shape = shape_notation(summary, chosen->point.shape);
        run.orifice_mm = chosen->point.orifice_mm, run.rotation_hz = chosen->point.rotation_hz;
        run.origin = "the campaign's run " + chosen->task_id;
    }
    try {
        RunFileReader reader(run.path.string());
        const std::vector<double> times = reader.snapshot_times();
        if (times.empty()) return plan.skip(name, title, "the run file " + run.path.string() + " holds no snapshot");
        const ParticleAttributes particle = reader.particle();
        const nlohmann::json config = nlohmann::json::parse(reader.config_json(), nullptr, false);
        double R = 0.095, orifice = 1e-3 * run.orifice_mm;
        if (config.is_object() && config.contains("silo") && config["silo"].is_object()) {
            R = 0.5 * config["silo"].value("diameter", 0.19);
            orifice = config["silo"].value("orifice_diameter", orifice);
            run.rotation_hz = config["silo"].value("rotation_hz", run.rotation_hz);
        }
        if (run.shape.empty()) {
            const double ratio = particle.radius > 0 ? (particle.half_axis + particle.radius) / particle.radius : 1.0;
            run.shape = particle.half_axis > 0 ? "L/d = " + number_text(std::round(10 * ratio) / 10) : "spheres";
        }
        const Snapshot snap = reader.snapshot(chosen_snapshot(reader, times, wanted_times));
        const double r = particle.radius, half = particle.half_axis;
        // A cut through the axis, one particle length thick.
        const double slab = std::max(2 * (half + r), 2 * r);
        // Colour: the speed where the grains flow; in a silo still at rest (a snapshot right
        // after the orifice opened) the tilt of the axes, |u_z| (0 horizontal, 1 vertical).
        std::vector<double> speeds;
        for (const Vec3& v : snap.velocity) speeds.push_back(std::sqrt(v.x * v.x + v.y * v.y + v.z * v.z));
        std::vector<double> sorted = speeds;
        std::sort(sorted.begin(), sorted.end());
        const double v98 = sorted.empty() ? 0.0 : sorted[static_cast<std::size_t>(0.98 * (sorted.size() - 1))];
        const bool by_speed = v98 > 0.05 || half == 0;
        DataBlocks data;
        const int block = data.begin("cut |y| < " + number_text(1e3 * slab / 2) + " mm: x (mm), z (mm), " +
                                     (by_speed ? "speed (m/s)" : "|u_z|") + "; each grain its silhouette in the x-z plane (a "
                                     "stadium), first 15 % wider with colour -1000 (its outline)");
        double z_top = 0;
        int grains = 0;
        constexpr int kArc = 6;  // polygon segments per end cap
        for (std::size_t i = 0; i < snap.id.size(); ++i) {
            const Vec3& c = snap.position[i];
            if (std::abs(c.y) > slab / 2 || c.z < -0.05) continue;
            ++grains;
            const Vec3& a = snap.axis[i];
            const double colour = by_speed ? speeds[i] : std::abs(a.z);
            // The projection of a spherocylinder on the x-z plane is exactly a stadium: the
            // projected axis segment widened by the radius. The wider one first: the outline.
            const double px = half * a.x, pz = half * a.z, length = std::hypot(px, pz);
            const double angle = length > 0 ? std::atan2(pz, px) : 0.0;
            for (double radius : {1.15 * r, r}) {
                for (int end = 0; end < 2; ++end) {
                    const double sign = end == 0 ? 1.0 : -1.0, ex = c.x + sign * px, ez = c.z + sign * pz;
                    for (int k = 0; k <= kArc; ++k) {
                        const double phi = angle + (end == 0 ? -0.5 : 0.5) * M_PI + M_PI * k / kArc;
                        data.row({1e3 * (ex + radius * std::cos(phi)), 1e3 * (ez + radius * std::sin(phi)), radius > r ? -1e3 : colour});
                    }
                }
                const double phi0 = angle - 0.5 * M_PI;  // close the polygon
                data.row({1e3 * (c.x + px + radius * std::cos(phi0)), 1e3 * (c.z + pz + radius * std::sin(phi0)), radius > r ? -1e3 : colour});
                data.blank_line();
            }
            z_top = std::max(z_top, c.z + length + r);
        }
        z_top = std::max(z_top, R) + 0.015;
        const std::string Rm = number_text(1e3 * R), Dh = number_text(0.5e3 * orifice), top = number_text(1e3 * z_top);
        // The plot area's size in cm: the width fixed, the height from the true aspect ratio.
        const double width = kSingleColumnCm, left_cm = 1.4, right_cm = 2.2, bottom_cm = 1.2, top_cm = 0.5;
        const double x_span = 2e3 * R + 12, y_span = 1e3 * z_top + 46;
        const double plot_h = (width - left_cm - right_cm) * y_span / x_span, height = std::min(18.0, plot_h + bottom_cm + top_cm);
        std::string body = panel_reset();  // the palette is the style file's
        char margins[240];
        std::snprintf(margins, sizeof margins,
                      "set lmargin at screen %.4f\nset rmargin at screen %.4f\nset bmargin at screen %.4f\nset tmargin at screen %.4f\n",
                      left_cm / width, 1 - right_cm / width, bottom_cm / height, 1 - top_cm / height);
        body += std::string("set size ratio -1\n") + margins;
        body += "set xrange [" + number_text(-1e3 * R - 6) + ":" + number_text(1e3 * R + 6) + "]\n";
        body += "set yrange [-46:" + top + "]\n";
        body += "set cbrange [0:" + number_text(by_speed ? (v98 > 0 ? v98 : 1.0) : 1.0) + "]\n";
        body += "set xtics 50 font \",6\"\nset ytics 0, 50 font \",6\"\nset mxtics 5\nset xtics out nomirror\nset ytics out nomirror\n";
        body += "set xlabel '{/:Italic x} (mm)' offset 0, 0.6\nset ylabel '{/:Italic z} (mm)' offset 1.5, 0\n";
        body += std::string("set cblabel ") + (by_speed ? "'speed |{/:Italic v}| (m s^{-1})'" : "'axis tilt |{/:Italic u}_z| (0: horizontal)'") +
                " font \",7\" offset -0.5, 0\nset cbtics font \",6\"\nset colorbox user origin graph 1.05, graph 0.3 size graph 0.05, graph 0.45\n";
        // The side wall, the rotating bottom (thick, with its frequency) and the orifice.
        body += "set arrow 1 from -" + Rm + ",0 to -" + Rm + "," + top + " nohead lw 1.5 front\n";
        body += "set arrow 2 from " + Rm + ",0 to " + Rm + "," + top + " nohead lw 1.5 front\n";
        body += "set arrow 3 from -" + Rm + ",0 to -" + Dh + ",0 nohead lw 4 lc rgb '#555555' front\n";
        body += "set arrow 4 from " + Dh + ",0 to " + Rm + ",0 nohead lw 4 lc rgb '#555555' front\n";
        body += "set arrow 5 from -" + Dh + ",-8 to " + Dh + ",-8 heads size 2,30 lw 0.8 front\n";
        body += "set label 2 " + gnuplot_quote("orifice D = " + number_text(1e3 * orifice) + " mm") + " at 0,-19 center font \",6\" front\n";
        body += "set label 3 " + gnuplot_quote(run.rotation_hz > 0 ? "rotating bottom, f = " + number_text(run.rotation_hz) + " Hz"
                                                                     : "bottom at rest") +
                " at 0,-35 center font \",6\" front\n";
        body += "set label 1 " + gnuplot_quote(run.shape + ", N = " + std::to_string(snap.id.size()) + ", t = " + number_text(snap.time) + " s") +
                " at graph 0, graph 1 left offset 0, 0.7 font \",6\" noenhanced\n";
        body += "set style fill solid 1.0 noborder\nunset key\n";
        body += "plot data index " + std::to_string(block) + " using 1:2:3 with filledcurves closed fc palette notitle\n";
        plan.add({name, title,
                  "Side view of the silo: a vertical cut through its axis (" + std::to_string(grains) + " grains with "
                  "|y| below half a particle length) of one snapshot of " + run.origin + ", t = " + number_text(snap.time) +
                  " s after the orifice opened; each spherocylinder drawn as its exact silhouette in the cut plane (a stadium), coloured by " +
                  (by_speed ? "its speed (scale capped at the 98th percentile)" : "the tilt of its axis |u_z| (the grains "
                                                                                 "are still nearly at rest)") +
                  ". Thick grey: the rotating bottom; the arrow spans the orifice.",
                  width, height, data.str(), body});
    } catch (const std::exception& e) {
        plan.skip(name, title, "cannot read " + run.path.string() + ": " + e.what());
    }
}

}  // namespace silo::reports
