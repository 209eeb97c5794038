// `silo report`: a campaign database turned into paper material. Writes into OUT:
//   index.html     the report (opens from disk: figures are files beside it, linked relatively)
//   report.md      the same in Markdown
//   report.json    what was produced and what is missing, for scripts and tests
//   figures/       NAME.pdf / .png / .svg with the NAME.gp script and NAME.dat data of each figure
//   tables/        NAME.csv / .md / .tex of each table
// docs/reports.md describes the contents, the fits and how the claims are judged.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "reports/field_figures.hpp"
#include "reports/figures.hpp"
#include "reports/gnuplot.hpp"
#include "reports/summary.hpp"

namespace silo::reports {

struct ReportOptions {
    std::filesystem::path campaign;  // campaign directory, or its database file
    std::filesystem::path out;
    std::optional<std::filesystem::path> experiment;  // measured Q, see experiment.hpp
    std::optional<std::filesystem::path> claims;      // reference data other than the built-in
    GnuplotOptions gnuplot;
    SummaryOptions summary;
    FieldMapOptions fields;  // the colour maps: instants, window, groups drawn
    // Fig. 1 from this run file instead of the campaign's (whose run files may not travel with
    // the database); the caption names it.
    std::optional<std::filesystem::path> picture_run_file;
};

struct ReportOutcome {
    std::filesystem::path index_html, report_md, report_json;
    std::vector<RenderedFigure> figures;  // drawn (ok) or failed in gnuplot
    std::vector<MissingFigure> missing;   // not drawn for lack of data (and failed ones)
    std::vector<std::pair<std::string, std::size_t>> tables;  // name, rows
    bool partial = false;  // tasks not done, or figures missing
    double seconds = 0.0;
};

// Throws std::runtime_error when the campaign cannot be read, the experiment file is
// malformed, or OUT cannot be written. Missing data never throws: it is reported.
ReportOutcome write_report(const ReportOptions& options);

}  // namespace silo::reports
