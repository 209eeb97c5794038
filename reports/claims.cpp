#include "reports/claims.hpp"

#include "reports/claim_rules.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <stdexcept>

namespace silo::reports {

// Defined in the file CMake generates from reference/paper_claims.json.
extern const char* const kEmbeddedPaperClaims;

namespace {

using claim_rules::Context;
using claim_rules::Judgement;

const std::map<std::string, claim_rules::Rule>& judges() {
    static const std::map<std::string, claim_rules::Rule> table = [] {
        std::map<std::string, claim_rules::Rule> t;
        claim_rules::add_flow_rules(t);
        claim_rules::add_field_rules(t);
        claim_rules::add_experiment_rules(t);
        return t;
    }();
    return table;
}

std::string text_of(const nlohmann::json& claim, const char* key) {
    return claim.contains(key) && claim[key].is_string() ? claim[key].get<std::string>() : std::string();
}

}  // namespace

std::string to_string(Verdict verdict) {
    switch (verdict) {
        case Verdict::agrees: return "agrees";
        case Verdict::disagrees: return "disagrees";
        case Verdict::not_enough_data: return "not enough data";
        case Verdict::consistent: return "consistent";
    }
    return "?";
}

const nlohmann::json& builtin_paper_claims() {
    static const nlohmann::json claims = nlohmann::json::parse(kEmbeddedPaperClaims);
    return claims;
}

nlohmann::json read_paper_claims(const std::filesystem::path& path) {
    std::ifstream in(path);
    if (!in) throw std::runtime_error("cannot read claims file " + path.string());
    nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
    if (j.is_discarded() || !j.contains("claims") || !j["claims"].is_array())
        throw std::runtime_error(path.string() + ": not a claims file (a JSON object with a 'claims' array)");
    return j;
}

std::vector<ClaimResult> judge_claims(const nlohmann::json& reference, const CampaignSummary& summary,
                                      const FieldFigureResult& fields) {
    std::vector<ClaimResult> out;
    const nlohmann::json sources = reference.value("sources", nlohmann::json::object());
    for (const nlohmann::json& claim : reference.value("claims", nlohmann::json::array())) {
        ClaimResult r;
        r.id = text_of(claim, "id");
        r.statement = text_of(claim, "statement");
        r.published = text_of(claim, "published");
        r.where = text_of(claim, "where");
        const std::string source = text_of(claim, "source");
        if (sources.contains(source)) {
            r.source = text_of(sources[source], "citation");
            if (const std::string url = text_of(sources[source], "url"); !url.empty()) r.source += ", " + url;
        } else {
            r.source = source;
        }
        const auto judge = judges().find(r.id);
        if (judge == judges().end()) {
            r.campaign_value = "";
            r.rule = "no rule is implemented for this claim id (reports/claims.cpp)";
        } else {
            const Judgement judgement = judge->second(Context{summary, fields, claim});
            r.campaign_value = judgement.value;
            r.verdict = judgement.verdict;
            r.rule = judgement.rule;
        }
        out.push_back(std::move(r));
    }
    return out;
}

}  // namespace silo::reports
