// analysis.h5, the in-run analyses of one run (in_run_analysis.hpp; layout in
// docs/analysis-in-run.md). Written once at the end of the run, atomically (temporary file, then
// rename), so that a reader never meets half of one.
#include <hdf5.h>

#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "analysis/hdf5_helpers.hpp"
#include "analysis/in_run_analysis.hpp"

namespace silo::analysis {

namespace {

constexpr const char* kFormat = "silo in-run analysis, version 1";

using hdf5::check;
using hdf5::memory_type;
using hdf5::read_array;
using hdf5::read_number;
using hdf5::write_array;
using hdf5::write_attribute;

std::size_t length_of(hid_t loc, const std::string& name) {
    const hdf5::Handle set = hdf5::handle(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), "open dataset " + name);
    const hdf5::Handle space = hdf5::handle(H5Dget_space(set), "read the shape of " + name);
    const hssize_t n = H5Sget_simple_extent_npoints(space);
    if (n < 0) throw std::runtime_error("HDF5: cannot read the shape of " + name);
    return static_cast<std::size_t>(n);
}

std::string read_text(hid_t loc, const char* name) {
    const hdf5::Handle attr = hdf5::handle(H5Aopen(loc, name, H5P_DEFAULT), std::string("open attribute ") + name);
    const hdf5::Handle type = hdf5::handle(H5Aget_type(attr), "read attribute type");
    const std::size_t size = H5Tget_size(type);
    if (size == 0 || size > 4096) throw std::runtime_error(std::string("analysis file: attribute ") + name + " is not a short text");
    std::string out(size, '\0');
    check(H5Aread(attr, type, out.data()), std::string("read attribute ") + name);
    return out.substr(0, out.find('\0'));
}

}  // namespace

void write_in_run_series(const std::filesystem::path& path, const InRunSeries& s) {
    const std::filesystem::path tmp = path.string() + ".tmp";
    {
        const hdf5::Handle file = hdf5::handle(H5Fcreate(tmp.string().c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT),
                                               "create " + tmp.string());
        const InRunOptions& o = s.options;
        write_attribute(file, "format", kFormat);
        write_attribute(file, "interval", o.interval);
        write_attribute(file, "d_star", o.d_star);
        write_attribute(file, "radius", o.radius);
        write_attribute(file, "half_axis", o.half_axis);
        write_attribute(file, "orifice_diameter", o.region.diameter);
        write_attribute(file, "orifice_height", o.region.height);

        const hdf5::Handle orifice =
            hdf5::handle(H5Gcreate2(file, "orifice", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), "create group orifice");
        const hsize_t n = s.time.size();
        write_array(orifice, "time", {n}, s.time);
        for (const OrificeQuantity& c : kOrificeQuantities) {
            std::vector<double> v;
            for (const OrificeAverages& a : s.orifice) v.push_back(a.*c.member);
            write_array(orifice, c.name, {n}, v);
        }
        std::vector<std::int64_t> samples;
        for (const OrificeAverages& a : s.orifice) samples.push_back(a.samples);
        write_array(orifice, "samples", {n}, samples);

        const hdf5::Handle bottom =
            hdf5::handle(H5Gcreate2(file, "bottom", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), "create group bottom");
        write_array(bottom, "rods", {n}, s.bottom_rods);
        write_array(bottom, "angle_sum", {n}, s.bottom_sum);
        write_array(bottom, "angle_sum2", {n}, s.bottom_sum2);

        const hdf5::Handle aeff =
            hdf5::handle(H5Gcreate2(file, "aeff", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), "create group aeff");
        write_attribute(aeff, "central_diameter", o.aeff.central_diameter);
        write_attribute(aeff, "z_over_d_min", o.aeff.z_over_d_min);
        write_attribute(aeff, "z_over_d_max", o.aeff.z_over_d_max);
        write_attribute(aeff, "bins", static_cast<double>(o.aeff.bins));
        const hsize_t pairs = s.aeff.size(), bins = static_cast<hsize_t>(o.aeff.bins);
        write_array(aeff, "pair_begin", {pairs}, s.pair_begin);
        write_array(aeff, "pair_end", {pairs}, s.pair_end);
        std::vector<double> sum, sum2;
        std::vector<std::int64_t> count;
        for (const AccelerationBins& b : s.aeff) {
            sum.insert(sum.end(), b.sum.begin(), b.sum.end());
            sum2.insert(sum2.end(), b.sum2.begin(), b.sum2.end());
            count.insert(count.end(), b.count.begin(), b.count.end());
        }
        write_array(aeff, "sum", {pairs, bins}, sum);
        write_array(aeff, "sum2", {pairs, bins}, sum2);
        write_array(aeff, "count", {pairs, bins}, count);

        const hdf5::Handle fields =
            hdf5::handle(H5Gcreate2(file, "fields", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), "create group fields");
        write_array(fields, "centres", {static_cast<hsize_t>(s.field_centres.size())}, s.field_centres);
        write_attribute(fields, "half_width", o.fields.half_width);
        hdf5::flush(file, "write " + tmp.string());
    }
    std::filesystem::rename(tmp, path);
}

