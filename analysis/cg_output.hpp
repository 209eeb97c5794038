#pragma once
// Coarse-grained fields to HDF5, with an XDMF sidecar so that ParaView (or VisIt) shows them on
// the (r, z) plane. Layout: docs/analysis-coarse-graining.md, "Output".

#include "analysis/coarse_graining.hpp"

#include <filesystem>
#include <span>

namespace silo::analysis {

// Writes the frames (all on one grid, e.g. the windows of a time series) to h5_path and the
// XDMF description to xdmf_path_for(h5_path). Every dataset is [nz][nr] (z slowest), so that
// in ParaView x is r and y is z. Throws std::invalid_argument for no frames or differing grids,
// std::runtime_error when HDF5 or the file system fails.
void write_cg_fields(const std::filesystem::path& h5_path, std::span<const CgFields> frames);
void write_cg_fields(const std::filesystem::path& h5_path, const CgFields& fields);

// h5_path with the extension replaced by .xdmf.
std::filesystem::path xdmf_path_for(const std::filesystem::path& h5_path);

}  // namespace silo::analysis
