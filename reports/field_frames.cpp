#include "reports/field_frames.hpp"

#include <hdf5.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <utility>

#include <nlohmann/json.hpp>

#include "analysis/coarse_graining.hpp"
#include "analysis/hdf5_helpers.hpp"
#include "analysis/run_snapshots.hpp"
#include "engine/io/hdf5_handle.hpp"
#include "engine/io/hdf5_shape.hpp"
#include "engine/io/run_file.hpp"

namespace silo::reports {

namespace fs = std::filesystem;

namespace {

// A grid axis of a CG file has at most this many nodes (silo cg caps a grid at 2^28 nodes in all):
// a file declaring more is refused before any buffer is sized.
constexpr std::size_t kMaxAxisNodes = 1u << 20;
// The fields of a frame that the maps read (packing fraction, two velocities, orientation, order).
constexpr int kFieldsPerFrame = 5;

// A grid axis: a list of at most kMaxAxisNodes finite numbers.
std::vector<double> read_axis(hid_t grid, const char* name) {
    const std::size_t n = analysis::hdf5::series_length(grid, name, true, sizeof(double));
    if (n > kMaxAxisNodes)
        throw std::runtime_error(analysis::hdf5::where(grid, "dataset", name) + " declares " + std::to_string(n) +
                                 " nodes, at most " + std::to_string(kMaxAxisNodes));
    std::vector<double> values = analysis::hdf5::read_array<double>(grid, name, {static_cast<hsize_t>(n)});
    analysis::hdf5::require_finite(grid, name, values);
    return values;
}

// A frame's time attribute: one finite number where present (read_number), else `fallback`.
double read_time(hid_t group, const char* name, double fallback) {
    return H5Aexists(group, name) > 0 ? analysis::hdf5::read_number(group, name) : fallback;
}

std::string frame_group(int k) {
    char b[32];
    std::snprintf(b, sizeof b, "frame_%04d", k);
    return b;
}

// A frame of the file with the window it averaged.
struct FileFrame {
    CgFrame frame;
    double first = 0.0, last = 0.0;
};

std::vector<FileFrame> read_frames(const fs::path& path, const std::vector<int>& wanted, CgFile& grid) {
    const hdf5::QuietErrors quiet;
    if (!fs::is_regular_file(path)) throw std::runtime_error("CG file " + path.string() + " does not exist");
    const hdf5::Handle file =
        hdf5::owned(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT),
                    "CG file " + path.string() + " cannot be opened as HDF5 (damaged or truncated)");
    {
        const hdf5::Handle axes = analysis::hdf5::open_group(file, "grid");
        grid.r = read_axis(axes, "r");
        grid.z = read_axis(axes, "z");
    }
    grid.frame_count = 0;
    while (H5Lexists(file, frame_group(grid.frame_count).c_str(), H5P_DEFAULT) > 0) ++grid.frame_count;
    std::vector<int> indices;
    for (int k : wanted) {
        if (k < 0) k += grid.frame_count;
        if (k >= 0 && k < grid.frame_count && std::find(indices.begin(), indices.end(), k) == indices.end())
            indices.push_back(k);
    }
    if (wanted.empty())
        for (int k = 0; k < grid.frame_count; ++k) indices.push_back(k);
    const hsize_t nr = grid.r.size(), nz = grid.z.size();
    const std::size_t nodes = grid.r.size() * grid.z.size();
    if (nodes > (std::size_t{1} << 28))
        throw std::runtime_error("CG file " + path.string() + ": a grid of " + std::to_string(grid.r.size()) + " x " +
                                 std::to_string(grid.z.size()) + " nodes is more than 2^28");
    // Each dataset is bounded by what the file can hold, and so are all of them together: unwritten
    // chunks let a file of a few kB declare many frames of the largest grid.
    const long double bytes = static_cast<long double>(indices.size()) * kFieldsPerFrame * nodes * sizeof(double);
    if (bytes > silo::hdf5::decodable_bytes(file))
        throw std::runtime_error("CG file " + path.string() + ": " + std::to_string(indices.size()) + " frames of " +
                                 std::to_string(nodes) + " nodes are more than this file can hold");
    std::vector<FileFrame> out;
    for (const int k : indices) {
        const hdf5::Handle group = analysis::hdf5::open_group(file, frame_group(k));
        FileFrame f;
        f.frame.time = read_time(group, "time", 0.0);
        f.first = read_time(group, "time_first", f.frame.time);
        f.last = read_time(group, "time_last", f.frame.time);
        f.frame.source = "CG file";
        f.frame.phi = analysis::hdf5::read_array<double>(group, "packing_fraction", {nz, nr});
        f.frame.v_r = analysis::hdf5::read_array<double>(group, "velocity_r", {nz, nr});
        f.frame.v_z = analysis::hdf5::read_array<double>(group, "velocity_z", {nz, nr});
        f.frame.o_zz = analysis::hdf5::read_array<double>(group, "orientation_zz", {nz, nr});
        f.frame.s = analysis::hdf5::read_array<double>(group, "nematic_order", {nz, nr});
        out.push_back(std::move(f));
    }
    return out;
}

}  // namespace

