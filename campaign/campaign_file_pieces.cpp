// Reading the parts of a campaign file: number and seed lists, matrices, run-config fragments
// (and what the campaign reserves in them), shape labels, analysis options; the wording of
// their messages.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <functional>
#include <set>
#include <tuple>

#include "campaign/campaign_file_internal.hpp"
#include "engine/core/config.hpp"
#include "engine/core/names.hpp"

namespace silo::campaign::campaign_file_internal {

std::string quoted(const std::string& field) { return "'" + printable(field, 200) + "'"; }

std::string shown(const json& v) {
    return printable(v.dump(-1, ' ', true, json::error_handler_t::replace), 120);
}

std::string number_text(double value) {
    char text[32];
    const auto [end, ec] = std::to_chars(text, text + sizeof text, value);
    return ec == std::errc() ? std::string(text, end) : std::string("?");
}

namespace {

std::string join(const std::vector<std::string>& items) {
    std::string out;
    for (const auto& item : items) out += (out.empty() ? "" : ", ") + item;
    return out;
}


}  // namespace

bool check_object(const json& j, const std::string& field, const std::vector<std::string>& allowed,
                  Problems& problems) {
    if (!j.is_object()) {
        problems.add("campaign: " + quoted(field) + " = " + shown(j) + ": must be a JSON object");
        return false;
    }
    for (auto it = j.begin(); it != j.end(); ++it) {
        bool known = false;
        for (const auto& key : allowed) known = known || key == it.key();
        if (!known)
            problems.add("campaign: unknown key " +
                         quoted(field.empty() ? it.key() : field + "." + it.key()) +
                         " (allowed here: " + join(allowed) + ")");
    }
    return true;
}

std::string child(const std::string& parent, const std::string& key) {
    return parent.empty() ? key : parent + "." + key;
}

// ---- Reading the pieces -------------------------------------------------------------------------

namespace {

// A list of a matrix holds at most kMaxMatrixValues values: each is checked against every
// earlier one for duplicates, and the runs multiply (a list of millions would take hours before
// anything is refused).
bool short_enough(const json& list, const std::string& field, Problems& problems) {
    if (list.size() <= kMaxMatrixValues) return true;
    problems.add("campaign: " + quoted(field) + " holds " + std::to_string(list.size()) + " values, at most " +
                 std::to_string(kMaxMatrixValues));
    return false;
}

NumberList read_number_list(const json& j, const std::string& field, double minimum,
                            bool minimum_allowed, const std::string& unit, Problems& problems) {
    NumberList list{{}, field};
    if (!j.is_array() || j.empty()) {
        problems.add("campaign: " + quoted(field) + " = " + shown(j) +
                     ": must be a non-empty array of numbers (" + unit + ")");
        return list;
    }
    if (!short_enough(j, field, problems)) return list;
    for (std::size_t k = 0; k < j.size(); ++k) {
        const std::string item = field + "[" + std::to_string(k) + "]";
        const json& v = j[k];
        if (!v.is_number()) {
            problems.add("campaign: " + quoted(item) + " = " + shown(v) + ": must be a number (" +
                         unit + ")");
            continue;
        }
        const double x = v.get<double>();
        if (!std::isfinite(x) || x < minimum || (!minimum_allowed && x == minimum)) {
            problems.add("campaign: " + quoted(item) + " = " + shown(v) + ": must be " +
                         (minimum_allowed ? ">= " : "> ") + number_text(minimum) + " (" + unit + ")");
            continue;
        }
        for (std::size_t e = 0; e < list.values.size(); ++e)
            if (list.values[e] == x)
                problems.add("campaign: " + quoted(item) + " = " + shown(v) +
                             ": appears twice in " + quoted(field) + " (a duplicate run)");
        list.values.push_back(x);
    }
    return list;
}

SeedList read_seed_list(const json& j, const std::string& field, Problems& problems) {
    SeedList list{{}, field};
    if (!j.is_array() || j.empty()) {
        problems.add("campaign: " + quoted(field) + " = " + shown(j) +
                     ": must be a non-empty array of non-negative integers");
        return list;
    }
    if (!short_enough(j, field, problems)) return list;
    for (std::size_t k = 0; k < j.size(); ++k) {
        const std::string item = field + "[" + std::to_string(k) + "]";
        if (!j[k].is_number_unsigned() || j[k].get<std::uint64_t>() > kMaxSeed) {
            problems.add("campaign: " + quoted(item) + " = " + shown(j[k]) +
                         ": must be an integer in [0, " + std::to_string(kMaxSeed) + "]");
            continue;
        }
        const auto seed = j[k].get<std::uint64_t>();
        for (auto s : list.values)
            if (s == seed)
                problems.add("campaign: " + quoted(item) + " = " + shown(j[k]) +
                             ": appears twice in " + quoted(field) + " (a duplicate run)");
        list.values.push_back(seed);
    }
    return list;
}

// Run parameters the campaign sets itself; a fragment that sets them would be overridden
// silently, so it is an error instead.
struct Reserved {
    const char* path;
    const char* why;
};
constexpr Reserved kReserved[] = {
    {"name", "the campaign names every run after its task"},
    {"protocol", "the campaign makes one fill per shape and seed and one discharge per D and f"},
    {"seed", "seeds come from 'matrix.seeds'"},
    {"silo.orifice_diameter", "orifice diameters come from 'matrix.orifice_mm'"},
    {"silo.rotation_hz", "rotation frequencies come from 'matrix.rotation_hz'"},
    {"discharge.initial_state", "a discharge starts from the final state of its fill"},
};

}  // namespace

namespace {

MatrixBlock read_block(const json& j, const std::string& field, const MatrixBlock* fallback,
                       const char* why_required, Problems& problems) {
    MatrixBlock m;
    if (fallback) m = *fallback;
    m.field = field;
    if (!check_object(j, field, {"orifice_mm", "rotation_hz", "seeds", "discharge_runs"}, problems)) return m;
    if (j.contains("discharge_runs")) {
        check_fragment(j["discharge_runs"], child(field, "discharge_runs"), true, problems);
        if (j["discharge_runs"].is_object()) m.discharge_runs = j["discharge_runs"];
    }
    auto need = [&](const char* key) {
        if (fallback || j.contains(key)) return true;
        problems.add("campaign: " + quoted(child(field, key)) + " is required" + why_required);
        return false;
    };
    if (need("orifice_mm") && j.contains("orifice_mm"))
        m.orifice_mm = read_number_list(j["orifice_mm"], child(field, "orifice_mm"), 0.0, false,
                                        "orifice diameters in mm", problems);
    if (need("rotation_hz") && j.contains("rotation_hz"))
        m.rotation_hz = read_number_list(j["rotation_hz"], child(field, "rotation_hz"), 0.0, true,
                                         "bottom rotation frequencies in Hz", problems);
    if (need("seeds") && j.contains("seeds"))
        m.seeds = read_seed_list(j["seeds"], child(field, "seeds"), problems);
    return m;
}

}  // namespace

Matrix read_matrix(const json& j, const std::string& field, const Matrix* fallback,
                   Problems& problems) {
    const MatrixBlock* single =
        fallback && fallback->blocks.size() == 1 ? &fallback->blocks.front() : nullptr;
    const char* why = fallback && !single
                          ? " (the campaign's matrix is a list of blocks, so a shape's matrix gives every key)"
                          : "";
    Matrix m;
    if (j.is_array()) {
        if (j.empty() || j.size() > 1000) {
            problems.add("campaign: " + quoted(field) +
                         " = []: must be an object {\"orifice_mm\": [...], \"rotation_hz\": [...], "
                         "\"seeds\": [...]} or a list of 1 to 1000 such blocks");
            return m;
        }
        for (std::size_t k = 0; k < j.size(); ++k)
            m.blocks.push_back(read_block(j[k], field + "[" + std::to_string(k) + "]", nullptr,
                                          " (each block of a list gives every key)", problems));
        return m;
    }
    m.blocks.push_back(read_block(j, field, single, why, problems));
    return m;
}

std::size_t matrix_runs_bound(const Matrix& m) {
    std::size_t runs = matrix_seeds(m).size();  // the fills
    for (const MatrixBlock& b : m.blocks)
        runs += b.orifice_mm.values.size() * b.rotation_hz.values.size() * b.seeds.values.size();
    return runs;
}

std::vector<std::uint64_t> matrix_seeds(const Matrix& m) {
    std::vector<std::uint64_t> seeds;
    for (const MatrixBlock& b : m.blocks)
        for (std::uint64_t s : b.seeds.values)
            if (std::find(seeds.begin(), seeds.end(), s) == seeds.end()) seeds.push_back(s);
    return seeds;
}

std::vector<MatrixPoint> matrix_points(const Matrix& m, std::uint64_t seed) {
    std::vector<MatrixPoint> points;
    // (D, f, the block's run parameters) of the points so far: a set, since a matrix may hold
    // 10^5 points and comparing each with all before it would take minutes.
    std::set<std::tuple<double, double, std::string>> seen;
    for (const MatrixBlock& b : m.blocks) {
        if (std::find(b.seeds.values.begin(), b.seeds.values.end(), seed) == b.seeds.values.end()) continue;
        const std::string runs = b.discharge_runs.dump();
        for (std::size_t di = 0; di < b.orifice_mm.values.size(); ++di)
            for (std::size_t fi = 0; fi < b.rotation_hz.values.size(); ++fi) {
                const double d = b.orifice_mm.values[di], f = b.rotation_hz.values[fi];
                if (!seen.emplace(d, f, runs).second) continue;
                points.push_back({d, f, b.orifice_mm.field + "[" + std::to_string(di) + "]",
                                  b.rotation_hz.field + "[" + std::to_string(fi) + "]", &b});
            }
    }
    return points;
}

const json* find_path(const json& j, const std::string& dotted) {
    const json* node = &j;
    std::size_t begin = 0;
    while (true) {
        const std::size_t dot = dotted.find('.', begin);
        const std::string key = dotted.substr(begin, dot == std::string::npos ? dotted.npos : dot - begin);
        if (!node->is_object()) return nullptr;
        auto it = node->find(key);
        if (it == node->end()) return nullptr;
        node = &*it;
        if (dot == std::string::npos) return node;
        begin = dot + 1;
    }
}


void check_fragment(const json& j, const std::string& field, bool kind_specific, Problems& problems) {
    if (!j.is_object()) {
        problems.add("campaign: " + quoted(field) + " = " + shown(j) +
                     ": must be a JSON object of run parameters (see docs/campaign.md)");
        return;
    }
    for (const Reserved& r : kReserved)
        if (find_path(j, r.path))
            problems.add("campaign: " + quoted(child(field, r.path)) + " must not be set: " + r.why);
    if (kind_specific) {
        // A discharge continues its fill's packing: the particles and the silo must be the same.
        if (j.contains("particles"))
            problems.add("campaign: " + quoted(child(field, "particles")) +
                         " must not be set here: a fill and its discharges share their particles; "
                         "set them in 'base' or in the shape");
        if (find_path(j, "silo.diameter"))
            problems.add("campaign: " + quoted(child(field, "silo.diameter")) +
                         " must not be set here: a fill and its discharges share their silo; "
                         "set it in 'base' or in the shape's 'base'");
    }
}

constexpr std::size_t kMaxShapeLabel = 40;
bool valid_label(const std::string& label) {
    return label.size() <= kMaxShapeLabel && !name_problem(label, NameRule::component);
}

namespace {

// An optional number of an analysis block that `ok` accepts; else a problem saying what is allowed.
void read_number(const json& obj, const std::string& field, const char* key, double& out,
                 const std::function<bool(double)>& ok, const char* allowed, Problems& problems) {
    if (!obj.contains(key)) return;
    const json& v = obj[key];
    if (!v.is_number() || !ok(v.get<double>()))
        problems.add("campaign: " + quoted(child(field, key)) + " = " + shown(v) + ": " + allowed);
    else
        out = v.get<double>();
}

// An optional integer of an analysis block, at least `minimum`.
template <class Integer>
void read_integer(const json& obj, const std::string& field, const char* key, Integer& out, long long minimum,
                  Problems& problems) {
    if (!obj.contains(key)) return;
    const json& v = obj[key];
    if (!v.is_number_integer() || v.get<long long>() < minimum)
        problems.add("campaign: " + quoted(child(field, key)) + " = " + shown(v) +
                     ": must be an integer >= " + std::to_string(minimum));
    else
        out = static_cast<Integer>(v.get<long long>());
}

// An optional "enabled" switch of an analysis block.
void read_enabled(const json& obj, const std::string& field, bool& out, Problems& problems) {
    if (!obj.contains("enabled")) return;
    if (!obj["enabled"].is_boolean())
        problems.add("campaign: '" + field + ".enabled' = " + shown(obj["enabled"]) + ": must be true or false");
    else
        out = obj["enabled"].get<bool>();
}

bool positive(double x) { return x > 0 && std::isfinite(x); }

void read_flow_rate(const json& f, analysis::FlowRateOptions& out, Problems& problems) {
    const std::string field = "analysis.flow_rate";
    if (!check_object(f, field,
                      {"clog_gap_threshold", "start_mass_fraction", "end_mass_fraction", "min_start_time",
                       "max_end_time", "blocks", "min_exits"},
                      problems))
        return;
    auto fraction = [](double x) { return x >= 0 && x <= 1; };
    auto non_negative = [](double x) { return x >= 0 && std::isfinite(x); };
    read_number(f, field, "clog_gap_threshold", out.clog_gap_threshold, positive, "must be > 0 (s)", problems);
    read_number(f, field, "start_mass_fraction", out.start_mass_fraction, fraction, "must be in [0, 1]", problems);
    read_number(f, field, "end_mass_fraction", out.end_mass_fraction, fraction, "must be in [0, 1]", problems);
    read_number(f, field, "min_start_time", out.min_start_time, non_negative, "must be >= 0 (s)", problems);
    read_number(f, field, "max_end_time", out.max_end_time, positive, "must be > 0 (s)", problems);
    read_integer(f, field, "blocks", out.blocks, 2, problems);
    read_integer(f, field, "min_exits", out.min_exits, 1, problems);
    if (out.start_mass_fraction >= out.end_mass_fraction)
        problems.add("campaign: 'analysis.flow_rate.start_mass_fraction' = " + number_text(out.start_mass_fraction) +
                     ": must be below 'analysis.flow_rate.end_mass_fraction' = " + number_text(out.end_mass_fraction));
}

void read_orifice(const json& o, OrificeAnalysisOptions& out, Problems& problems) {
    const std::string field = "analysis.orifice";
    if (!check_object(o, field, {"enabled", "height", "aeff_bins", "aeff_z_over_d_max"}, problems)) return;
    read_enabled(o, field, out.enabled, problems);
    read_number(o, field, "height", out.height, positive, "must be > 0 (m)", problems);
    read_number(o, field, "aeff_z_over_d_max", out.aeff_z_over_d_max, positive, "must be > 0", problems);
    read_integer(o, field, "aeff_bins", out.aeff_bins, 1, problems);
}

// The paper's instants (e.g. 0.5, 2, 4 s), the same for every run of the campaign.
void read_field_times(const json& t, std::vector<double>& out, Problems& problems) {
    bool ok = t.is_array() && !t.empty() && t.size() <= 50;
    std::vector<double> times;
    for (std::size_t k = 0; ok && k < t.size(); ++k) {
        ok = t[k].is_number() && std::isfinite(t[k].get<double>()) && t[k].get<double>() >= 0 &&
             (k == 0 || t[k].get<double>() > times.back());
        if (ok) times.push_back(t[k].get<double>());
    }
    if (ok)
        out = times;
    else
        problems.add("campaign: 'analysis.fields.times' = " + shown(t) +
                     ": must be an increasing list of 1 to 50 times >= 0 (s since the discharge started)");
}

void read_field_maps(const json& f, FieldFramesOptions& out, Problems& problems) {
    const std::string field = "analysis.fields";
    if (!check_object(f, field, {"enabled", "frames", "times", "half_width", "nr", "nz"}, problems)) return;
    read_enabled(f, field, out.enabled, problems);
    read_number(f, field, "half_width", out.half_width, positive, "must be > 0 (s)", problems);
    read_integer(f, field, "frames", out.frames, 1, problems);
    if (f.contains("times")) read_field_times(f["times"], out.times, problems);
    read_integer(f, field, "nr", out.nr, 2, problems);
    read_integer(f, field, "nz", out.nz, 2, problems);
}

}  // namespace

AnalysisOptions read_analysis(const json& j, Problems& problems) {
    AnalysisOptions a;
    if (!check_object(j, "analysis", {"flow_rate", "orifice", "fields"}, problems)) return a;
    if (j.contains("flow_rate")) read_flow_rate(j["flow_rate"], a.flow_rate, problems);
    if (j.contains("orifice")) read_orifice(j["orifice"], a.orifice, problems);
    if (j.contains("fields")) read_field_maps(j["fields"], a.fields, problems);
    return a;
}

}  // namespace silo::campaign::campaign_file_internal
