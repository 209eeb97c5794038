// HDF5 + XDMF output of coarse-grained fields: see cg_output.hpp.

#include "analysis/cg_output.hpp"

#include <hdf5.h>

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "analysis/hdf5_helpers.hpp"
#include "engine/io/hdf5_handle.hpp"

namespace silo::analysis {

namespace {

using hdf5::check;
using hdf5::write_attribute;

using hdf5::write_array;

// One [nz][nr] field of a frame, named as in the file.
struct NamedField {
    std::string name;
    std::vector<double> values;
};

// Transposes a per-node quantity from the grid's [ir][iz] order to [iz][ir].
std::vector<double> z_major(const CgGrid& g, const std::function<double(int)>& at_node) {
    std::vector<double> out(static_cast<std::size_t>(g.size()));
    for (int iz = 0; iz < g.nz; ++iz)
        for (int ir = 0; ir < g.nr; ++ir) out[static_cast<std::size_t>(iz) * g.nr + ir] = at_node(g.index(ir, iz));
    return out;
}

constexpr const char* kAxis = "rtz";

void add_scalar(std::vector<NamedField>& out, const CgGrid& g, const std::string& name,
                const std::vector<double>& field) {
    out.push_back({name, z_major(g, [&](int n) { return field[n]; })});
}

void add_vector(std::vector<NamedField>& out, const CgGrid& g, const std::string& name,
                const std::vector<Eigen::Vector3d>& field) {
    for (int c = 0; c < 3; ++c)
        out.push_back({name + "_" + kAxis[c], z_major(g, [&](int n) { return field[n][c]; })});
}

// Symmetric tensors: rr, tt, zz, rt, rz, tz; general ones add tr, zr, zt.
void add_tensor(std::vector<NamedField>& out, const CgGrid& g, const std::string& name,
                const std::vector<Eigen::Matrix3d>& field, bool symmetric) {
    std::vector<std::pair<int, int>> parts = {{0, 0}, {1, 1}, {2, 2}, {0, 1}, {0, 2}, {1, 2}};
    if (!symmetric) parts.insert(parts.end(), {{1, 0}, {2, 0}, {2, 1}});
    for (const std::pair<int, int>& part : parts) {
        const int a = part.first, b = part.second;  // not a structured binding: captured below
        out.push_back({name + "_" + kAxis[a] + kAxis[b],
                       z_major(g, [&](int n) { return field[n](a, b); })});
    }
}

std::vector<NamedField> frame_fields(const CgFields& f) {
    const CgGrid& g = f.grid;
    std::vector<NamedField> out;
    add_scalar(out, g, "packing_fraction", f.packing_fraction);
    add_scalar(out, g, "density", f.density);
    add_scalar(out, g, "number_density", f.number_density);
    add_scalar(out, g, "nematic_order", f.nematic_order);
    add_vector(out, g, "velocity", f.velocity);
    add_vector(out, g, "momentum", f.momentum);
    add_tensor(out, g, "kinetic_stress", f.kinetic_stress, true);
    add_tensor(out, g, "contact_stress", f.contact_stress, false);
    add_tensor(out, g, "orientation", f.orientation, true);
    add_tensor(out, g, "momentum_flux", f.momentum_flux, true);
    add_tensor(out, g, "orientation_sum", f.orientation_sum, true);
    return out;
}

// (V_r, V_z, 0) as [nz][nr][3]: the in-plane velocity as a ParaView vector (x = r, y = z), for
// glyphs and stream lines.
std::vector<double> in_plane_velocity(const CgFields& f) {
    const CgGrid& g = f.grid;
    std::vector<double> out(static_cast<std::size_t>(g.size()) * 3, 0.0);
    for (int iz = 0; iz < g.nz; ++iz)
        for (int ir = 0; ir < g.nr; ++ir) {
            const Eigen::Vector3d& v = f.velocity[g.index(ir, iz)];
            double* p = &out[(static_cast<std::size_t>(iz) * g.nr + ir) * 3];
            p[0] = v.x();  // r component
            p[1] = v.z();
        }
    return out;
}

std::string frame_name(std::size_t k) {
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "frame_%04zu", k);
    return buffer;
}

std::string xml_escaped(const std::string& s) {
    std::string out;
    for (char c : s) {
        switch (c) {
            case '&': out += "&amp;"; break;
            case '<': out += "&lt;"; break;
            case '>': out += "&gt;"; break;
            case '"': out += "&quot;"; break;
            default: out += c;
        }
    }
    return out;
}

void write_hdf5(const std::filesystem::path& h5_path, std::span<const CgFields> frames) {
    const CgFields& first = frames.front();
    const CgGrid& g = first.grid;
    const hdf5::Handle file = hdf5::handle(H5Fcreate(h5_path.string().c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT),
                                           "create " + h5_path.string());
    write_attribute(file, "format", std::string("silo coarse-grained fields, version 1"));
    write_attribute(file, "kernel_width", first.width);
    write_attribute(file, "cutoff", first.cutoff);
    write_attribute(file, "frames", static_cast<long>(frames.size()));

    const hdf5::Handle grid =
        hdf5::handle(H5Gcreate2(file, "grid", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), "create group grid");
    std::vector<double> r(g.nr), z(g.nz);
    for (int ir = 0; ir < g.nr; ++ir) r[ir] = g.r(ir);
    for (int iz = 0; iz < g.nz; ++iz) z[iz] = g.z(iz);
    write_array(grid, "r", {static_cast<hsize_t>(g.nr)}, r);
    write_array(grid, "z", {static_cast<hsize_t>(g.nz)}, z);
    write_attribute(grid, "nr", static_cast<long>(g.nr));
    write_attribute(grid, "nz", static_cast<long>(g.nz));
    write_attribute(grid, "r_max", g.r_max);
    write_attribute(grid, "z_min", g.z_min);
    write_attribute(grid, "z_max", g.z_max);
    write_attribute(grid, "nodes", std::string("cell centres; datasets are [nz][nr]"));

    const std::vector<hsize_t> dims = {static_cast<hsize_t>(g.nz), static_cast<hsize_t>(g.nr)};
    for (std::size_t k = 0; k < frames.size(); ++k) {
        const CgFields& f = frames[k];
        const std::string name = frame_name(k);
        const hdf5::Handle group =
            hdf5::handle(H5Gcreate2(file, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), "create group " + name);
        write_attribute(group, "time", f.time);
        write_attribute(group, "time_first", f.time_first);
        write_attribute(group, "time_last", f.time_last);
        write_attribute(group, "snapshot_count", static_cast<long>(f.snapshot_count));
        for (const NamedField& field : frame_fields(f)) write_array(group, field.name, dims, field.values);
        write_array(group, "velocity_rz", {dims[0], dims[1], 3}, in_plane_velocity(f));
    }
    hdf5::flush(file, "write " + h5_path.string());
}

// `path`: where the XDMF text goes (a temporary name); it refers to the HDF5 file by the name
// of h5_path, its final one.
void write_xdmf(const std::filesystem::path& h5_path, std::span<const CgFields> frames,
                const std::filesystem::path& path) {
    const CgGrid& g = frames.front().grid;
    const std::string h5 = xml_escaped(h5_path.filename().string());
    const std::string nz = std::to_string(g.nz), nr = std::to_string(g.nr);
    std::ofstream x(path);
    if (!x) throw std::runtime_error("cannot write " + path.string());
    const auto item = [&](const std::string& dims, const std::string& dataset) {
        return "<DataItem Dimensions=\"" + dims +
               "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" + h5 + ":" + dataset +
               "</DataItem>";
    };
    x << "<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n<Xdmf Version=\"2.0\">\n"
      << " <Domain>\n"
      << "  <Grid Name=\"coarse_graining\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
    const std::vector<NamedField> fields = frame_fields(frames.front());  // same names in every frame
    for (std::size_t k = 0; k < frames.size(); ++k) {
        const std::string name = frame_name(k);
        x << "   <Grid Name=\"" << name << "\" GridType=\"Uniform\">\n"
          << "    <Time Value=\"" << frames[k].time << "\"/>\n"
          << "    <Topology TopologyType=\"2DRectMesh\" Dimensions=\"" << nz << " " << nr << "\"/>\n"
          << "    <Geometry GeometryType=\"VXVY\">\n"
          << "     " << item(nr, "/grid/r") << "\n"
          << "     " << item(nz, "/grid/z") << "\n"
          << "    </Geometry>\n";
        for (const NamedField& field : fields)
            x << "    <Attribute Name=\"" << field.name << "\" AttributeType=\"Scalar\" Center=\"Node\">\n"
              << "     " << item(nz + " " + nr, "/" + name + "/" + field.name) << "\n"
              << "    </Attribute>\n";
        x << "    <Attribute Name=\"velocity_rz\" AttributeType=\"Vector\" Center=\"Node\">\n"
          << "     " << item(nz + " " + nr + " 3", "/" + name + "/velocity_rz") << "\n"
          << "    </Attribute>\n"
          << "   </Grid>\n";
    }
    x << "  </Grid>\n </Domain>\n</Xdmf>\n";
    if (!x) throw std::runtime_error("cannot write " + path.string());
}

}  // namespace

