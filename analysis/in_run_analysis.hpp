#pragma once
// Analyses of a discharge computed while it runs, from its state at fixed analysis instants (the
// paper's 50 ms), so that no snapshot has to be kept for them (docs/analysis-in-run.md):
//   - the orifice averages of every instant (orifice_average of the instant's fields),
//   - the a_eff sums of every pair of consecutive instants (add_accelerations),
//   - the rods lying on the bottom of every instant (BottomAlignmentSums),
//   - the (r, z) field maps averaged around named instants (CgAverager),
// each by the same functions the snapshot path uses (campaign/orifice_measurement.cpp,
// analysis/bottom_alignment.cpp), so that both give the same results on the same instants. Any
// window is averaged after the run (orifice_window, aeff_window, bottom_alignment_window), with
// block errors. The state between instants (the series, the previous instant's central grains,
// the field sums under way) is saved in the run's checkpoints, so that a resumed run gives the
// same outputs as an uninterrupted one; field sums that no later instant can change are kept in
// files of their own instead (closed_field_sums.hpp).

#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "analysis/bottom_alignment.hpp"
#include "analysis/closed_field_sums.hpp"
#include "analysis/coarse_graining.hpp"
#include "analysis/field_bins.hpp"
#include "analysis/orifice_averages.hpp"

namespace silo::analysis {

// The (r, z) field maps averaged over the instants in [t - h, t + h) around each named t, on
// the grid of column_cg_options (fixed by the first instant's bed).
// Besides, every instant's fields are summed in time bins of bin_width (FieldBins), for the map
// of the stationary window after the run and, without named times, `frames` frames of 2 h evenly
// spread over the run.
struct InRunFieldOptions {
    std::vector<double> times;  // none: the evenly spread frames (from the bins, if any)
    double half_width = 0.5;    // h (s)
    int nr = 40, nz = 120;
    double silo_diameter = 0.0;  // m
    double bin_width = 0.5;      // s; 0: no bins
    int max_bins = 240;          // instants at or past max_bins * bin_width are not binned
    int frames = 3;
};

struct InRunOptions {
    double interval = 0.05;          // s between instants (recorded in the output)
    double d_star = 0.0;             // equivalent diameter of the particles (m)
    double radius = 0.0, half_axis = 0.0;  // of the particles (m; half_axis 0: spheres)
    OrificeRegion region;            // D and the cylinder's height
    AccelerationProfileOptions aeff; // D, bins
    InRunFieldOptions fields;
};

// One field map: the average of the window around `centre`.
struct FieldFrame {
    double centre;
    CgFields fields;
};

// What analysis.h5 holds: one row per instant, one set of a_eff sums per pair of instants.
struct InRunSeries {
    InRunOptions options;
    std::vector<double> time;               // instants (s since the discharge started)
    std::vector<OrificeAverages> orifice;   // one per instant (samples = 0: nobody in the region)
    std::vector<double> pair_begin, pair_end;
    std::vector<AccelerationBins> aeff;     // one per pair of consecutive instants
    std::vector<double> field_centres;      // of the field maps written beside (cg_fields.h5)
    // The rods lying on the bottom (analysis/bottom_alignment.hpp), one sum per instant.
    std::vector<std::int64_t> bottom_rods;
    std::vector<double> bottom_sum, bottom_sum2;  // of their angles (degrees) and its square
};

class InRunAnalysis {
public:
    // closed_dir: where field sums go once no later instant can change them (a named window
    // past its end, a bin below the instant's), as files (closed_field_sums.hpp; the run's
    // checkpoints folder), so that a checkpoint holds only the sums under way. Empty: they stay
    // in the state until the end.
    explicit InRunAnalysis(const InRunOptions& options, std::filesystem::path closed_dir = {});
    // One instant: the particles present (ids stable over the run, time = the instant) and the
    // run's exits (any; those since the previous instant are used). Instants must increase.
    void add_instant(const CgSnapshot& state, std::span<const LeavingGrain> exits);
    const InRunSeries& series() const { return series_; }
    // The field maps of the windows that held an instant, in the order of the named times; with
    // none named, the frames evenly spread over the run from the bins.
    std::vector<FieldFrame> field_frames() const;
    // Writes analysis.h5, and where there are any, cg_fields.h5 (+ .xdmf) with field_frames()
    // and field_bins.h5, into dir (the run's directory), the closed sums read back from their
    // files.
    void write_outputs(const std::filesystem::path& dir) const;
    // Removes the closed sums' files: once the run is finished (its result written), when no
    // resume can need them.
    void remove_closed_files() const { closed_.remove_files(); }

