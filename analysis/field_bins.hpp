#pragma once
// The (r, z) field sums of a discharge in fixed time bins, kept by the in-run analysis
// (docs/analysis-in-run.md, "Field maps"): bin k sums the instants in [k w, (k + 1) w). The
// stationary window is known only after the run (from the mass fractions of the exit log), so
// the run keeps its bins (field_bins.h5) and the window's map is summed from the bins inside it
// afterwards; frames evenly spread over the run come from them too, without named instants.
// A map summed from bins equals the average of the same instants to rounding (the sums are
// grouped by bin), not bit for bit.

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <vector>

#include "analysis/coarse_graining.hpp"
#include "analysis/field_sums_bytes.hpp"
#include "engine/io/byte_stream.hpp"

namespace silo::analysis {

// Beside run.h5, where the campaign looks for a run's bins.
inline constexpr const char* kFieldBinsFile = "field_bins.h5";

// s: an instant within this below a bin edge belongs to the later bin, and a window's bound this
// close to an edge is on it.
inline constexpr double kBinEdgeSlack = 1e-9;

class FieldBins {
public:
    // width > 0 (s); instants at or beyond max_bins * width are not binned (overflowed() says so).
    FieldBins(const CgOptions& options, double width, int max_bins);

    void add(double time, const CgFields& fields);
    // The bin an instant at `time` belongs to (out of [0, max_bins) for one add() does not bin):
    // a bin below it receives nothing from this instant on.
    double bin_of(double time) const { return std::floor(time / width_ + kBinEdgeSlack); }
    // Takes bin k out (its sums, kept elsewhere once no instant can reach it) and puts one back.
    CgAverager take(int k);
    void put(int k, CgAverager sums);
    double width() const { return width_; }
    int max_bins() const { return max_bins_; }
    bool overflowed() const { return overflowed_; }
    bool empty() const { return bins_.empty(); }
    const std::map<int, CgAverager>& bins() const { return bins_; }
    const CgOptions& options() const { return options_; }

    // The sums of the bins lying wholly inside [t_begin, t_end) (to 1e-9 s), in bin order; none
    // when no such bin holds an instant.
    std::optional<CgAverager> window(double t_begin, double t_end) const;

    // `count` frames of 2 h each, evenly spread over the binned instants (their windows start and
    // end on bin edges, so a frame's centre is a multiple of w / 2); one over everything when the
    // run is shorter than 2 h. Returns (centre, average) pairs.
    std::vector<std::pair<double, CgFields>> evenly_spread(int count, double half_width) const;

    // For checkpoints (the bins that hold instants, each as CgAverager sums, field_sums_bytes.hpp)
    // and their inverse, from sums in either layout.
    void save(ByteWriter& w) const;
    void restore(ByteReader& r, SumsLayout layout = SumsLayout::by_component);

    // field_bins.h5: the grid, the width and per bin its index, counts, times and the additive
    // sums, compressed (docs/analysis-in-run.md). read() throws std::runtime_error for a file
    // that is not one.
    void write(const std::filesystem::path& path) const;
    static FieldBins read(const std::filesystem::path& path);

private:
    CgOptions options_;
    double width_;
    int max_bins_;
    bool overflowed_ = false;
    std::map<int, CgAverager> bins_;
};

}  // namespace silo::analysis
