// The campaign file (JSON, docs/campaign.md): base run parameters, shapes, the matrix of
// orifice diameters, rotation frequencies and seeds, and analysis options. It is validated as a
// whole and expanded into tasks: one fill per (shape, seed), one discharge per (shape, seed, D,
// f) that depends on it. Nothing here touches the disk.
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "analysis/flow_rate.hpp"
#include "db/campaign_db.hpp"

namespace silo::campaign {

// Every problem found in a campaign file, one per line, each naming its field.
class CampaignError : public std::runtime_error {
public:
    explicit CampaignError(std::vector<std::string> problems);
    const std::vector<std::string>& problems() const { return problems_; }

private:
    std::vector<std::string> problems_;
};

// Measurements at the orifice from the coarse-grained snapshots (analysis/orifice_averages.hpp).
struct OrificeAnalysisOptions {
    bool enabled = true;
    double height = 0.01;         // m, the paper's 1 cm cylinder above the orifice
    int aeff_bins = 20;           // a_eff(z/D) profile bins over [0, aeff_z_over_d_max)
    double aeff_z_over_d_max = 5.0;
};

// Coarse-grained (r, z) fields of a discharge at a few instants, for the reports' field maps
// (written as cg_fields.h5 beside run.h5, artifact kind "cg_fields").
struct FieldFramesOptions {
    bool enabled = true;
    int frames = 3;            // instants evenly spread over the discharge's snapshots...
    std::vector<double> times; // ...or these (s since the discharge started): the same for every run
    double half_width = 0.5;   // s: each frame averages [t - h, t + h), the paper's 1 s windows
    int nr = 40, nz = 120;     // grid nodes over the silo radius and the column height
};

// The analyses computed while each discharge runs (analysis/in_run_analysis.hpp), opt in:
// "in_run": {"interval": 0.05}. The orifice options above then apply to them; a campaign file
// without the key expands to the tasks (and ids) it always did.
struct InRunAnalysisOptions {
    bool enabled = false;
    double interval = 0.05;  // s between analysis instants, the paper's printing interval
};

struct AnalysisOptions {
    analysis::FlowRateOptions flow_rate;
    OrificeAnalysisOptions orifice;
    FieldFramesOptions fields;
    InRunAnalysisOptions in_run;
};

nlohmann::json to_json(const AnalysisOptions& options);
// Reads what to_json wrote (a task's stored parameters); throws std::invalid_argument.
AnalysisOptions analysis_options_from_json(const nlohmann::json& j);

struct CampaignPlan {
    std::string name;
    nlohmann::json source;            // the file as given
    std::vector<db::TaskSpec> tasks;  // fills first, then discharges by seed, shape, D, f
    int fills = 0;
    int discharges = 0;
};

// Validates and expands. Throws CampaignError listing every problem found.
CampaignPlan plan_campaign(const nlohmann::json& file);
// Reads, validates and expands a campaign file; unreadable or malformed JSON is a CampaignError.
CampaignPlan load_campaign_file(const std::filesystem::path& path);

// A task's stored parameters (TaskSpec::params) are
//   {"kind": "fill" | "discharge", "label": "...", "run": <resolved run config, every default
//    written out, discharge.initial_state empty>, "analysis": {...}, "fill_task": "<id>"}
// and its id is the first 16 hex digits of SHA-256 over their canonical text (sorted keys).
// The fill's id stands in for the initial state of a discharge: the path depends on where the
// campaign lives, the id only on what the fill computes.
std::string task_id_of(const nlohmann::json& params);

// The config `silo simulate` gets for a task: params.run with, for a discharge, the initial
// state of its fill (relative to the task directory, see layout.hpp).
nlohmann::json simulate_config_of(const db::Task& task);

}  // namespace silo::campaign
