// The picture of the silo (paper Fig. 1) from one run file.
#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>

#include "engine/io/run_file.hpp"
#include "reports/field_figures.hpp"
#include "reports/text_escape.hpp"

namespace silo::reports {

namespace fs = std::filesystem;

void add_silo_picture(const CampaignSummary& s, FigurePlan& plan) {
    const std::string name = "fig01_silo", title = "The silo with its particles (paper Fig. 1)";
    // The run closest to the paper's picture: L/d = 3.3, rotating.
    const auto run_file = [](const RunData& r) { return run_file_artifact(r); };
    const RunData* chosen = nullptr;
    const auto score = [](const RunData& r) {
        return std::abs(r.point.aspect_ratio - 3.3) + (r.point.rotation_hz > 0 ? 0.0 : 0.5);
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
        double R = 0.095, orifice = 1e-3 * chosen->point.orifice_mm;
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
        std::string body = panel_reset();  // the palette is the style file's
        body += "set size ratio -1\nset xrange [" + number_text(-1e3 * R - 5) + ":" + number_text(1e3 * R + 5) + "]\n";
        body += "set yrange [-20:" + number_text(1e3 * z_top) + "]\nset cbrange [0:" + number_text(vmax > 0 ? vmax : 1) + "]\n";
        body += "set xlabel '{/:Italic x} (mm)'\nset ylabel '{/:Italic z} (mm)'\nset cblabel '|{/:Italic v}| (m s^{-1})'\n";
        // Walls and the bottom with its orifice.
        const std::string Rm = number_text(1e3 * R), Dh = number_text(0.5e3 * orifice), top = number_text(1e3 * z_top);
        body += "set arrow 1 from -" + Rm + ",0 to -" + Rm + "," + top + " nohead lw 1.5 front\n";
        body += "set arrow 2 from " + Rm + ",0 to " + Rm + "," + top + " nohead lw 1.5 front\n";
        body += "set arrow 3 from -" + Rm + ",0 to -" + Dh + ",0 nohead lw 1.5 front\n";
        body += "set arrow 4 from " + Dh + ",0 to " + Rm + ",0 nohead lw 1.5 front\n";
        body += "set label 1 " + gnuplot_quote(chosen->point.shape + ", D = " + number_text(chosen->point.orifice_mm) + " mm, f = " +
                                               number_text(chosen->point.rotation_hz) + " Hz, t = " + number_text(snap.time) + " s") +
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