CgFrame frame_of(const analysis::CgFields& fields, double time, std::string source) {
    CgFrame out;
    out.time = time;
    out.source = std::move(source);
    const analysis::CgGrid& grid = fields.grid;
    for (int iz = 0; iz < grid.nz; ++iz)
        for (int ir = 0; ir < grid.nr; ++ir) {
            const int n = grid.index(ir, iz);
            out.phi.push_back(fields.packing_fraction[n]);
            out.v_r.push_back(fields.velocity[n](0));
            out.v_z.push_back(fields.velocity[n](2));
            out.o_zz.push_back(fields.orientation[n](2, 2));
            out.s.push_back(fields.nematic_order[n]);
        }
    return out;
}

namespace {

// Frames coarse grained from the run file's snapshots, on the CG file's grid when there is one
// (so that every panel of a figure shares it), else on the campaign's default grid.
std::vector<CgFrame> frames_from_run_file(const fs::path& path, const std::vector<double>& times, double half_width,
                                          CgFile& grid) {
    RunFileReader reader(path.string());
    const ParticleAttributes particle = reader.particle();
    const nlohmann::json config = nlohmann::json::parse(reader.config_json(), nullptr, false);
    const std::vector<double> snapshot_times = reader.snapshot_times();
    // One entry per instant, as the caller pairs them: none found.
    if (snapshot_times.empty()) return std::vector<CgFrame>(times.size());
    analysis::CgOptions cg;
    cg.d_star = particle.equivalent_diameter;
    if (!grid.r.empty() && grid.r.size() > 1 && grid.z.size() > 1) {
        const double dr = grid.r[1] - grid.r[0], dz = grid.z[1] - grid.z[0];
        cg.grid = {static_cast<int>(grid.r.size()), static_cast<int>(grid.z.size()), grid.r.back() + 0.5 * dr,
                   grid.z.front() - 0.5 * dz, grid.z.back() + 0.5 * dz};
    } else {
        cg.grid.r_max = config.is_object() && config.contains("silo") ? 0.5 * config["silo"].value("diameter", 0.19) : 0.095;
        double top = 0.0;
        for (const Vec3& x : reader.snapshot(0).position) top = std::max(top, x.z);
        cg.grid.z_max = top + particle.half_axis + particle.radius + 2.0 * particle.equivalent_diameter;
        grid.r.clear();
        grid.z.clear();
        for (int ir = 0; ir < cg.grid.nr; ++ir) grid.r.push_back(cg.grid.r(ir));
        for (int iz = 0; iz < cg.grid.nz; ++iz) grid.z.push_back(cg.grid.z(iz));
    }
    std::vector<analysis::CgAverager> sums(times.size(), analysis::CgAverager(cg));
    analysis::CoarseGrainer grain(cg);
    analysis::CgFields fields;
    for (std::size_t k = 0; k < snapshot_times.size(); ++k) {
        std::vector<std::size_t> windows;
        for (std::size_t w = 0; w < times.size(); ++w)
            if (snapshot_times[k] >= times[w] - half_width && snapshot_times[k] < times[w] + half_width)
                windows.push_back(w);
        if (windows.empty()) continue;
        grain(analysis::to_cg_snapshot(reader.snapshot(static_cast<std::int64_t>(k)), particle, false), fields);
        for (std::size_t w : windows) sums[w].add(fields);
    }
    std::vector<CgFrame> out(times.size());
    for (std::size_t w = 0; w < times.size(); ++w)
        // An instant the run did not reach has no frame, even if its window began before the end.
        if (sums[w].count() > 0 && times[w] <= snapshot_times.back())
            out[w] = frame_of(sums[w].result(), times[w], "run file");
    return out;
}

}  // namespace

