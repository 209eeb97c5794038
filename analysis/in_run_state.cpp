// The in-run analysis's state in a checkpoint (in_run_analysis.hpp, save_state): an opaque
// blob to the checkpoint (engine/io/checkpoint.cpp), with a version of its own.
//
//   u32 version
//   the options (put_options: a state restores only into an analysis with the same ones)
//   the series so far, the a_eff sums of every pair, the last instant's central grains
//   u8 whether the fields have started; then their column top (the grid) and the windows
//   u8 the bins: 0 none, 1 these (FieldBins::save), 2 none because they are incomplete
//   the closed sums kept in files (ClosedFieldSums::save; version 3)
//
// Versions: 1 had no bins; 2 added them, and stored every window's sums, those not yet opened
// and those long closed included, node after node; 3 stores a window's sums only while it is
// under way (a byte per window says whether they follow) and only the bins not yet closed, each
// component over all nodes (field_sums_bytes.hpp), and lists the closed ones, which are in files
// of their own (closed_field_sums.hpp). States of versions 1 and 2 (the checkpoints of runs
// paused before version 3) still restore: their closed windows and bins go into files at the
// next instant.
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "analysis/in_run_analysis.hpp"
#include "engine/io/byte_stream.hpp"

namespace silo::analysis {

namespace {

constexpr std::uint32_t kStateVersion = 3;

SumsLayout layout_of(std::uint32_t version) { return version < 3 ? SumsLayout::node_major : SumsLayout::by_component; }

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

void put_series(ByteWriter& w, const InRunSeries& s) {
    w.vec(s.time);
    put_orifice(w, s.orifice);
    w.vec(s.pair_begin);
    w.vec(s.pair_end);
    w.vec(s.bottom_rods);
    w.vec(s.bottom_sum);
    w.vec(s.bottom_sum2);
    for (const AccelerationBins& b : s.aeff) {
        w.vec(b.sum);
        w.vec(b.sum2);
        w.vec(b.count);
    }
}

void get_series(ByteReader& r, InRunSeries& s) {
    r.vec(s.time);
    get_orifice(r, s.orifice, s.time.size());
    r.vec(s.pair_begin);
    r.vec(s.pair_end);
    r.vec(s.bottom_rods);
    r.vec(s.bottom_sum);
    r.vec(s.bottom_sum2);
    if (s.bottom_rods.size() != s.time.size() || s.bottom_sum.size() != s.time.size() ||
        s.bottom_sum2.size() != s.time.size() || s.pair_end.size() != s.pair_begin.size())
        r.fail("holds an inconsistent in-run analysis state");
    s.aeff.resize(s.pair_begin.size());
    for (AccelerationBins& b : s.aeff) {
        r.vec(b.sum);
        r.vec(b.sum2);
        r.vec(b.count);
        if (b.count.size() != static_cast<std::size_t>(s.options.aeff.bins)) r.fail("holds a_eff sums of another size");
    }
}

// The version and the options this code writes, into the empty buffer. The version is copied
// into room made for it: GCC 12 sees an insert into this empty vector as an overflow
// (-Wstringop-overflow, a false positive).
void put_head(ByteWriter& w, const InRunOptions& o) {
    w.buf.resize(sizeof kStateVersion);
    std::memcpy(w.buf.data(), &kStateVersion, sizeof kStateVersion);
    put_options(w, o, kStateVersion);
}

}  // namespace

std::string InRunAnalysis::save_state() const {
    ByteWriter w;
    put_head(w, options_);
    put_series(w, series_);
    put_grains(w, previous_);
    save_fields(w);
    return std::string(w.buf.begin(), w.buf.end());
}

void InRunAnalysis::save_fields(ByteWriter& w) const {
    const std::uint8_t fields = column_top_ ? 1 : 0;
    w.pod(fields);
    if (column_top_) {
        w.pod(*column_top_);
        for (const std::optional<CgAverager>& a : field_sums_) {
            const std::uint8_t held = a ? 1 : 0;  // none: not opened yet, or closed into a file
            w.pod(held);
            if (a) put_field_sums(w, *a);
        }
    }
    const std::uint8_t bins = field_bins_ ? 1 : bins_incomplete_ ? 2 : 0;
    w.pod(bins);
    if (field_bins_) field_bins_->save(w);
    closed_.save(w);
}

void InRunAnalysis::restore_state(const std::string& bytes) {
    ByteReader r(bytes.data(), 0, bytes.size(), "(in-run analysis state)");
    std::uint32_t version = 0;
    r.pod(version);
    if (version < 1 || version > kStateVersion) r.fail("holds an in-run analysis state of another version");
    ByteWriter mine;
    put_options(mine, options_, version);
    std::vector<char> theirs(mine.buf.size());
    for (char& c : theirs) r.pod(c);
    if (theirs != mine.buf) r.fail("holds an in-run analysis made with other options");
    InRunSeries s;
    s.options = options_;
    get_series(r, s);
    std::vector<CentralGrain> previous;
    get_grains(r, previous, options_.aeff.bins);
    // Version 1 had no bins: those of the instants before the checkpoint are lost for good.
    bins_incomplete_ = version < 2 && !s.time.empty();
    restore_windows(r, version);
    if (version >= 2) restore_bins(r, version);
    if (version >= 3) {
        closed_.restore(r);
        check_closed_keys(r);
        if (!closed_.kept().empty()) closed_.check_files(*field_cg_);
    } else {
        closed_.forget();
    }
    if (!r.at_end()) r.fail("holds an inconsistent in-run analysis state");
    series_ = std::move(s);
    previous_ = std::move(previous);
}

// Whether the fields have started, their column top, and the windows: before version 3 every
// window's sums (an empty one is a window not opened yet), from it a byte per window saying
// whether its sums follow.
void InRunAnalysis::restore_windows(ByteReader& r, std::uint32_t version) {
    std::uint8_t fields = 0;
    r.pod(fields);
    column_top_.reset();
    field_cg_.reset();
    field_grain_.reset();
    field_bins_.reset();
    field_sums_.clear();
    if (!fields) return;
    double top = 0.0;
    r.pod(top);
    start_fields(top);
    for (std::optional<CgAverager>& a : field_sums_) {
        std::uint8_t held = 1;
        if (version >= 3) r.pod(held);
        if (held > 1) r.fail("holds a field window that is neither under way nor closed");
        if (!held) continue;
        CgAverager sums(*field_cg_);
        get_field_sums(r, sums, layout_of(version));
        if (sums.count() > 0) a = std::move(sums);
    }
}

// The bins not closed: 0 none, 1 these, 2 none because the run resumed from a state without
// them (start_fields made them: an incomplete state says they are gone).
void InRunAnalysis::restore_bins(ByteReader& r, std::uint32_t version) {
    std::uint8_t bins = 0;
    r.pod(bins);
    if (bins > 2 || (bins == 0 && field_bins_) || (bins == 1 && !field_bins_))
        r.fail("holds field bins that do not fit its fields");
    if (bins == 1) field_bins_->restore(r, layout_of(version));
    if (bins == 2) field_bins_.reset(), bins_incomplete_ = true;
}

// Each closed sum is of a window or bin that exists and is not also under way.
void InRunAnalysis::check_closed_keys(ByteReader& r) const {
    for (const auto& [key, digest] : closed_.kept()) {
        const std::size_t k = static_cast<std::size_t>(key.index);
        const bool sound = key.kind == ClosedKind::window ? k < field_sums_.size() && !field_sums_[k]
                                                          : field_bins_ && key.index < field_bins_->max_bins() &&
                                                                !field_bins_->bins().count(key.index);
        if (!sound) r.fail("lists a closed field sum of no window or bin it has, or of one under way");
    }
}

}  // namespace silo::analysis
