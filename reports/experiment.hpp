// Measured flow rates to compare with (`silo report --experiment FILE.csv`).
//
// Format (docs/reports.md): CSV with a header row naming the columns shape, D, f, Q, error in
// any order (case-insensitive; a unit after a space or bracket is ignored, so "D (mm)" is D;
// other columns are ignored). D in mm, f in Hz, Q and error in g/s; error may be empty. Lines
// starting with # and empty lines are skipped; fields may be quoted as in RFC 4180.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "reports/campaign_data.hpp"

namespace silo::reports {

struct ExperimentPoint {
    // The shape label as the file writes it (match_experiment_shape finds the campaign's), D
    // and f; the file gives no L/d or seed, so those keep their defaults.
    CampaignPoint point;
    double q_g_s = 0.0;
    std::optional<double> error_g_s;
    int line = 0;  // in the file, for messages
};

// Throws std::runtime_error naming the file and line of the first problem.
std::vector<ExperimentPoint> parse_experiment_csv(std::string_view text, const std::string& source);
std::vector<ExperimentPoint> read_experiment_csv(const std::filesystem::path& path);

// The campaign shape a measured label means: the same label (ignoring case and surrounding
// blanks), else, if the label holds a number (as in "L/d = 3.3" or "3.3"), the shape with that
// aspect ratio (within 0.05). nullptr when none matches.
const ShapeInfo* match_experiment_shape(const CampaignData& data, const std::string& label);

}  // namespace silo::reports
