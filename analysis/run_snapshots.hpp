// Snapshots of a run file (engine/io/run_file.hpp) as coarse-graining input.
#pragma once

#include "analysis/coarse_graining.hpp"
#include "engine/io/run_file.hpp"

namespace silo::analysis {

// with_contacts: also the contact list (needed for the contact stress only; the other fields,
// orifice averages and a_eff, do without and are much faster).
CgSnapshot to_cg_snapshot(const Snapshot& s, const ParticleAttributes& particle, bool with_contacts);

}  // namespace silo::analysis
