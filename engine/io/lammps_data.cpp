#include "engine/io/lammps_data.hpp"

#include <algorithm>
#include <cstdio>
#include <string>

namespace silo {
namespace {

void append_line(std::string& out, const char* format, auto... values) {
    char buf[512];
    std::snprintf(buf, sizeof buf, format, values...);
    out += buf;
}

bool is_inside(const SimState& s, int i) {
    return (s.status[i] & kActive) != 0 && (s.status[i] & kExited) == 0;
}

}  // namespace

std::string lammps_data_text(const SimState& s, const std::string& title, LammpsDataSummary* summary,
                             double depth_below_in_diameters) {
    if (s.runs.size() != 1)
        throw LammpsExportError("the state holds " + std::to_string(s.runs.size()) +
                                " runs (a batch); a LAMMPS data file takes exactly 1");
    const RunParams& p = s.runs[0];
    if (p.shape.half_axis > 0.0)
        throw LammpsExportError(
            "particles.shape = spherocylinder (L/d = " + std::to_string((2.0 * p.shape.half_axis + 2.0 * p.shape.radius) /
                                                                    (2.0 * p.shape.radius)) +
            ") cannot be written for LAMMPS atom_style sphere; allowed: sphere");

    LammpsDataSummary sum;
    sum.diameter = 2.0 * p.shape.radius;
    sum.density = p.shape.mass / p.shape.volume;
    double z_top = 0.0;
    for (int i = 0; i < s.size(); ++i) {
        if (is_inside(s, i)) {
            ++sum.atoms;
            z_top = std::max(z_top, s.x[i].z);
        } else {
            ++sum.skipped;
        }
    }
    if (sum.atoms == 0) throw LammpsExportError("the state has no particle left inside the silo (all exited)");

    // The box must hold every atom; the side wall keeps them within the silo radius.
    const double half_width = p.silo.silo_radius + sum.diameter;
    sum.box_lo[0] = sum.box_lo[1] = -half_width;
    sum.box_hi[0] = sum.box_hi[1] = half_width;
    sum.box_lo[2] = -depth_below_in_diameters * sum.diameter;
    sum.box_hi[2] = z_top + sum.diameter;

    std::string out;
    // read_data skips the first line; a newline in the title would break the format.
    std::string first = title;
    std::replace(first.begin(), first.end(), '\n', ' ');
    out += "LAMMPS data file: " + first + "\n\n";
    append_line(out, "%d atoms\n1 atom types\n\n", sum.atoms);
    const char* axes[3] = {"x", "y", "z"};
    for (int k = 0; k < 3; ++k)
        append_line(out, "%.17g %.17g %slo %shi\n", sum.box_lo[k], sum.box_hi[k], axes[k], axes[k]);
    out += "\nAtoms # sphere\n\n";
    int id = 0;
    for (int i = 0; i < s.size(); ++i) {
        if (!is_inside(s, i)) continue;
        append_line(out, "%d 1 %.17g %.17g %.17g %.17g %.17g\n", ++id, sum.diameter, sum.density, s.x[i].x,
                    s.x[i].y, s.x[i].z);
    }
    out += "\nVelocities\n\n";
    id = 0;
    for (int i = 0; i < s.size(); ++i) {
        if (!is_inside(s, i)) continue;
        append_line(out, "%d %.17g %.17g %.17g %.17g %.17g %.17g\n", ++id, s.v[i].x, s.v[i].y, s.v[i].z,
                    s.omega[i].x, s.omega[i].y, s.omega[i].z);
    }
    if (summary) *summary = sum;
    return out;
}

}  // namespace silo
