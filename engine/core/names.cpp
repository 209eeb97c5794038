#include "engine/core/names.hpp"

#include <algorithm>
#include <cstdio>

namespace silo {
namespace {

bool alnum(char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9'); }

// The characters of a component: portable file-name characters (POSIX), safe unquoted in a
// shell word, an #SBATCH line, HTML and a terminal.
bool safe(char c) { return alnum(c) || c == '-' || c == '_' || c == '.'; }

bool component_ok(std::string_view part) {
    if (part.empty() || part.size() > kMaxNameLength) return false;
    // A leading '.' makes "." and ".." (and hidden files); a leading '-' reads as an option.
    if (!alnum(part.front())) return false;
    for (char c : part)
        if (!safe(c)) return false;
    return true;
}

}  // namespace

std::string name_rule_text(NameRule rule) {
    const std::string component = "1 to " + std::to_string(kMaxNameLength) +
                                  " letters, digits, '-', '_' or '.', starting with a letter or digit";
    if (rule == NameRule::component) return component;
    return "parts of " + component + ", joined by '/' (at most " + std::to_string(kMaxLabelLength) +
           " characters)";
}

std::optional<std::string> name_problem(std::string_view name, NameRule rule) {
    if (rule == NameRule::component) {
        if (!component_ok(name)) return "must be " + name_rule_text(rule) + " (no path separators)";
        return std::nullopt;
    }
    const std::string why = "must be " + name_rule_text(rule);
    if (name.empty() || name.size() > kMaxLabelLength) return why;
    std::size_t begin = 0;
    while (true) {
        const std::size_t slash = name.find('/', begin);
        const std::string_view part = name.substr(begin, slash == std::string_view::npos ? slash : slash - begin);
        if (!component_ok(part)) return why;
        if (slash == std::string_view::npos) return std::nullopt;
        begin = slash + 1;
    }
}

std::string printable(std::string_view text, std::size_t max_length) {
    std::string out;
    out.reserve(std::min(text.size(), max_length) + 8);
    auto escape = [&](unsigned char c) {
        char hex[8];
        std::snprintf(hex, sizeof hex, "\\x%02x", c);
        out += hex;
    };
    std::size_t k = 0;
    while (k < text.size()) {
        if (out.size() >= max_length) {
            out += "...";
            break;
        }
        const auto c = static_cast<unsigned char>(text[k]);
        if (c < 0x20 || c == 0x7f) {
            escape(c);
            ++k;
            continue;
        }
        if (c < 0x80) {
            out += static_cast<char>(c);
            ++k;
            continue;
        }
        // A UTF-8 sequence is kept whole when it is valid and not a C1 control (U+0080 to
        // U+009F: 0xC2 0x80..0x9F, where 0xC2 0x9B is a one-character CSI to some terminals).
        const std::size_t length = c >= 0xf0 && c < 0xf5 ? 4 : c >= 0xe0 ? 3 : c >= 0xc2 ? 2 : 0;
        bool valid = length > 0 && k + length <= text.size() && length <= 4 && c < 0xf5;
        for (std::size_t m = 1; valid && m < length; ++m)
            valid = (static_cast<unsigned char>(text[k + m]) & 0xc0) == 0x80;
        if (valid && c == 0xc2 && static_cast<unsigned char>(text[k + 1]) < 0xa0) valid = false;
        if (!valid) {
            escape(c);
            ++k;
            continue;
        }
        out.append(text.substr(k, length));
        k += length;
    }
    return out;
}

}  // namespace silo
