// The in-run analyses: see in_run_analysis.hpp.
#include "analysis/in_run_analysis.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "analysis/cg_output.hpp"
#include "engine/io/byte_stream.hpp"

namespace silo::analysis {

namespace {

// 2: the options and the state of version 1, then the field bins. A state of version 1 (written
// before the bins existed) still restores, into an analysis whose bins are then incomplete.
constexpr std::uint32_t kStateVersion = 2;

const InRunOptions& checked(const InRunOptions& o) {
    if (!(o.interval > 0.0) || !(o.d_star > 0.0))
        throw std::invalid_argument("InRunOptions: interval and d_star must be > 0");
    return o;
}

// The options as bytes: a saved state is only restored into an analysis with the same ones.
void put_options(ByteWriter& w, const InRunOptions& o, std::uint32_t version) {
    w.pod(o.interval);
    w.pod(o.d_star);
    w.pod(o.radius);
    w.pod(o.half_axis);
    w.pod(o.region.diameter);
    w.pod(o.region.height);
    w.pod(o.aeff.orifice_diameter);
    w.pod(o.aeff.central_diameter);
    w.pod(o.aeff.z_over_d_min);
    w.pod(o.aeff.z_over_d_max);
    w.pod(o.aeff.bins);
    w.vec(o.fields.times);
    w.pod(o.fields.half_width);
    w.pod(o.fields.nr);
    w.pod(o.fields.nz);
    w.pod(o.fields.silo_diameter);
    if (version < 2) return;
    w.pod(o.fields.bin_width);
    w.pod(o.fields.max_bins);
    w.pod(o.fields.frames);
}

// Column by column: the structs have padding, whose bytes would make equal states differ.
void put_orifice(ByteWriter& w, const std::vector<OrificeAverages>& rows) {
    for (const OrificeQuantity& q : kOrificeQuantities) {
        std::vector<double> column;
        for (const OrificeAverages& a : rows) column.push_back(a.*q.member);
        w.vec(column);
    }
    std::vector<std::int32_t> samples;
    for (const OrificeAverages& a : rows) samples.push_back(a.samples);
    w.vec(samples);
}

void get_orifice(ByteReader& r, std::vector<OrificeAverages>& rows, std::size_t n) {
    rows.assign(n, OrificeAverages{});
    for (const OrificeQuantity& q : kOrificeQuantities) {
        std::vector<double> column;
        r.vec(column);
        if (column.size() != n) r.fail("holds an inconsistent in-run analysis state");
        for (std::size_t k = 0; k < n; ++k) rows[k].*q.member = column[k];
    }
    std::vector<std::int32_t> samples;
    r.vec(samples);
    if (samples.size() != n) r.fail("holds an inconsistent in-run analysis state");
    for (std::size_t k = 0; k < n; ++k) rows[k].samples = samples[k];
}

void put_grains(ByteWriter& w, const std::vector<CentralGrain>& grains) {
    std::vector<std::int64_t> id;
    std::vector<std::int32_t> bin;
    std::vector<double> v_z;
    for (const CentralGrain& g : grains) {
        id.push_back(g.id);
        bin.push_back(g.bin);
        v_z.push_back(g.v_z);
    }
    w.vec(id);
    w.vec(bin);
    w.vec(v_z);
}

void get_grains(ByteReader& r, std::vector<CentralGrain>& grains, int bins) {
    std::vector<std::int64_t> id;
    std::vector<std::int32_t> bin;
    std::vector<double> v_z;
    r.vec(id);
    r.vec(bin);
    r.vec(v_z);
    if (bin.size() != id.size() || v_z.size() != id.size()) r.fail("holds an inconsistent in-run analysis state");
    grains.clear();
    for (std::size_t k = 0; k < id.size(); ++k) {
        if (bin[k] < 0 || bin[k] >= bins) r.fail("holds an a_eff bin out of range");
        grains.push_back({static_cast<long>(id[k]), bin[k], v_z[k]});
    }
}

}  // namespace

InRunAnalysis::InRunAnalysis(const InRunOptions& options)
    : options_(checked(options)), grain_(orifice_cg_options(options.d_star, options.region)) {
    series_.options = options_;
    central_grains(CgSnapshot{}, options_.aeff);  // checks the a_eff options now, not at the first pair
}

void InRunAnalysis::add_instant(const CgSnapshot& state, std::span<const LeavingGrain> exits) {
    if (!series_.time.empty() && !(state.time > series_.time.back()))
        throw std::invalid_argument("in-run analysis: instants must increase");
    grain_(state, fields_);
    const OrificeAverages averages = orifice_average(fields_, options_.region);
    if (!series_.time.empty()) {
        AccelerationBins bins(options_.aeff.bins);
        add_accelerations(previous_, series_.time.back(), state, exits, bins);
        series_.pair_begin.push_back(series_.time.back());
        series_.pair_end.push_back(state.time);
        series_.aeff.push_back(std::move(bins));
    }
    series_.time.push_back(state.time);
    series_.orifice.push_back(averages);
    previous_ = central_grains(state, options_.aeff);
    BottomLayerOptions bottom;
    bottom.radius = options_.radius;
    bottom.half_axis = options_.half_axis;
    bottom.orifice_diameter = options_.region.diameter;
    BottomAlignmentSums rods(bottom);
    rods.add(state.particles);
    series_.bottom_rods.push_back(rods.count());
    series_.bottom_sum.push_back(rods.sum());
    series_.bottom_sum2.push_back(rods.sum_of_squares());

    const InRunFieldOptions& f = options_.fields;
    // The bins need the maps' grid, that is the silo's diameter (an analysis of the orifice alone
    // has none).
    const bool binned = f.bin_width > 0 && f.silo_diameter > 0;
    if (f.times.empty() && !binned) return;
    if (!column_top_) {
        double top = 0.0;  // as the snapshot path takes it from the first snapshot
        for (const CgParticle& p : state.particles) top = std::max(top, p.x.z());
        start_fields(top);
    }
    std::vector<std::size_t> windows;
    for (std::size_t w = 0; w < f.times.size(); ++w)
        if (in_field_window(state.time, f.times[w], f.half_width, f.times.size() == 1)) windows.push_back(w);
    if (windows.empty() && !field_bins_) return;
    (*field_grain_)(state, field_work_);
    for (const std::size_t w : windows) field_sums_[w].add(field_work_);
    if (field_bins_) field_bins_->add(state.time, field_work_);
}

void InRunAnalysis::start_fields(double column_top) {
    const InRunFieldOptions& f = options_.fields;
    const CgOptions cg =
        column_cg_options(options_.d_star, f.silo_diameter, column_top, options_.half_axis, options_.radius, f.nr, f.nz);
    column_top_ = column_top;
    field_grain_.emplace(cg);
    field_sums_.assign(f.times.size(), CgAverager(cg));
    if (f.bin_width > 0 && f.silo_diameter > 0 && !bins_incomplete_) field_bins_.emplace(cg, f.bin_width, f.max_bins);
}

std::vector<FieldFrame> InRunAnalysis::field_frames() const {
    std::vector<FieldFrame> out;
    for (std::size_t w = 0; w < field_sums_.size(); ++w)
        if (field_sums_[w].count() > 0) out.push_back({options_.fields.times[w], field_sums_[w].result()});
    if (options_.fields.times.empty() && field_bins_)
        for (auto& [centre, fields] : field_bins_->evenly_spread(options_.fields.frames, options_.fields.half_width))
            out.push_back({centre, std::move(fields)});
    return out;
}

void InRunAnalysis::write_outputs(const std::filesystem::path& dir) const {
    InRunSeries series = series_;
    const std::vector<FieldFrame> frames = field_frames();
    if (!frames.empty()) {
        std::vector<CgFields> fields;
        for (const FieldFrame& f : frames) {
            series.field_centres.push_back(f.centre);
            fields.push_back(f.fields);
        }
        write_cg_fields(dir / "cg_fields.h5", fields);
    }
    if (field_bins_ && !field_bins_->empty()) field_bins_->write(dir / kFieldBinsFile);
    write_in_run_series(dir / "analysis.h5", series);
}

std::string InRunAnalysis::save_state() const {
    ByteWriter w;
    w.pod(kStateVersion);
    put_options(w, options_, kStateVersion);
    w.vec(series_.time);
    put_orifice(w, series_.orifice);
    w.vec(series_.pair_begin);
    w.vec(series_.pair_end);
    w.vec(series_.bottom_rods);
    w.vec(series_.bottom_sum);
    w.vec(series_.bottom_sum2);
    for (const AccelerationBins& b : series_.aeff) {
        w.vec(b.sum);
        w.vec(b.sum2);
        w.vec(b.count);
    }
    put_grains(w, previous_);
    const std::uint8_t fields = column_top_ ? 1 : 0;
    w.pod(fields);
    if (column_top_) {
        w.pod(*column_top_);
        for (const CgAverager& a : field_sums_) put_field_sums(w, a);
    }
    const std::uint8_t bins = field_bins_ ? 1 : bins_incomplete_ ? 2 : 0;
    w.pod(bins);
    if (field_bins_) field_bins_->save(w);
    return std::string(w.buf.begin(), w.buf.end());
}

void InRunAnalysis::restore_state(const std::string& bytes) {
    ByteReader r(bytes.data(), 0, bytes.size(), "(in-run analysis state)");
    std::uint32_t version = 0;
    r.pod(version);
    if (version != kStateVersion && version != 1) r.fail("holds an in-run analysis state of another version");
    ByteWriter mine;
    put_options(mine, options_, version);
    std::vector<char> theirs(mine.buf.size());
    for (char& c : theirs) r.pod(c);
    if (theirs != mine.buf) r.fail("holds an in-run analysis made with other options");
    InRunSeries s;
    s.options = options_;
    r.vec(s.time);
    get_orifice(r, s.orifice, s.time.size());
    r.vec(s.pair_begin);
    r.vec(s.pair_end);
    r.vec(s.bottom_rods);
    r.vec(s.bottom_sum);
    r.vec(s.bottom_sum2);
    if (s.bottom_rods.size() != s.time.size() || s.bottom_sum.size() != s.time.size() ||
        s.bottom_sum2.size() != s.time.size())
        r.fail("holds an inconsistent in-run analysis state");
    s.aeff.resize(s.pair_begin.size());
    for (AccelerationBins& b : s.aeff) {
        r.vec(b.sum);
        r.vec(b.sum2);
        r.vec(b.count);
        if (b.count.size() != static_cast<std::size_t>(options_.aeff.bins)) r.fail("holds a_eff sums of another size");
    }
    std::vector<CentralGrain> previous;
    get_grains(r, previous, options_.aeff.bins);
    std::uint8_t fields = 0;
    r.pod(fields);
    column_top_.reset();
    field_grain_.reset();
    field_sums_.clear();
    field_bins_.reset();
    // Version 1 had no bins: those of the instants before the checkpoint are lost for good.
    bins_incomplete_ = version < 2 && !s.time.empty();
    if (fields) {
        double top = 0.0;
        r.pod(top);
        start_fields(top);
        for (CgAverager& a : field_sums_) get_field_sums(r, a);
    }
    if (version >= 2) {
        std::uint8_t bins = 0;
        r.pod(bins);
        if (bins > 2 || (bins == 1) != field_bins_.has_value()) r.fail("holds field bins that do not fit its fields");
        if (bins == 1) field_bins_->restore(r);
        if (bins == 2) field_bins_.reset(), bins_incomplete_ = true;
    }
    if (!r.at_end() || s.pair_end.size() != s.pair_begin.size())
        r.fail("holds an inconsistent in-run analysis state");
    series_ = std::move(s);
    previous_ = std::move(previous);
}

// ---------------------------------------------------------------------------------------------
// Windows

namespace {

// Mean and block error of values in their order.
WindowMean block_mean(const std::vector<double>& values, int blocks) {
    WindowMean m;
    const std::size_t n = values.size();
    if (n == 0) return m;
    for (const double x : values) m.mean += x;
    m.mean /= static_cast<double>(n);
    const std::size_t b = std::min<std::size_t>(static_cast<std::size_t>(std::max(blocks, 1)), n);
    std::vector<double> means(b, 0.0);
    for (std::size_t k = 0; k < b; ++k) {
        const std::size_t lo = k * n / b, hi = (k + 1) * n / b;
        for (std::size_t i = lo; i < hi; ++i) means[k] += values[i];
        means[k] /= static_cast<double>(hi - lo);
    }
    m.blocks = static_cast<int>(b);
    if (b < 2) return m;
    double grand = 0.0;
    for (const double x : means) grand += x;
    grand /= static_cast<double>(b);
    double ss = 0.0;
    for (const double x : means) ss += (x - grand) * (x - grand);
    m.error = std::sqrt(ss / static_cast<double>(b - 1) / static_cast<double>(b));
    return m;
}

}  // namespace

OrificeWindowMeans orifice_window(const InRunSeries& series, double t_begin, double t_end, int blocks) {
    OrificeWindowMeans w;
    std::vector<OrificeAverages> in;
    for (std::size_t k = 0; k < series.time.size(); ++k) {
        if (series.time[k] < t_begin || series.time[k] >= t_end) continue;
        ++w.instants;
        if (series.orifice[k].samples > 0) in.push_back(series.orifice[k]);
    }
    auto column = [&](double OrificeAverages::*member) {
        std::vector<double> v;
        for (const OrificeAverages& a : in) v.push_back(a.*member);
        return block_mean(v, blocks);
    };
    w.phi = column(&OrificeAverages::phi);
    w.phi_volume_mean = column(&OrificeAverages::phi_volume_mean);
    w.v_z = column(&OrificeAverages::v_z);
    w.p_k = column(&OrificeAverages::p_k);
    w.O_rr = column(&OrificeAverages::O_rr);
    w.O_tt = column(&OrificeAverages::O_tt);
    w.O_zz = column(&OrificeAverages::O_zz);
    w.S = column(&OrificeAverages::S);
    // The mean as the snapshot path forms it (campaign/orifice_measurement.cpp: a sum in instant
    // order, then / n).
    w.mean.phi = w.phi.mean;
    w.mean.phi_volume_mean = w.phi_volume_mean.mean;
    w.mean.v_z = w.v_z.mean;
    w.mean.p_k = w.p_k.mean;
    w.mean.O_rr = w.O_rr.mean;
    w.mean.O_tt = w.O_tt.mean;
    w.mean.O_zz = w.O_zz.mean;
    w.mean.S = w.S.mean;
    w.mean.samples = static_cast<int>(in.size());
    return w;
}

AeffWindow aeff_window(const InRunSeries& series, double t_begin, double t_end, int blocks) {
    AeffWindow w;
    const int bins = series.options.aeff.bins;
    std::vector<std::size_t> pairs;
    for (std::size_t k = 0; k < series.aeff.size(); ++k)
        if (series.pair_begin[k] >= t_begin && series.pair_end[k] < t_end) pairs.push_back(k);
    w.pairs = static_cast<int>(pairs.size());
    AccelerationBins total(bins);
    for (const std::size_t k : pairs) total.add(series.aeff[k]);
    w.profile = profile_of(total, series.options.aeff);
    w.block_error.assign(bins, 0.0);
    const std::size_t n = pairs.size();
    const std::size_t b = std::min<std::size_t>(static_cast<std::size_t>(std::max(blocks, 1)), n);
    std::vector<AccelerationBins> block(b, AccelerationBins(bins));
    for (std::size_t m = 0; m < b; ++m)
        for (std::size_t i = m * n / b; i < (m + 1) * n / b; ++i) block[m].add(series.aeff[pairs[i]]);
    for (int bin = 0; bin < bins; ++bin) {
        std::vector<double> means;
        for (const AccelerationBins& s : block)
            if (s.count[bin] > 0) means.push_back(s.sum[bin] / static_cast<double>(s.count[bin]));
        // One value per block: block_mean's blocks are then the blocks themselves.
        w.block_error[bin] = block_mean(means, static_cast<int>(means.size())).error;
    }
    return w;
}

BottomAlignment bottom_alignment_window(const InRunSeries& series, double t0, double t1, int count) {
    BottomAlignmentSums sums(BottomLayerOptions{});
    for (const std::size_t k : alignment_instants(series.time, t0, t1, count)) {
        BottomAlignmentSums one(BottomLayerOptions{});
        one.restore(static_cast<int>(series.bottom_rods[k]), series.bottom_sum[k], series.bottom_sum2[k]);
        sums.add(one);
    }
    return sums.finish();
}

}  // namespace silo::analysis
