#include "analysis/streamlines.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace silo::analysis {

namespace {

double spacing(std::span<const double> x) { return x.size() > 1 ? x[1] - x[0] : 0.0; }

// Cell index and weight along one axis; false outside [x0, x_last].
bool locate(std::span<const double> x, double at, std::size_t& i, double& t) {
    const double h = spacing(x);
    if (x.empty() || !(h > 0) || at < x.front() || at > x.back()) return false;
    const double u = (at - x.front()) / h;
    i = std::min(static_cast<std::size_t>(u), x.size() - 2);
    t = u - static_cast<double>(i);
    return true;
}

// Bilinear value of a [nz][nr] array; `odd` flips the sign of the mirror column (v_r).
bool bilinear(const PlaneField& f, std::span<const double> values, double r, double z, bool odd, double& out) {
    std::size_t iz = 0;
    double tz = 0;
    if (!locate(f.z, z, iz, tz)) return false;
    const std::size_t nr = f.r.size();
    const auto at = [&](std::size_t ir, std::size_t kz) { return values[kz * nr + ir]; };
    const auto column = [&](std::size_t ir) { return (1 - tz) * at(ir, iz) + tz * at(ir, iz + 1); };
    if (r < f.r.front()) {
        // Between the mirror image of the first column (at -r0) and the first column.
        if (r < 0 || !(f.r.front() > 0)) return false;
        const double v0 = column(0), mirror = odd ? -v0 : v0;
        const double t = (r + f.r.front()) / (2 * f.r.front());
        out = (1 - t) * mirror + t * v0;
        return true;
    }
    std::size_t ir = 0;
    double tr = 0;
    if (!locate(f.r, r, ir, tr)) return false;
    out = (1 - tr) * column(ir) + tr * column(ir + 1);
    return true;
}

struct Tracer {
    const PlaneField& field;
    double floor_speed;

    // Unit direction of the flow at p (sign: +1 downstream, -1 upstream); false where a line ends.
    bool direction(Point2 p, double sign, Point2& d) const {
        double vr = 0, vz = 0;
        if (!interpolate_velocity(field, p.r, p.z, vr, vz)) return false;
        if (!field.mask.empty()) {
            double m = 0;
            if (!bilinear(field, field.mask, p.r, p.z, false, m) || m < field.mask_min) return false;
        }
        const double speed = std::hypot(vr, vz);
        if (!(speed > floor_speed)) return false;
        d = {sign * vr / speed, sign * vz / speed};
        return true;
    }

    // One RK4 step of length h; false if any stage left the field.
    bool step(Point2& p, double h, double sign) const {
        Point2 k1, k2, k3, k4;
        if (!direction(p, sign, k1)) return false;
        if (!direction({p.r + 0.5 * h * k1.r, p.z + 0.5 * h * k1.z}, sign, k2)) return false;
        if (!direction({p.r + 0.5 * h * k2.r, p.z + 0.5 * h * k2.z}, sign, k3)) return false;
        if (!direction({p.r + h * k3.r, p.z + h * k3.z}, sign, k4)) return false;
        const Point2 next{p.r + h / 6 * (k1.r + 2 * k2.r + 2 * k3.r + k4.r), p.z + h / 6 * (k1.z + 2 * k2.z + 2 * k3.z + k4.z)};
        if (next.r < 0) return false;  // crossed the axis: the mirror half draws it
        p = next;
        return true;
    }
};

}  // namespace

bool interpolate_velocity(const PlaneField& f, double r, double z, double& v_r, double& v_z) {
    if (f.r.size() < 2 || f.z.size() < 2) return false;
    return bilinear(f, f.v_r, r, z, true, v_r) && bilinear(f, f.v_z, r, z, false, v_z);
}

Polyline trace_streamline(const PlaneField& f, Point2 seed, const StreamlineOptions& o) {
    const std::size_t nodes = f.r.size() * f.z.size();
    if (f.v_r.size() != nodes || f.v_z.size() != nodes || (!f.mask.empty() && f.mask.size() != nodes))
        throw std::invalid_argument("streamlines: field arrays do not match the grid");
    double sum = 0;
    std::size_t material = 0;
    for (std::size_t n = 0; n < nodes; ++n) {
        if (!f.mask.empty() && f.mask[n] < f.mask_min) continue;
        sum += std::hypot(f.v_r[n], f.v_z[n]);
        ++material;
    }
    const double mean_speed = material > 0 ? sum / static_cast<double>(material) : 0.0;
    const Tracer tracer{f, o.speed_floor * mean_speed};
    Point2 d;
    if (!tracer.direction(seed, 1.0, d)) return {};
    const double h = o.step_fraction * std::min(spacing(f.r), spacing(f.z));
    const double extent = std::max(f.r.back(), f.z.back() - f.z.front());
    const auto steps = static_cast<std::size_t>(o.max_length * extent / h);
    Polyline up, down{seed};
    for (double sign : {-1.0, 1.0}) {
        Polyline& line = sign < 0 ? up : down;
        Point2 p = seed;
        for (std::size_t k = 0; k < steps && tracer.step(p, h, sign); ++k) line.push_back(p);
    }
    std::reverse(up.begin(), up.end());
    up.insert(up.end(), down.begin(), down.end());
    return up;
}

std::vector<Polyline> streamlines_from_line(const PlaneField& f, Point2 a, Point2 b, int count,
                                            const StreamlineOptions& o) {
    std::vector<Polyline> lines;
    for (int k = 0; k < count; ++k) {
        const double t = count == 1 ? 0.5 : static_cast<double>(k) / (count - 1);
        Polyline line = trace_streamline(f, {a.r + t * (b.r - a.r), a.z + t * (b.z - a.z)}, o);
        if (line.size() >= 2) lines.push_back(std::move(line));
    }
    return lines;
}

}  // namespace silo::analysis
