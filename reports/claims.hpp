// The paper's published results (reports/reference/paper_claims.json, compiled into the
// library) set beside the campaign's values, each judged by a stated rule.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "reports/field_figures.hpp"
#include "reports/summary.hpp"

namespace silo::reports {

// consistent: a claim over all of the paper's cases (a maximum, "every case") that the cases run
// so far bear out, while the others are still missing.
enum class Verdict { agrees, disagrees, not_enough_data, consistent };
std::string to_string(Verdict verdict);  // "agrees", "disagrees", "not enough data", "consistent"

struct ClaimResult {
    std::string id;
    std::string statement;
    std::string published;
    std::string source;  // full citation
    std::string where;   // section / figure of the source
    std::string campaign_value;
    Verdict verdict = Verdict::not_enough_data;
    std::string rule;  // how the verdict was reached, with the numbers used
};

// The reference data compiled into the library from reports/reference/paper_claims.json.
const nlohmann::json& builtin_paper_claims();

// Another file of the same format (silo report --claims FILE).
nlohmann::json read_paper_claims(const std::filesystem::path& path);

// Judges every claim of the reference data. A claim whose id has no rule here is listed with
// "not enough data" and says so.
std::vector<ClaimResult> judge_claims(const nlohmann::json& reference, const CampaignSummary& summary,
                                      const FieldFigureResult& fields);

}  // namespace silo::reports
