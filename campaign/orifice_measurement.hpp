// The orifice averages (<phi>, <v_z>, <p_k>, <O_rr>, <O_tt>, <O_zz>, <S>) and the a_eff(z/D)
// profile of one discharge, from the snapshots of run.h5 within its stationary window, through
// the coarse graining of analysis/orifice_averages.hpp. Built only when silo_analysis has the
// coarse graining (campaign/CMakeLists.txt); otherwise measure_orifice says it is unavailable.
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
    int snapshots = 0;   // snapshots in the window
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

}  // namespace silo::campaign
