// The in-run analyses: see in_run_analysis.hpp.
#include "analysis/in_run_analysis.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "analysis/cg_output.hpp"

namespace silo::analysis {

namespace {

const InRunOptions& checked(const InRunOptions& o) {
    if (!(o.interval > 0.0) || !(o.d_star > 0.0))
        throw std::invalid_argument("InRunOptions: interval and d_star must be > 0");
    return o;
}

}  // namespace

InRunAnalysis::InRunAnalysis(const InRunOptions& options, std::filesystem::path closed_dir)
    : options_(checked(options)),
      grain_(orifice_cg_options(options.d_star, options.region)),
      closed_(std::move(closed_dir)) {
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

    add_fields(state);
}

void InRunAnalysis::add_fields(const CgSnapshot& state) {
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
    if (!windows.empty() || field_bins_) {
        (*field_grain_)(state, field_work_);
        for (const std::size_t w : windows) {
            if (!field_sums_[w]) field_sums_[w].emplace(*field_cg_);
            field_sums_[w]->add(field_work_);
        }
        if (field_bins_) field_bins_->add(state.time, field_work_);
    }
    close_passed(state.time);
}

void InRunAnalysis::start_fields(double column_top) {
    const InRunFieldOptions& f = options_.fields;
    column_top_ = column_top;
    field_cg_ = column_cg_options(options_.d_star, f.silo_diameter, column_top, options_.half_axis, options_.radius,
                                  f.nr, f.nz);
    field_grain_.emplace(*field_cg_);
    field_sums_.assign(f.times.size(), std::nullopt);
    if (f.bin_width > 0 && f.silo_diameter > 0 && !bins_incomplete_)
        field_bins_.emplace(*field_cg_, f.bin_width, f.max_bins);
}

void InRunAnalysis::close_passed(double time) {
    if (!closed_.in_files()) return;
    const InRunFieldOptions& f = options_.fields;
    for (std::size_t w = 0; w < field_sums_.size(); ++w)
        if (field_sums_[w] && past_field_window(time, f.times[w], f.half_width, f.times.size() == 1)) {
            closed_.keep({ClosedKind::window, static_cast<int>(w)}, *field_sums_[w]);
            field_sums_[w].reset();
        }
    if (!field_bins_) return;
    const double current = field_bins_->bin_of(time);  // later instants go to this bin or above
    std::vector<int> passed;
    for (const auto& [k, bin] : field_bins_->bins())
        if (k < current) passed.push_back(k);
    for (const int k : passed) closed_.keep({ClosedKind::bin, k}, field_bins_->take(k));
}

std::optional<FieldBins> InRunAnalysis::all_bins() const {
    if (!field_bins_) return std::nullopt;
    FieldBins all = *field_bins_;
    for (const auto& [key, digest] : closed_.kept())
        if (key.kind == ClosedKind::bin) all.put(key.index, closed_.load(key, *field_cg_));
    return all;
}

std::vector<FieldFrame> InRunAnalysis::field_frames() const {
    std::vector<FieldFrame> out;
    const std::vector<double>& times = options_.fields.times;
    for (std::size_t w = 0; w < field_sums_.size(); ++w) {
        const ClosedKey key{ClosedKind::window, static_cast<int>(w)};
        if (field_sums_[w])
            out.push_back({times[w], field_sums_[w]->result()});
        else if (closed_.holds(key))
            out.push_back({times[w], closed_.load(key, *field_cg_).result()});
    }
    if (times.empty())
        if (const std::optional<FieldBins> bins = all_bins())
            for (auto& [centre, fields] : bins->evenly_spread(options_.fields.frames, options_.fields.half_width))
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
    const std::optional<FieldBins> bins = all_bins();
    if (bins && !bins->empty()) bins->write(dir / kFieldBinsFile);
    write_in_run_series(dir / "analysis.h5", series);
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
