#include "reports/experiment.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

namespace silo::reports {

namespace {

std::string trimmed(std::string_view text) {
    std::size_t b = 0, e = text.size();
    while (b < e && std::isspace(static_cast<unsigned char>(text[b]))) ++b;
    while (e > b && std::isspace(static_cast<unsigned char>(text[e - 1]))) --e;
    return std::string(text.substr(b, e - b));
}

std::string lower(std::string text) {
    for (char& c : text) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return text;
}

// The records of an RFC 4180 text with their starting line numbers (quoted fields may span lines).
std::vector<std::pair<int, std::vector<std::string>>> csv_records(std::string_view text) {
    std::vector<std::pair<int, std::vector<std::string>>> records;
    std::vector<std::string> fields;
    std::string field;
    bool quoted = false, field_started = false;
    int line = 1, record_line = 1;
    const auto end_record = [&] {
        if (field_started || !fields.empty() || !field.empty()) {
            fields.push_back(field);
            records.emplace_back(record_line, fields);
        }
        fields.clear();
        field.clear();
        field_started = false;
    };
    for (std::size_t i = 0; i < text.size(); ++i) {
        const char c = text[i];
        if (quoted) {
            if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') field += '"', ++i;
            else if (c == '"') quoted = false;
            else {
                if (c == '\n') ++line;
                field += c;
            }
        } else if (c == '"') {
            quoted = true;
            field_started = true;
        } else if (c == ',') {
            fields.push_back(field);
            field.clear();
            field_started = true;
        } else if (c == '\n' || c == '\r') {
            if (c == '\r' && i + 1 < text.size() && text[i + 1] == '\n') ++i;
            end_record();
            record_line = ++line;
        } else {
            field += c;
        }
    }
    end_record();
    return records;
}

// "D (mm)" -> "d", "Q[g/s]" -> "q", " error " -> "error".
std::string column_key(const std::string& header) {
    std::string h = lower(trimmed(header));
    const auto cut = h.find_first_of(" ([");
    return trimmed(h.substr(0, cut));
}

// A shape's label or name in the table: the campaign's labels are at most 160 characters.
constexpr std::size_t kMaxShapeText = 160;
// A measured value is a few digits; a longer text is shown shortened and refused.
constexpr std::size_t kMaxNumberText = 40;

double parse_number(const std::string& text, const std::string& where) {
    const std::string t = trimmed(text);
    if (t.size() > kMaxNumberText)
        throw std::runtime_error(where + ": '" + t.substr(0, 20) + "...' (" + std::to_string(t.size()) +
                                 " characters) is not a measured value");
    std::size_t used = 0;
    double v = 0;
    try {
        v = std::stod(t, &used);
    } catch (const std::exception&) {
        used = 0;
    }
    if (t.empty() || used != t.size() || !std::isfinite(v))
        throw std::runtime_error(where + ": '" + t + "' is not a number");
    return v;
}

}  // namespace

std::vector<ExperimentPoint> parse_experiment_csv(std::string_view text, const std::string& source) {
    std::vector<std::pair<int, std::vector<std::string>>> records;
    for (auto& r : csv_records(text)) {
        const std::string first = r.second.empty() ? "" : trimmed(r.second[0]);
        const bool blank = std::all_of(r.second.begin(), r.second.end(), [](const std::string& f) { return trimmed(f).empty(); });
        if (blank || (!first.empty() && first[0] == '#')) continue;
        records.push_back(std::move(r));
    }
    if (records.empty()) throw std::runtime_error(source + ": no header row");
    std::map<std::string, std::size_t> column;
    for (std::size_t i = 0; i < records[0].second.size(); ++i) {
        const std::string key = column_key(records[0].second[i]);
        if (!column.count(key)) column[key] = i;
    }
    for (const char* required : {"shape", "d", "f", "q", "error"})
        if (!column.count(required))
            throw std::runtime_error(source + ": the header (line " + std::to_string(records[0].first) +
                                     ") has no column '" + (std::string(required) == "d" ? "D" : std::string(required) == "q" ? "Q" : required) +
                                     "'; expected shape, D, f, Q, error");
    std::vector<ExperimentPoint> points;
    for (std::size_t r = 1; r < records.size(); ++r) {
        const auto& [line, fields] = records[r];
        const std::string where = source + ":" + std::to_string(line);
        const auto field = [&](const char* key) -> std::string {
            const std::size_t i = column.at(key);
            return i < fields.size() ? fields[i] : "";
        };
        ExperimentPoint p;
        p.line = line;
        p.point.shape = trimmed(field("shape"));
        if (p.point.shape.empty()) throw std::runtime_error(where + ": empty shape");
        if (p.point.shape.size() > kMaxShapeText)
            throw std::runtime_error(where + ": the shape has " + std::to_string(p.point.shape.size()) +
                                     " characters, at most " + std::to_string(kMaxShapeText));
        p.point.orifice_mm = parse_number(field("d"), where + " (D)");
        p.point.rotation_hz = parse_number(field("f"), where + " (f)");
        p.q_g_s = parse_number(field("q"), where + " (Q)");
        if (!trimmed(field("error")).empty()) p.error_g_s = parse_number(field("error"), where + " (error)");
        if (p.point.orifice_mm <= 0) throw std::runtime_error(where + ": D must be > 0 mm");
        if (p.point.rotation_hz < 0) throw std::runtime_error(where + ": f must be >= 0 Hz");
        if (p.q_g_s < 0) throw std::runtime_error(where + ": Q must be >= 0 g/s");
        if (p.error_g_s && *p.error_g_s < 0) throw std::runtime_error(where + ": error must be >= 0 g/s");
        points.push_back(std::move(p));
    }
    return points;
}

std::vector<ExperimentPoint> read_experiment_csv(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw std::runtime_error("cannot read experiment file " + path.string());
    constexpr std::uintmax_t kMaxBytes = 16ull << 20;  // a table of measurements is a few kB
    std::error_code ec;
    if (const auto bytes = std::filesystem::file_size(path, ec); !ec && bytes > kMaxBytes)
        throw std::runtime_error("experiment file " + path.string() + " has " + std::to_string(bytes) +
                                 " bytes, at most 16 MiB");
    std::ostringstream text;
    text << in.rdbuf();
    return parse_experiment_csv(text.str(), path.string());
}

const ShapeInfo* match_experiment_shape(const CampaignData& data, const std::string& label) {
    const std::string wanted = lower(trimmed(label));
    for (const ShapeInfo& s : data.shapes)
        if (lower(trimmed(s.label)) == wanted) return &s;
    // The first number in the label ("rods 3.3" -> 3.3), scanned by hand: std::regex recurses
    // per character and a 50 000-digit label overflowed the stack; a number of more than 12
    // characters is no aspect ratio.
    const auto digit = [&](std::size_t k) { return k < wanted.size() && std::isdigit(static_cast<unsigned char>(wanted[k])); };
    std::size_t begin = 0;
    while (begin < wanted.size() && !digit(begin)) ++begin;
    if (begin == wanted.size()) return nullptr;
    std::size_t end = begin;
    while (digit(end)) ++end;
    if (end < wanted.size() && wanted[end] == '.' && digit(end + 1))
        for (++end; digit(end);) ++end;
    if (end - begin > 12) return nullptr;
    const double ratio = std::strtod(wanted.substr(begin, end - begin).c_str(), nullptr);
    const ShapeInfo* best = nullptr;
    for (const ShapeInfo& s : data.shapes)
        if (std::abs(s.aspect_ratio - ratio) <= 0.05 && (!best || std::abs(s.aspect_ratio - ratio) < std::abs(best->aspect_ratio - ratio)))
            best = &s;
    return best;
}

}  // namespace silo::reports
