#include "reports/text_escape.hpp"

#include <cctype>

namespace silo::reports {

namespace {
bool is_dropped_control(unsigned char c) { return (c < 0x20 && c != '\t' && c != '\n') || c == 0x7f; }
}  // namespace

std::string html_escape(std::string_view text) {
    std::string out;
    out.reserve(text.size() + 16);
    for (char ch : text) {
        const auto c = static_cast<unsigned char>(ch);
        switch (ch) {
            case '&': out += "&amp;"; break;
            case '<': out += "&lt;"; break;
            case '>': out += "&gt;"; break;
            case '"': out += "&quot;"; break;
            case '\'': out += "&#39;"; break;
            default:
                if (!is_dropped_control(c)) out += ch;
        }
    }
    return out;
}

std::string latex_escape(std::string_view text) {
    std::string out;
    out.reserve(text.size() + 16);
    for (char ch : text) {
        const auto c = static_cast<unsigned char>(ch);
        switch (ch) {
            case '\\': out += "\\textbackslash{}"; break;
            case '{': out += "\\{"; break;
            case '}': out += "\\}"; break;
            case '$': out += "\\$"; break;
            case '&': out += "\\&"; break;
            case '#': out += "\\#"; break;
            case '_': out += "\\_"; break;
            case '%': out += "\\%"; break;
            case '^': out += "\\textasciicircum{}"; break;
            case '~': out += "\\textasciitilde{}"; break;
            case '<': out += "\\textless{}"; break;
            case '>': out += "\\textgreater{}"; break;
            case '|': out += "\\textbar{}"; break;
            case '"': out += "\\textquotedbl{}"; break;
            case '\n': case '\t': out += ' '; break;
            default:
                if (!is_dropped_control(c)) out += ch;
        }
    }
    return out;
}

std::string markdown_escape(std::string_view text) {
    std::string out;
    out.reserve(text.size() + 16);
    for (char ch : text) {
        const auto c = static_cast<unsigned char>(ch);
        switch (ch) {
            case '|': case '\\': case '`': case '*': case '_': case '[': case ']':
                out += '\\';
                out += ch;
                break;
            case '<': out += "&lt;"; break;
            case '>': out += "&gt;"; break;
            case '&': out += "&amp;"; break;
            case '\n': case '\t': out += ' '; break;
            default:
                if (!is_dropped_control(c)) out += ch;
        }
    }
    return out;
}

std::string gnuplot_quote(std::string_view text) {
    std::string out = "'";
    for (char ch : text) {
        const auto c = static_cast<unsigned char>(ch);
        if (ch == '\'') out += "''";
        else if (c < 0x20 || c == 0x7f) out += ' ';
        else out += ch;
    }
    out += '\'';
    return out;
}

std::string slug(std::string_view text, std::size_t max_length) {
    std::string out;
    for (char ch : text) {
        if (out.size() >= max_length) break;
        const auto c = static_cast<unsigned char>(ch);
        if (std::isalnum(c) && c < 0x80) out += static_cast<char>(std::tolower(c));
        else if (ch == '-' || ch == '_') out += ch;
        else out += '_';
    }
    if (out.empty()) out.push_back('x');  // (not out = "x": GCC 12 warns falsely, -Wrestrict)
    return out;
}

}  // namespace silo::reports
