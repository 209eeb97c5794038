// The field maps at instants common to every row, formed after the run from the runs' field bins
// (field_bins.h5, analysis/field_bins.hpp: each bin the sums of the instants in [k w, (k + 1) w)),
// with a last column of each run's stationary window (cg_window.h5) where the campaign wrote it.
// A CG file's frames are the instants one run chose (evenly spread over its own discharge, which
// ends earlier or later under rotation); from the bins every row is averaged over the same
// windows, as the paper compares f = 0 with a rotating bottom at the same t.
#pragma once

#include "reports/field_figures.hpp"

namespace silo::reports {

// Artifact kinds of the campaign runner (campaign/run_analysis.cpp); the files are looked for in
// the run's directory too.
inline constexpr const char* kFieldBinsArtifact = "field_bins";
inline constexpr const char* kWindowMapArtifact = "cg_window";

// For each (shape, D) with field bins (at most options.max_groups), rows of frequencies as the
// field maps choose them and columns of instants: options.times, each [t - h, t + h) of whole
// bins, else three instants evenly spread over the bins every row holds. A row whose bins have
// another width or grid than the lowest f's is not mixed in, and a frequency without field bins
// is left out; the caption names both. Campaigns without field bins get no figure and no
// missing entry (the bins are off unless analysis.fields.bin_width is set).
void add_field_bin_maps(const CampaignSummary& summary, FigurePlan& plan, const FieldMapOptions& options = {});

}  // namespace silo::reports