CgFile read_cg_file(const fs::path& path, const std::vector<int>& frames) {
    CgFile out;
    for (FileFrame& f : read_frames(path, frames, out)) out.frames.push_back(std::move(f.frame));
    return out;
}

CgFile frames_at(const FrameSources& sources, const std::vector<double>& times, double half_width) {
    CgFile out;
    std::vector<FileFrame> in_file;
    if (sources.cg_file) in_file = read_frames(*sources.cg_file, {}, out);
    if (times.empty()) {
        for (FileFrame& f : in_file) out.frames.push_back(std::move(f.frame));
        return out;
    }
    // A file frame serves an instant when it is centred on it and its window is no wider than
    // the one asked for (a file written before time_first / time_last existed has neither, and
    // is taken at its word).
    std::vector<std::optional<CgFrame>> found(times.size());
    std::vector<double> missing;
    for (std::size_t w = 0; w < times.size(); ++w) {
        for (const FileFrame& f : in_file)
            if (std::abs(0.5 * (f.first + f.last) - times[w]) <= 0.2 * half_width &&
                f.last - f.first <= 2 * half_width) {
                found[w] = f.frame;
                found[w]->time = times[w];
            }
        if (!found[w]) missing.push_back(times[w]);
    }
    if (!missing.empty() && sources.run_file) {
        const std::vector<CgFrame> computed = frames_from_run_file(*sources.run_file, missing, half_width, out);
        for (std::size_t w = 0, m = 0; w < times.size(); ++w)
            if (!found[w] && !computed[m++].phi.empty()) found[w] = computed[m - 1];
    }
    for (auto& f : found)
        if (f) out.frames.push_back(std::move(*f));
    if (out.r.empty() || out.z.empty()) throw std::runtime_error("no CG file and no run file to coarse grain");
    return out;
}

double grid_radius(const CgFile& file) {
    if (file.r.empty()) return 0.0;
    return file.r.back() + 0.5 * (file.r.size() > 1 ? file.r[1] - file.r[0] : file.r[0]);
}

double mass_flow_index(const CgFile& file, const CgFrame& frame) {
    if (file.r.empty() || file.z.empty()) return 0.0;
    const double R = grid_radius(file);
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

TopSurface top_surface(const CgFile& file, const CgFrame& frame, double threshold) {
    TopSurface t;
    const std::size_t nr = file.r.size(), nz = file.z.size();
    t.height.assign(nr, std::numeric_limits<double>::quiet_NaN());
    for (std::size_t ir = 0; ir < nr; ++ir)
        for (std::size_t iz = nz; iz-- > 1;) {
            const double above = frame.phi[iz * nr + ir], below = frame.phi[(iz - 1) * nr + ir];
            if (above < threshold && below >= threshold) {
                t.height[ir] = file.z[iz - 1] + (below - threshold) / (below - above) * (file.z[iz] - file.z[iz - 1]);
                break;
            }
        }
    const double R = grid_radius(file);
    double outer = 0, inner = 0;
    int n_outer = 0, n_inner = 0;
    for (std::size_t ir = 0; ir < nr; ++ir) {
        if (!std::isfinite(t.height[ir])) continue;
        if (file.r[ir] < 0.3 * R) inner += t.height[ir], ++n_inner;
        else if (file.r[ir] > 0.6 * R && file.r[ir] < 0.9 * R) outer += t.height[ir], ++n_outer;
    }
    if (n_inner == 0 || n_outer == 0) return t;
    t.found = true;
    t.depression = outer / n_outer - inner / n_inner;
    return t;
}

}  // namespace silo::reports
