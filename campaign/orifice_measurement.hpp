// Measurements of a discharge that need the coarse graining (analysis/coarse_graining.hpp):
// the orifice averages (<phi>, <v_z>, <p_k>, <O_rr>, <O_tt>, <O_zz>, <S>) and the a_eff(z/D)
// profile from the snapshots of run.h5 within its stationary window, and the (r, z) field frames
// of the reports.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "campaign/campaign_file.hpp"
#include "db/campaign_db.hpp"

namespace silo::campaign {

struct OrificeMeasurement {
    bool measured = false;
    std::vector<db::OrificeAverage> averages;
    std::vector<db::AeffPoint> aeff_profile;
    std::vector<double> aeff_error_over_g;  // block error of each aeff_profile point (in-run only)
    int snapshots = 0;   // snapshots (or in-run instants) in the window
    int pairs = 0;       // pairs of consecutive instants in the a_eff average
    std::string source;  // "snapshots" or "in-run"
    std::string note;    // why nothing was measured, or anything odd
};

struct OrificeWindow {
    double t_begin = 0.0, t_end = 0.0;  // s since the discharge started
    double orifice_diameter = 0.0;      // m
    double silo_diameter = 0.0;         // m
    double gravity = 9.8;
};

// Streams the snapshots (one in memory at a time, plus the previous one for a_eff).
OrificeMeasurement measure_orifice(const std::filesystem::path& run_h5, const OrificeWindow& window,
                                   const OrificeAnalysisOptions& options);

// The same from the in-run series (analysis.h5, analysis/in_run_analysis.hpp) over the window,
// each average with its block error over `blocks` blocks of the window's instants.
OrificeMeasurement measure_orifice_in_run(const std::filesystem::path& analysis_h5, const OrificeWindow& window,
                                          const OrificeAnalysisOptions& options, int blocks);

struct FieldFrames {
    bool written = false;
    std::vector<double> times;  // frame centres, s since the discharge started
    std::string note;           // why nothing was written
};

// Averages the snapshots around `options.frames` instants evenly spread over the run and writes
// them to out_h5 (with its XDMF sidecar, analysis/cg_output.hpp). No contact stress: the maps
// need packing fraction, velocity and orientation only.
FieldFrames write_field_frames(const std::filesystem::path& run_h5, const std::filesystem::path& out_h5,
                               double silo_diameter, const FieldFramesOptions& options);

}  // namespace silo::campaign