std::filesystem::path xdmf_path_for(const std::filesystem::path& h5_path) {
    std::filesystem::path p = h5_path;
    p.replace_extension(".xdmf");
    return p;
}

void write_cg_fields(const std::filesystem::path& h5_path, std::span<const CgFields> frames) {
    if (frames.empty()) throw std::invalid_argument("write_cg_fields: no frames");
    for (const CgFields& f : frames) {
        if (f.grid != frames.front().grid)
            throw std::invalid_argument("write_cg_fields: frames on different grids");
        if (f.packing_fraction.size() != static_cast<std::size_t>(f.grid.size()))
            throw std::invalid_argument("write_cg_fields: fields do not match their grid");
    }
    // Both files are written under temporary names and renamed at the end: a reader (or a
    // campaign's recorded artifact) sees the old files or the whole new ones, and a failed write
    // (a full disk) leaves neither half a file nor HDF5's error stack on the terminal.
    const std::string suffix = ".tmp." + std::to_string(::getpid());
    const std::filesystem::path h5_tmp = h5_path.string() + suffix;
    const std::filesystem::path xdmf_tmp = xdmf_path_for(h5_path).string() + suffix;
    const hdf5::QuietErrors quiet;  // restored when this returns or throws
    errno = 0;
    try {
        write_hdf5(h5_tmp, frames);
        write_xdmf(h5_path, frames, xdmf_tmp);
        std::filesystem::rename(h5_tmp, h5_path);
        std::filesystem::rename(xdmf_tmp, xdmf_path_for(h5_path));
    } catch (const std::exception& e) {
        const int error = errno;  // the system's reason, when a write failed (ENOSPC, EDQUOT)
        std::error_code ignored;
        std::filesystem::remove(h5_tmp, ignored);
        std::filesystem::remove(xdmf_tmp, ignored);
        throw std::runtime_error("cannot write " + h5_path.string() + " (" + e.what() +
                                 (error != 0 ? std::string(": ") + std::strerror(error) : std::string()) + ")");
    }
}

void write_cg_fields(const std::filesystem::path& h5_path, const CgFields& fields) {
    write_cg_fields(h5_path, std::span<const CgFields>(&fields, 1));
}

}  // namespace silo::analysis
