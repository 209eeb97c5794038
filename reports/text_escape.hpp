// Escaping of campaign-supplied text (shape labels, task ids, file names) for every output
// format the report writes. Labels come from users' campaign files and may hold anything, so
// no label ever reaches HTML, LaTeX, Markdown or a gnuplot script without going through here.
#pragma once

#include <string>
#include <string_view>

namespace silo::reports {

// &, <, >, " and ' as entities; control characters other than tab and newline dropped.
std::string html_escape(std::string_view text);

// LaTeX text mode: \ { } $ & # ^ _ % ~ < > | " escaped so that pdflatex prints them literally.
std::string latex_escape(std::string_view text);

// A Markdown table cell: | and the characters Markdown or an HTML renderer would interpret
// (\ ` * _ [ ] < > &) escaped; line breaks become spaces.
std::string markdown_escape(std::string_view text);

// A gnuplot single-quoted string literal, quotes included: inside '...' gnuplot interprets
// nothing except '' (one quote). Control characters (a newline would end the command) become
// spaces. Use it with `noenhanced` so that ^ _ { } @ & are not read as enhanced-text markup.
std::string gnuplot_quote(std::string_view text);

// A file-name-safe slug: [a-z0-9_-], other characters as '_', at most max_length characters.
std::string slug(std::string_view text, std::size_t max_length = 40);

}  // namespace silo::reports