InRunSeries read_in_run_series(const std::filesystem::path& path) {
    const hdf5::Handle file =
        hdf5::handle(H5Fopen(path.string().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), "open " + path.string());
    if (read_text(file, "format") != kFormat)
        throw std::runtime_error("'" + path.string() + "' is not a " + std::string(kFormat) + " file");
    InRunSeries s;
    InRunOptions& o = s.options;
    o.interval = read_number(file, "interval");
    o.d_star = read_number(file, "d_star");
    o.radius = read_number(file, "radius");
    o.half_axis = read_number(file, "half_axis");
    o.region.diameter = read_number(file, "orifice_diameter");
    o.region.height = read_number(file, "orifice_height");
    o.aeff.orifice_diameter = o.region.diameter;

    const hdf5::Handle orifice = hdf5::handle(H5Gopen2(file, "orifice", H5P_DEFAULT), "open group orifice");
    const std::size_t n = length_of(orifice, "time");
    s.time = read_array<double>(orifice, "time", n);
    s.orifice.resize(n);
    for (const OrificeQuantity& c : kOrificeQuantities) {
        const std::vector<double> v = read_array<double>(orifice, c.name, n);
        for (std::size_t k = 0; k < n; ++k) s.orifice[k].*c.member = v[k];
    }
    const std::vector<std::int64_t> samples = read_array<std::int64_t>(orifice, "samples", n);
    for (std::size_t k = 0; k < n; ++k) s.orifice[k].samples = static_cast<int>(samples[k]);
    const hdf5::Handle bottom = hdf5::handle(H5Gopen2(file, "bottom", H5P_DEFAULT), "open group bottom");
    s.bottom_rods = read_array<std::int64_t>(bottom, "rods", n);
    s.bottom_sum = read_array<double>(bottom, "angle_sum", n);
    s.bottom_sum2 = read_array<double>(bottom, "angle_sum2", n);

    const hdf5::Handle aeff = hdf5::handle(H5Gopen2(file, "aeff", H5P_DEFAULT), "open group aeff");
    o.aeff.central_diameter = read_number(aeff, "central_diameter");
    o.aeff.z_over_d_min = read_number(aeff, "z_over_d_min");
    o.aeff.z_over_d_max = read_number(aeff, "z_over_d_max");
    const double bins = read_number(aeff, "bins");
    if (!(bins >= 1 && bins <= 1e6)) throw std::runtime_error("'" + path.string() + "': aeff bins out of range");
    o.aeff.bins = static_cast<int>(bins);
    const std::size_t pairs = length_of(aeff, "pair_begin");
    s.pair_begin = read_array<double>(aeff, "pair_begin", pairs);
    s.pair_end = read_array<double>(aeff, "pair_end", pairs);
    const std::size_t cells = pairs * static_cast<std::size_t>(o.aeff.bins);
    const std::vector<double> sum = read_array<double>(aeff, "sum", cells);
    const std::vector<double> sum2 = read_array<double>(aeff, "sum2", cells);
    const std::vector<std::int64_t> count = read_array<std::int64_t>(aeff, "count", cells);
    for (std::size_t p = 0; p < pairs; ++p) {
        AccelerationBins b(o.aeff.bins);
        for (int k = 0; k < o.aeff.bins; ++k) {
            const std::size_t at = p * static_cast<std::size_t>(o.aeff.bins) + static_cast<std::size_t>(k);
            b.sum[k] = sum[at];
            b.sum2[k] = sum2[at];
            b.count[k] = static_cast<long>(count[at]);
        }
        s.aeff.push_back(std::move(b));
    }
    const hdf5::Handle fields = hdf5::handle(H5Gopen2(file, "fields", H5P_DEFAULT), "open group fields");
    s.field_centres = read_array<double>(fields, "centres", length_of(fields, "centres"));
    o.fields.half_width = read_number(fields, "half_width");
    return s;
}

}  // namespace silo::analysis