    // Everything needed to continue (for a checkpoint), and its inverse: restore() throws
    // std::runtime_error when the bytes are not such a state or were made with other options, or
    // a closed sum's file is missing or not the one the state lists. Layout and versions:
    // in_run_state.cpp.
    std::string save_state() const;
    void restore_state(const std::string& bytes);
    // The sums closed into files so far (which windows and bins, with their digests).
    const ClosedFieldSums& closed_sums() const { return closed_; }

private:
    InRunOptions options_;
    CoarseGrainer grain_;
    CgFields fields_;  // the grainer's output, reused
    InRunSeries series_;
    std::vector<CentralGrain> previous_;  // the last instant's particles in the central cylinder
    // Field windows: their grid is fixed by the first instant's bed (its highest centre).
    void start_fields(double column_top);
    void add_fields(const CgSnapshot& state);
    // Moves the sums that no instant from `time` on can change into their files.
    void close_passed(double time);
    // The bins with those closed into files read back (none without bins).
    std::optional<FieldBins> all_bins() const;
    std::optional<double> column_top_;
    std::optional<CgOptions> field_cg_;
    std::optional<CoarseGrainer> field_grain_;
    // One per named time: none before its first instant, and none once closed into a file.
    std::vector<std::optional<CgAverager>> field_sums_;
    std::optional<FieldBins> field_bins_;  // the bins not closed into files
    bool bins_incomplete_ = false;         // resumed from a state without bins
    ClosedFieldSums closed_;
    CgFields field_work_;
    // The state's parts (in_run_state.cpp).
    void save_fields(ByteWriter& w) const;
    void restore_windows(ByteReader& r, std::uint32_t version);
    void restore_bins(ByteReader& r, std::uint32_t version);
    void check_closed_keys(ByteReader& r) const;
};

// analysis.h5 (layout in docs/analysis-in-run.md). Throws std::runtime_error on HDF5 failures.
void write_in_run_series(const std::filesystem::path& path, const InRunSeries& series);
InRunSeries read_in_run_series(const std::filesystem::path& path);

// A quantity's mean over a window and its block error: the instants in [t_begin, t_end) split
// into `blocks` consecutive blocks of equal count, error = sample standard deviation of the block
// means / sqrt(blocks) (0 with fewer than two blocks holding data).
struct WindowMean {
    double mean = 0.0;
    double error = 0.0;
    int blocks = 0;  // blocks that held data
};

struct OrificeWindowMeans {
    OrificeAverages mean;  // the mean over the window's instants with particles in the region
    WindowMean phi, phi_volume_mean, v_z, p_k, O_rr, O_tt, O_zz, S;
    int instants = 0;      // instants in the window
};
OrificeWindowMeans orifice_window(const InRunSeries& series, double t_begin, double t_end, int blocks);

// a_eff over the pairs with both instants in [t_begin, t_end): profile (mean, standard error
// over particles, count) and per bin the block error over the pairs (blocks of equal pair count;
// a block's value is its summed a over its summed count).
struct AeffWindow {
    AccelerationProfile profile;
    std::vector<double> block_error;  // m/s^2, per bin
    int pairs = 0;
};
AeffWindow aeff_window(const InRunSeries& series, double t_begin, double t_end, int blocks);

// The bottom alignment over the instants alignment_instants picks in [t0, t1], as
// measure_bottom_alignment over snapshots at those instants (to rounding: summed per instant).
BottomAlignment bottom_alignment_window(const InRunSeries& series, double t0, double t1, int count = 20);

}  // namespace silo::analysis
