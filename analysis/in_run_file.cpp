// analysis.h5, the in-run analyses of one run (in_run_analysis.hpp; layout in
// docs/analysis-in-run.md). Written once at the end of the run, atomically (temporary file, then
// rename), so that a reader never meets half of one.
#include <hdf5.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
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
using hdf5::read_series;
using hdf5::write_array;
using hdf5::write_attribute;

// A short fixed-length text attribute, as the writer stores the format's name (a longer one, an
// array, or a variable-length string is not this file's).
std::string read_text(hid_t loc, const char* name) {
    const std::string what = hdf5::where(loc, "attribute", name);
    if (H5Aexists(loc, name) <= 0) throw std::runtime_error(what + " is missing");
    const hdf5::Handle attr = silo::hdf5::owned(H5Aopen(loc, name, H5P_DEFAULT), what + " cannot be opened");
    const hdf5::Handle type(H5Aget_type(attr));
    const hdf5::Handle space(H5Aget_space(attr));
    const std::size_t size = type.valid() ? H5Tget_size(type) : 0;
    if (!space.valid() || H5Sget_simple_extent_npoints(space) != 1 || H5Tget_class(type) != H5T_STRING ||
        H5Tis_variable_str(type) != 0 || size == 0 || size > 4096)
        throw std::runtime_error(what + " is not one short text");
    std::string out(size, '\0');
    if (H5Aread(attr, type, out.data()) < 0) throw std::runtime_error(what + " cannot be read");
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

namespace {

// Counts stored as 64-bit integers that the series keeps as int or long: never negative, and
// small enough to narrow.
void require_counts(hid_t loc, const std::string& name, const std::vector<std::int64_t>& values) {
    for (std::size_t k = 0; k < values.size(); ++k)
        if (values[k] < 0 || values[k] > std::numeric_limits<int>::max())
            throw std::runtime_error(hdf5::where(loc, "dataset", name) + " holds " + std::to_string(values[k]) +
                                     " at " + std::to_string(k) + ", expected a count in [0, 2^31)");
}

// The options the analyses ran with (finite numbers, checked by read_number).
InRunOptions read_options(hid_t file, hid_t aeff, hid_t fields) {
    InRunOptions o;
    o.interval = read_number(file, "interval");
    o.d_star = read_number(file, "d_star");
    o.radius = read_number(file, "radius");
    o.half_axis = read_number(file, "half_axis");
    o.region.diameter = read_number(file, "orifice_diameter");
    o.region.height = read_number(file, "orifice_height");
    o.aeff.orifice_diameter = o.region.diameter;
    o.aeff.central_diameter = read_number(aeff, "central_diameter");
    o.aeff.z_over_d_min = read_number(aeff, "z_over_d_min");
    o.aeff.z_over_d_max = read_number(aeff, "z_over_d_max");
    const double bins = read_number(aeff, "bins");
    if (!(bins >= 1 && bins <= 1e6) || bins != std::floor(bins))
        throw std::runtime_error(hdf5::where(aeff, "attribute", "bins") + " is " + std::to_string(bins) +
                                 ", expected a whole number in [1, 10^6]");
    o.aeff.bins = static_cast<int>(bins);
    o.fields.half_width = read_number(fields, "half_width");
    return o;
}

// The orifice series and the bottom's, one row per sample time (finite and in order).
void read_samples(hid_t file, InRunSeries& s) {
    const hdf5::Handle orifice = hdf5::open_group(file, "orifice");
    s.time = read_series<double>(orifice, "time");
    hdf5::require_finite(orifice, "time", s.time);
    for (std::size_t k = 1; k < s.time.size(); ++k)
        if (s.time[k] < s.time[k - 1])
            throw std::runtime_error(hdf5::where(orifice, "dataset", "time") + " goes back in time at " +
                                     std::to_string(k) + ", expected times in order");
    const hsize_t n = s.time.size();
    s.orifice.resize(n);
    for (const OrificeQuantity& c : kOrificeQuantities) {
        const std::vector<double> v = read_array<double>(orifice, c.name, {n});
        for (std::size_t k = 0; k < n; ++k) s.orifice[k].*c.member = v[k];
    }
    const std::vector<std::int64_t> samples = read_array<std::int64_t>(orifice, "samples", {n});
    require_counts(orifice, "samples", samples);
    for (std::size_t k = 0; k < n; ++k) s.orifice[k].samples = static_cast<int>(samples[k]);
    const hdf5::Handle bottom = hdf5::open_group(file, "bottom");
    s.bottom_rods = read_array<std::int64_t>(bottom, "rods", {n});
    require_counts(bottom, "rods", s.bottom_rods);
    s.bottom_sum = read_array<double>(bottom, "angle_sum", {n});
    s.bottom_sum2 = read_array<double>(bottom, "angle_sum2", {n});
}

// The acceleration profiles: one row of bins per pair of sample times.
void read_aeff(hid_t aeff, InRunSeries& s) {
    s.pair_begin = read_series<double>(aeff, "pair_begin");
    const hsize_t pairs = s.pair_begin.size(), bins = static_cast<hsize_t>(s.options.aeff.bins);
    s.pair_end = read_array<double>(aeff, "pair_end", {pairs});
    hdf5::require_finite(aeff, "pair_begin", s.pair_begin);
    hdf5::require_finite(aeff, "pair_end", s.pair_end);
    const std::vector<double> sum = read_array<double>(aeff, "sum", {pairs, bins});
    const std::vector<double> sum2 = read_array<double>(aeff, "sum2", {pairs, bins});
    const std::vector<std::int64_t> count = read_array<std::int64_t>(aeff, "count", {pairs, bins});
    for (std::size_t p = 0; p < pairs; ++p) {
        AccelerationBins b(s.options.aeff.bins);
        for (std::size_t k = 0; k < bins; ++k) {
            const std::size_t at = p * bins + k;
            b.sum[k] = sum[at];
            b.sum2[k] = sum2[at];
            b.count[k] = static_cast<long>(count[at]);
        }
        s.aeff.push_back(std::move(b));
    }
}

}  // namespace

InRunSeries read_in_run_series(const std::filesystem::path& path) {
    const hdf5::QuietErrors quiet;
    if (!std::filesystem::is_regular_file(path)) throw std::runtime_error(path.string() + " is not a file");
    const hdf5::Handle file = silo::hdf5::owned(H5Fopen(path.string().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT),
                                                path.string() + " cannot be opened as HDF5 (damaged or truncated)");
    if (read_text(file, "format") != kFormat)
        throw std::runtime_error("'" + path.string() + "' is not a " + std::string(kFormat) + " file");
    const hdf5::Handle aeff = hdf5::open_group(file, "aeff");
    const hdf5::Handle fields = hdf5::open_group(file, "fields");
    InRunSeries s;
    s.options = read_options(file, aeff, fields);
    read_samples(file, s);
    read_aeff(aeff, s);
    s.field_centres = read_series<double>(fields, "centres");
    hdf5::require_finite(fields, "centres", s.field_centres);
    return s;
}

}  // namespace silo::analysis
