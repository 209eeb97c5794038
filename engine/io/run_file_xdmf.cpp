// The XDMF sidecar (run.xdmf) that lets ParaView read the snapshots of run.h5.
#include <cerrno>
#include <charconv>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <ostream>
#include <sstream>
#include <stdexcept>

#include "engine/io/run_file_internal.hpp"

namespace silo::run_file_internal {

namespace {

// Shortest text that reads back as the same double.
std::string exact_text(double value) {
    char text[32];
    const auto result = std::to_chars(text, text + sizeof text, value);
    return std::string(text, result.ptr);
}

std::string xml_escaped(const std::string& text) {
    std::string escaped;
    for (char c : text) {
        switch (c) {
            case '&': escaped += "&amp;"; break;
            case '<': escaped += "&lt;"; break;
            case '>': escaped += "&gt;"; break;
            case '"': escaped += "&quot;"; break;
            default: escaped += c;
        }
    }
    return escaped;
}

std::filesystem::path xdmf_path_for(const std::string& h5_path) {
    return std::filesystem::path(h5_path).replace_extension(".xdmf");
}

// One Uniform grid of the temporal collection: the particles of one snapshot as unconnected
// points, their vectors and ids as point data.
void write_xdmf_grid(std::ostream& out, const std::string& h5_name, const std::string& group,
                     double time, std::int64_t particles) {
    const std::string n = std::to_string(particles);
    auto data_item = [&](const char* dataset, bool is_vector, bool is_integer) {
        out << "          <DataItem Dimensions=\"" << n << (is_vector ? " 3" : "")
            << "\" NumberType=\"" << (is_integer ? "Int" : "Float")
            << "\" Precision=\"8\" Format=\"HDF\">" << h5_name << ":" << group << "/" << dataset
            << "</DataItem>\n";
    };
    out << "      <Grid Name=\"" << group.substr(group.rfind('/') + 1)
        << "\" GridType=\"Uniform\">\n";
    out << "        <Time Value=\"" << exact_text(time) << "\"/>\n";
    out << "        <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << n
        << "\" NodesPerElement=\"1\"/>\n";
    out << "        <Geometry GeometryType=\"XYZ\">\n";
    data_item("position", true, false);
    out << "        </Geometry>\n";
    for (const char* vector : {"velocity", "axis", "angular_velocity"}) {
        out << "        <Attribute Name=\"" << vector
            << "\" AttributeType=\"Vector\" Center=\"Node\">\n";
        data_item(vector, true, false);
        out << "        </Attribute>\n";
    }
    out << "        <Attribute Name=\"id\" AttributeType=\"Scalar\" Center=\"Node\">\n";
    data_item("id", false, true);
    out << "        </Attribute>\n";
    out << "      </Grid>\n";
}

}  // namespace

void write_xdmf_sidecar(hid_t h5_file, const std::string& h5_path, std::int64_t snapshots) {
    const std::filesystem::path xdmf = xdmf_path_for(h5_path);
    // The sidecar sits next to the h5 file and names it relatively, so the pair can be moved.
    const std::string h5_name = xml_escaped(std::filesystem::path(h5_path).filename().string());

    std::ostringstream out;
    out << "<?xml version=\"1.0\" ?>\n"
        << "<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
        << "<Xdmf Version=\"3.0\" xmlns:xi=\"http://www.w3.org/2001/XInclude\">\n"
        << "  <Domain>\n"
        << "    <Grid Name=\"particles\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
    for (std::int64_t k = 0; k < snapshots; ++k) {
        const std::string group = snapshot_path(k);
        Handle snapshot = open_group(h5_file, group);
        const double time = read_scalar_attribute<double>(snapshot, group, "time");
        const auto particles =
            static_cast<std::int64_t>(row_count(open_table(h5_file, group + "/id")));
        // An empty grid (everything has left the silo) makes XDMF readers fail; skip it.
        if (particles > 0) write_xdmf_grid(out, h5_name, group, time, particles);
    }
    out << "    </Grid>\n  </Domain>\n</Xdmf>\n";

    // Written aside and renamed over the old one, so a reader never sees half a sidecar.
    std::filesystem::path temporary = xdmf;
    temporary += ".tmp";
    {
        std::ofstream file(temporary, std::ios::binary | std::ios::trunc);
        file << out.str();
        file.close();
        if (!file) {
            const std::string why = std::strerror(errno);
            std::error_code ignored;
            std::filesystem::remove(temporary, ignored);  // no half-written sidecar left behind
            throw std::runtime_error("run file " + h5_path + ": cannot write " +
                                     temporary.string() + ": " + why);
        }
    }
    std::error_code error;
    std::filesystem::rename(temporary, xdmf, error);
    if (error) {
        std::filesystem::remove(temporary, error);
        throw std::runtime_error("run file " + h5_path + ": cannot rename " +
                                 temporary.string() + " to " + xdmf.string());
    }
}

}  // namespace silo::run_file_internal
