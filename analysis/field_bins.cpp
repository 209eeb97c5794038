// The time-binned field sums: see field_bins.hpp.
#include "analysis/field_bins.hpp"

#include <hdf5.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "analysis/hdf5_helpers.hpp"

namespace silo::analysis {

namespace {

constexpr const char* kFormat = "silo time-binned field sums, version 1";

// The vectors and tensors as flat doubles, node after node.
template <class M>
std::vector<double> flat(const std::vector<M>& v) {
    std::vector<double> out;
    out.reserve(v.size() * M::SizeAtCompileTime);
    for (const M& m : v)
        for (int k = 0; k < M::SizeAtCompileTime; ++k) out.push_back(m.data()[k]);
    return out;
}

template <class M>
void unflat(const std::vector<double>& d, std::vector<M>& v, std::size_t offset = 0) {
    for (std::size_t n = 0; n < v.size(); ++n)
        for (int k = 0; k < M::SizeAtCompileTime; ++k) v[n].data()[k] = d[offset + n * M::SizeAtCompileTime + k];
}

}  // namespace

FieldBins::FieldBins(const CgOptions& options, double width, int max_bins)
    : options_(options), width_(width), max_bins_(max_bins) {
    if (!(width > 0) || !std::isfinite(width) || max_bins < 1)
        throw std::invalid_argument("FieldBins: the width must be > 0 and there must be at least one bin");
    make_empty_fields(options_);  // checks the grid now
}

void FieldBins::add(double time, const CgFields& fields) {
    const double k = bin_of(time);
    if (!(k >= 0) || k >= max_bins_) {
        overflowed_ = true;
        return;
    }
    const int bin = static_cast<int>(k);
    auto it = bins_.find(bin);
    if (it == bins_.end()) it = bins_.emplace(bin, CgAverager(options_)).first;
    it->second.add(fields);
}

CgAverager FieldBins::take(int k) {
    const auto it = bins_.find(k);
    if (it == bins_.end()) throw std::logic_error("FieldBins::take: no bin " + std::to_string(k));
    CgAverager sums = std::move(it->second);
    bins_.erase(it);
    return sums;
}

void FieldBins::put(int k, CgAverager sums) {
    if (k < 0 || k >= max_bins_ || bins_.count(k) || sums.sums().grid != options_.grid)
        throw std::logic_error("FieldBins::put: bin " + std::to_string(k) +
                               " is out of range, held or of another grid");
    bins_.emplace(k, std::move(sums));
}

std::optional<CgAverager> FieldBins::window(double t_begin, double t_end) const {
    std::optional<CgAverager> sum;
    for (const auto& [k, bin] : bins_) {
        if (k * width_ < t_begin - kBinEdgeSlack || (k + 1) * width_ > t_end + kBinEdgeSlack) continue;
        if (!sum) sum.emplace(options_);
        sum->merge(bin);
    }
    if (sum && sum->count() == 0) sum.reset();
    return sum;
}

std::vector<std::pair<double, CgFields>> FieldBins::evenly_spread(int count, double half_width) const {
    std::vector<std::pair<double, CgFields>> out;
    if (bins_.empty() || count < 1) return out;
    const int lo = bins_.begin()->first, hi = bins_.rbegin()->first;  // first and last bin with instants
    const int span = hi - lo + 1;
    const int per_frame = std::max(1, static_cast<int>(std::lround(2 * half_width / width_)));
    std::vector<int> starts;
    if (count == 1 || span <= per_frame) {
        starts.push_back(lo);
    } else {
        for (int k = 0; k < count; ++k)
            starts.push_back(lo + static_cast<int>(std::lround(static_cast<double>(k) * (span - per_frame) / (count - 1))));
        starts.erase(std::unique(starts.begin(), starts.end()), starts.end());
    }
    for (const int s : starts) {
        const int e = std::min(s + per_frame, hi + 1);  // one past the frame's last bin
        CgAverager sum(options_);
        for (auto it = bins_.lower_bound(s); it != bins_.end() && it->first < e; ++it) sum.merge(it->second);
        if (sum.count() > 0) out.emplace_back(0.5 * (s + e) * width_, sum.result());
    }
    return out;
}

void FieldBins::save(ByteWriter& w) const {
    w.pod(width_);
    w.pod(max_bins_);
    const std::uint8_t overflowed = overflowed_ ? 1 : 0;
    w.pod(overflowed);
    w.pod(static_cast<std::uint32_t>(bins_.size()));
    for (const auto& [k, bin] : bins_) {
        w.pod(static_cast<std::int32_t>(k));
        put_field_sums(w, bin);
    }
}

void FieldBins::restore(ByteReader& r, SumsLayout layout) {
    double width = 0.0;
    int max_bins = 0;
    std::uint8_t overflowed = 0;
    std::uint32_t n = 0;
    r.pod(width);
    r.pod(max_bins);
    r.pod(overflowed);
    if (width != width_ || max_bins != max_bins_) r.fail("holds field bins of another width or count");
    r.pod(n);
    if (n > static_cast<std::uint32_t>(max_bins_)) r.fail("holds more field bins than allowed");
    std::map<int, CgAverager> bins;
    for (std::uint32_t i = 0; i < n; ++i) {
        std::int32_t k = 0;
        r.pod(k);
        if (k < 0 || k >= max_bins_ || bins.count(k)) r.fail("holds a field bin out of range");
        CgAverager a(options_);
        get_field_sums(r, a, layout);
        bins.emplace(k, std::move(a));
    }
    bins_ = std::move(bins);
    overflowed_ = overflowed != 0;
}

void FieldBins::write(const std::filesystem::path& path) const {
    const std::filesystem::path tmp = path.string() + ".tmp";
    const CgGrid& g = options_.grid;
    const hsize_t nodes = static_cast<hsize_t>(g.size()), n = bins_.size();
    {
        const hdf5::Handle file = hdf5::handle(H5Fcreate(tmp.string().c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT),
                                               "create " + tmp.string());
        hdf5::write_attribute(file, "format", std::string(kFormat));
        hdf5::write_attribute(file, "bin_width", width_);
        hdf5::write_attribute(file, "max_bins", static_cast<long>(max_bins_));
        hdf5::write_attribute(file, "overflowed", static_cast<long>(overflowed_ ? 1 : 0));
        hdf5::write_attribute(file, "kernel_width", options_.kernel_width());
        hdf5::write_attribute(file, "cutoff", options_.cutoff_distance());
        hdf5::write_attribute(file, "nr", static_cast<long>(g.nr));
        hdf5::write_attribute(file, "nz", static_cast<long>(g.nz));
        hdf5::write_attribute(file, "r_max", g.r_max);
        hdf5::write_attribute(file, "z_min", g.z_min);
        hdf5::write_attribute(file, "z_max", g.z_max);
        std::vector<std::int64_t> index, count;
        std::vector<double> time_sum, first, last, nd, pf, rho, p, m, o, c;
        for (const auto& [k, bin] : bins_) {
            const CgFields& f = bin.sums();
            index.push_back(k);
            count.push_back(f.snapshot_count);
            time_sum.push_back(bin.time_sum());
            first.push_back(f.time_first);
            last.push_back(f.time_last);
            nd.insert(nd.end(), f.number_density.begin(), f.number_density.end());
            pf.insert(pf.end(), f.packing_fraction.begin(), f.packing_fraction.end());
            rho.insert(rho.end(), f.density.begin(), f.density.end());
            for (const auto& [to, from] : {std::pair{&p, flat(f.momentum)}, std::pair{&m, flat(f.momentum_flux)},
                                           std::pair{&o, flat(f.orientation_sum)}, std::pair{&c, flat(f.contact_stress)}})
                to->insert(to->end(), from.begin(), from.end());
        }
        hdf5::write_array(file, "index", {n}, index);
        hdf5::write_array(file, "snapshot_count", {n}, count);
        hdf5::write_array(file, "time_sum", {n}, time_sum);
        hdf5::write_array(file, "time_first", {n}, first);
        hdf5::write_array(file, "time_last", {n}, last);
        hdf5::write_array(file, "number_density", {n, nodes}, nd);
        hdf5::write_array(file, "packing_fraction", {n, nodes}, pf);
        hdf5::write_array(file, "density", {n, nodes}, rho);
        hdf5::write_array(file, "momentum", {n, nodes, 3}, p);
        hdf5::write_array(file, "momentum_flux", {n, nodes, 9}, m);
        hdf5::write_array(file, "orientation_sum", {n, nodes, 9}, o);
        hdf5::write_array(file, "contact_stress", {n, nodes, 9}, c);
        hdf5::flush(file, "write " + tmp.string());
    }
    std::filesystem::rename(tmp, path);
}

namespace {

// The attribute `name`: a count in [1, 2^20] (a grid's nodes, bins) or a length > 0.
double read_attribute(hid_t file, const char* name, bool count) {
    const double v = hdf5::read_number(file, name);
    if (count ? !(v >= 1 && v <= 1 << 20) || v != std::floor(v) : !(v > 0)) {
        char text[40];
        std::snprintf(text, sizeof text, " is %g, expected ", v);
        throw std::runtime_error(hdf5::where(file, "attribute", name) + text +
                                 (count ? "a whole number in [1, 2^20]" : "a length > 0"));
    }
    return v;
}
double read_count(hid_t file, const char* name) { return read_attribute(file, name, true); }
double read_length(hid_t file, const char* name) { return read_attribute(file, name, false); }

// The coarse-graining options the bins were summed with: counts in [1, 2^20], lengths finite
// (read_number) and of a sound sign, a grid of at most 2^24 nodes.
CgOptions read_cg_options(hid_t file, const std::string& path) {
    CgOptions options;
    options.width = read_length(file, "kernel_width");
    options.cutoff = read_length(file, "cutoff");
    options.grid.nr = static_cast<int>(read_count(file, "nr"));
    options.grid.nz = static_cast<int>(read_count(file, "nz"));
    options.grid.r_max = read_length(file, "r_max");
    options.grid.z_min = hdf5::read_number(file, "z_min");
    options.grid.z_max = hdf5::read_number(file, "z_max");
    if (!(options.grid.z_max > options.grid.z_min))
        throw std::runtime_error(path + ": attributes z_min and z_max are not an interval (z_max must exceed z_min)");
    if (static_cast<long long>(options.grid.nr) * options.grid.nz > (1LL << 24))
        throw std::runtime_error(path + ": a grid of more nodes than a field map has");
    options.d_star = 2 * options.width;
    return options;
}

}  // namespace

FieldBins FieldBins::read(const std::filesystem::path& path) {
    const hdf5::QuietErrors quiet;
    if (!std::filesystem::is_regular_file(path)) throw std::runtime_error(path.string() + " is not a file");
    const hdf5::Handle file = silo::hdf5::owned(H5Fopen(path.string().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT),
                                                path.string() + " cannot be opened as HDF5 (damaged or truncated)");
    const CgOptions options = read_cg_options(file, path.string());
    FieldBins bins(options, read_length(file, "bin_width"), static_cast<int>(read_count(file, "max_bins")));
    bins.overflowed_ = hdf5::read_number(file, "overflowed") != 0;
    const hsize_t nodes = static_cast<hsize_t>(options.grid.size());
    const std::size_t n = hdf5::series_length(file, "index", false, sizeof(std::int64_t));
    if (n > static_cast<std::size_t>(bins.max_bins_))
        throw std::runtime_error(path.string() + ": more bins than max_bins");
    // A file can declare datasets far larger than itself (chunks never written read as zeros):
    // bound the memory of the sums before any is read. A paper-sized map (40 x 120 nodes) keeps
    // its most bins (1000) in a twelfth of this.
    constexpr double kValuesPerNode = 33;  // 3 scalars, a vector and three tensors
    constexpr double kMaxValues = 1 << 28;  // 2 GiB of doubles
    const double values = static_cast<double>(n) * static_cast<double>(nodes) * kValuesPerNode;
    if (values > kMaxValues) {
        char why[200];
        std::snprintf(why, sizeof why, ": %zu bins of %llu nodes would take %.3g GB of memory (at most %.3g GB)", n,
                      static_cast<unsigned long long>(nodes), values * 8 / 1e9, kMaxValues * 8 / 1e9);
        throw std::runtime_error(path.string() + why);
    }
    const hsize_t rows = n;
    const auto index = hdf5::read_array<std::int64_t>(file, "index", {rows});
    const auto snapshots = hdf5::read_array<std::int64_t>(file, "snapshot_count", {rows});
    const auto time_sum = hdf5::read_array<double>(file, "time_sum", {rows});
    const auto first = hdf5::read_array<double>(file, "time_first", {rows});
    const auto last = hdf5::read_array<double>(file, "time_last", {rows});
    for (const auto& [name, times] : {std::pair{"time_sum", &time_sum}, {"time_first", &first}, {"time_last", &last}})
        hdf5::require_finite(file, name, *times);
    const auto nd = hdf5::read_array<double>(file, "number_density", {rows, nodes});
    const auto pf = hdf5::read_array<double>(file, "packing_fraction", {rows, nodes});
    const auto rho = hdf5::read_array<double>(file, "density", {rows, nodes});
    const auto p = hdf5::read_array<double>(file, "momentum", {rows, nodes, 3});
    const auto m = hdf5::read_array<double>(file, "momentum_flux", {rows, nodes, 9});
    const auto o = hdf5::read_array<double>(file, "orientation_sum", {rows, nodes, 9});
    const auto c = hdf5::read_array<double>(file, "contact_stress", {rows, nodes, 9});
    for (std::size_t b = 0; b < n; ++b) {
        if (index[b] < 0 || index[b] >= bins.max_bins_ || bins.bins_.count(static_cast<int>(index[b])) ||
            snapshots[b] < 1 || snapshots[b] > (1 << 30))
            throw std::runtime_error(path.string() + ": bin " + std::to_string(b) + " is out of range");
        CgAverager a(options);
        CgFields f = a.sums();
        f.snapshot_count = static_cast<int>(snapshots[b]);
        f.time_first = first[b];
        f.time_last = last[b];
        const std::size_t at = b * nodes;
        std::copy_n(nd.begin() + at, nodes, f.number_density.begin());
        std::copy_n(pf.begin() + at, nodes, f.packing_fraction.begin());
        std::copy_n(rho.begin() + at, nodes, f.density.begin());
        unflat(p, f.momentum, at * 3);
        unflat(m, f.momentum_flux, at * 9);
        unflat(o, f.orientation_sum, at * 9);
        unflat(c, f.contact_stress, at * 9);
        a.restore(std::move(f), time_sum[b]);
        bins.bins_.emplace(static_cast<int>(index[b]), std::move(a));
    }
    return bins;
}

}  // namespace silo::analysis
