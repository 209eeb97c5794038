#include "reports/report.hpp"

#include <chrono>
#include <ctime>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "engine/version.hpp"
#include "reports/claims.hpp"
#include "reports/field_bin_figures.hpp"
#include "reports/field_figures.hpp"
#include "reports/report_tables.hpp"
#include "reports/text_escape.hpp"

namespace silo::reports {

namespace fs = std::filesystem;

namespace {

void write_text(const fs::path& path, const std::string& text) {
    std::ofstream out(path, std::ios::binary);
    out << text;
    if (!out) throw std::runtime_error("cannot write " + path.string());
}

std::string utc_now() {
    const std::time_t t = std::time(nullptr);
    std::tm tm{};
    gmtime_r(&t, &tm);
    char b[32];
    std::strftime(b, sizeof b, "%Y-%m-%d %H:%M UTC", &tm);
    return b;
}

// One table of the report with the files it was written to (relative to OUT).
struct WrittenTable {
    Table table;
    std::string section;
};

std::string status_line(const CampaignSummary& summary, const std::vector<MissingFigure>& missing) {
    const db::StateCounts& d = summary.data.discharges;
    std::ostringstream out;
    if (summary.data.complete() && missing.empty()) {
        out << "Complete: all " << d.total() << " discharges are done.";
    } else {
        out << "Partial report: " << d.done << " of " << d.total() << " discharges done (" << d.pending << " pending, "
            << d.running << " running, " << d.failed << " failed); fills: " << summary.data.fills.done << " of "
            << summary.data.fills.total() << " done";
        if (!missing.empty()) out << "; " << missing.size() << " figure(s) missing (listed below)";
        out << ".";
    }
    return out.str();
}

std::string html_page(const CampaignSummary& summary, const std::vector<Figure>& figures,
                      const std::vector<RenderedFigure>& rendered, const std::vector<MissingFigure>& missing,
                      const std::vector<WrittenTable>& tables, bool partial) {
    std::ostringstream h;
    const std::string name = summary.data.name.empty() ? summary.data.directory.filename().string() : summary.data.name;
    h << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>silo report: " << html_escape(name)
      << "</title>\n<style>\n"
      << "body{font-family:system-ui,sans-serif;max-width:72rem;margin:2rem auto;padding:0 1rem;color:#222}\n"
      << "figure{margin:1.5rem 0;} figure img{max-width:100%;width:36rem;border:1px solid #ddd;background:#fff}\n"
      << "figcaption{max-width:48rem;font-size:.9rem} table{border-collapse:collapse;margin:1rem 0;font-size:.85rem}\n"
      << "th,td{border-bottom:1px solid #ccc;padding:.2rem .5rem;text-align:left;vertical-align:top} td.num{text-align:right}\n"
      << "caption{text-align:left;font-weight:bold;padding:.3rem 0} .note{font-size:.85rem;color:#555;max-width:60rem}\n"
      << ".partial{background:#fff4d6;border:1px solid #e0b84b;padding:.6rem} .complete{background:#e6f4e6;"
      << "border:1px solid #7bb67b;padding:.6rem} .files a{margin-right:.6rem}\n"
      << ".agrees{color:#17702a;font-weight:bold} .disagrees{color:#b3261e;font-weight:bold} .not-enough-data{color:#777} .consistent{color:#4a6b8a}\n"
      << "</style>\n</head>\n<body>\n";
    h << "<h1>Campaign " << html_escape(name) << "</h1>\n";
    h << "<p>Generated " << html_escape(utc_now()) << " by silo " << html_escape(kSiloVersion) << " from <code>"
      << html_escape(summary.data.database.string()) << "</code>.</p>\n";
    h << "<p class=\"" << (partial ? "partial" : "complete") << "\">" << html_escape(status_line(summary, missing))
      << "</p>\n";
    h << "<nav><a href=\"#figures\">Figures</a> · <a href=\"#tables\">Tables</a> · <a href=\"#claims\">Claims</a> · "
      << "<a href=\"#missing\">What is missing</a> · <a href=\"report.md\">Markdown version</a></nav>\n";

    h << "<h2 id=\"figures\">Figures</h2>\n";
    for (std::size_t i = 0; i < figures.size(); ++i) {
        if (!rendered[i].ok) continue;
        const std::string stem = "figures/" + html_escape(figures[i].name);
        h << "<figure id=\"" << html_escape(figures[i].name) << "\">\n<img src=\"" << stem << ".svg\" alt=\""
          << html_escape(figures[i].title) << "\">\n<figcaption><b>" << html_escape(figures[i].title) << ".</b> "
          << html_escape(figures[i].caption) << "<br><span class=\"files\"><a href=\"" << stem << ".pdf\">PDF</a><a href=\""
          << stem << ".png\">PNG</a><a href=\"" << stem << ".svg\">SVG</a><a href=\"" << stem << ".gp\">gnuplot script</a><a href=\""
          << stem << ".dat\">data</a></span></figcaption>\n</figure>\n";
    }
    if (!missing.empty()) {
        h << "<h3>Figures not drawn</h3>\n<ul>\n";
        for (const MissingFigure& m : missing)
            h << "<li><b>" << html_escape(m.title) << "</b> (" << html_escape(m.name) << "): " << html_escape(m.reason) << "</li>\n";
        h << "</ul>\n";
    }
    std::string section;
    for (const WrittenTable& w : tables) {
        if (w.section != section) {
            section = w.section;
            const std::string id = section == "Claims" ? "claims" : section == "What is missing" ? "missing" : "tables";
            h << "<h2 id=\"" << id << "\">" << html_escape(section) << "</h2>\n";
        }
        std::string html = to_html(w.table);
        if (w.table.name == "claims") {
            // Colour the verdict cells.
            for (const char* v : {"agrees", "disagrees", "not enough data", "consistent"}) {
                const std::string cell = std::string("<td>") + v + "</td>";
                const std::string cls = std::string(v) == "not enough data" ? "not-enough-data" : v;
                for (std::size_t p = html.find(cell); p != std::string::npos; p = html.find(cell, p + 1))
                    html.replace(p, cell.size(), "<td class=\"" + cls + "\">" + v + "</td>");
            }
        }
        const std::string stem = "tables/" + html_escape(slug(w.table.name, 60));
        h << html << "<p class=\"files\"><a href=\"" << stem << ".csv\">CSV</a><a href=\"" << stem << ".md\">Markdown</a><a href=\""
          << stem << ".tex\">LaTeX</a></p>\n";
    }
    h << "</body>\n</html>\n";
    return h.str();
}

std::string markdown_page(const CampaignSummary& summary, const std::vector<Figure>& figures,
                          const std::vector<RenderedFigure>& rendered, const std::vector<MissingFigure>& missing,
                          const std::vector<WrittenTable>& tables) {
    std::ostringstream m;
    const std::string name = summary.data.name.empty() ? summary.data.directory.filename().string() : summary.data.name;
    m << "# Campaign " << markdown_escape(name) << "\n\n";
    m << "Generated " << utc_now() << " by silo " << kSiloVersion << " from `" << summary.data.database.string()
      << "`.\n\n";
    m << "> " << markdown_escape(status_line(summary, missing)) << "\n\n## Figures\n\n";
    for (std::size_t i = 0; i < figures.size(); ++i) {
        if (!rendered[i].ok) continue;
        const std::string stem = "figures/" + figures[i].name;
        m << "### " << markdown_escape(figures[i].title) << "\n\n![" << markdown_escape(figures[i].title) << "](" << stem
          << ".png)\n\n" << markdown_escape(figures[i].caption) << " Files: [PDF](" << stem << ".pdf), [SVG](" << stem
          << ".svg), [script](" << stem << ".gp), [data](" << stem << ".dat).\n\n";
    }
    if (!missing.empty()) {
        m << "### Figures not drawn\n\n";
        for (const MissingFigure& f : missing)
            m << "- **" << markdown_escape(f.title) << "** (" << markdown_escape(f.name) << "): " << markdown_escape(f.reason) << "\n";
        m << "\n";
    }
    std::string section;
    for (const WrittenTable& w : tables) {
        if (w.section != section) m << "## " << (section = w.section) << "\n\n";
        const std::string stem = "tables/" + slug(w.table.name, 60);
        m << to_markdown(w.table) << "\nFiles: [CSV](" << stem << ".csv), [LaTeX](" << stem << ".tex).\n\n";
    }
    return m.str();
}

}  // namespace

ReportOutcome write_report(const ReportOptions& options) {
    const auto start = std::chrono::steady_clock::now();
    std::vector<ExperimentPoint> experiment;
    if (options.experiment) experiment = read_experiment_csv(*options.experiment);
    const nlohmann::json reference = options.claims ? read_paper_claims(*options.claims) : builtin_paper_claims();
    const CampaignSummary summary = summarize(load_campaign(options.campaign), std::move(experiment), options.summary);

    const fs::path figure_dir = options.out / "figures", table_dir = options.out / "tables";
    fs::create_directories(figure_dir);
    fs::create_directories(table_dir);

    FigurePlan plan;
    add_silo_picture(summary, plan, options.picture_run_file, options.fields.times);
    add_flow_rate_vs_frequency(summary, plan);
    add_drop_and_rise(summary, plan);
    add_flow_rate_vs_orifice(summary, plan);
    FieldFigureResult fields = add_field_maps(summary, plan, options.fields);
    add_field_bin_maps(summary, plan, options.fields);
    fields.bottom_angles = measure_bottom_angles(summary);
    add_orifice_averages(summary, plan);
    add_acceleration_profiles(summary, plan);

    ReportOutcome outcome;
    outcome.figures = render_figures(plan.figures, figure_dir, options.gnuplot);
    outcome.missing = plan.missing;
    for (std::size_t i = 0; i < plan.figures.size(); ++i)
        if (!outcome.figures[i].ok)
            outcome.missing.push_back({plan.figures[i].name, plan.figures[i].title, "gnuplot failed: " + outcome.figures[i].message});

    const std::vector<ClaimResult> claims = judge_claims(reference, summary, fields);
    std::vector<WrittenTable> tables = {
        {progress_table(summary), "Tables"},  {flow_rate_table(summary), "Tables"},
        {drop_rise_table(summary), "Tables"}, {drop_rise_relative_table(summary), "Tables"},
        {power_law_table(summary), "Tables"}, {exponential_table(summary), "Tables"},
        {beverloo_table(summary), "Tables"},  {janda_table(summary), "Tables"},
        {orifice_table(summary), "Tables"},   {aeff_table(summary), "Tables"},
    };
    if (!summary.experiment.empty()) tables.push_back({experiment_table(summary), "Tables"});
    tables.push_back({claims_table(claims), "Claims"});
    tables.push_back({missing_points_table(summary), "What is missing"});
    tables.push_back({failed_tasks_table(summary), "What is missing"});
    for (const WrittenTable& w : tables) {
        write_table_files(w.table, table_dir);
        outcome.tables.emplace_back(w.table.name, w.table.rows.size());
    }

    outcome.partial = !summary.data.complete() || !outcome.missing.empty();
    outcome.index_html = options.out / "index.html";
    outcome.report_md = options.out / "report.md";
    outcome.report_json = options.out / "report.json";
    write_text(outcome.index_html,
               html_page(summary, plan.figures, outcome.figures, outcome.missing, tables, outcome.partial));
    write_text(outcome.report_md, markdown_page(summary, plan.figures, outcome.figures, outcome.missing, tables));

    outcome.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    nlohmann::json j;
    j["campaign"] = summary.data.name;
    j["partial"] = outcome.partial;
    j["discharges"] = {{"pending", summary.data.discharges.pending},
                       {"running", summary.data.discharges.running},
                       {"done", summary.data.discharges.done},
                       {"failed", summary.data.discharges.failed}};
    j["fills"] = {{"pending", summary.data.fills.pending},
                  {"running", summary.data.fills.running},
                  {"done", summary.data.fills.done},
                  {"failed", summary.data.fills.failed}};
    j["figures"] = nlohmann::json::array();
    for (const RenderedFigure& f : outcome.figures)
        if (f.ok)
            j["figures"].push_back({{"name", f.name},
                                    {"files", {"figures/" + f.name + ".pdf", "figures/" + f.name + ".png", "figures/" + f.name + ".svg",
                                               "figures/" + f.name + ".gp", "figures/" + f.name + ".dat"}}});
    j["missing_figures"] = nlohmann::json::array();
    for (const MissingFigure& m : outcome.missing) j["missing_figures"].push_back({{"name", m.name}, {"reason", m.reason}});
    j["tables"] = nlohmann::json::array();
    for (const auto& [name, rows] : outcome.tables) j["tables"].push_back({{"name", name}, {"rows", rows}});
    j["claims"] = nlohmann::json::array();
    for (const ClaimResult& c : claims)
        j["claims"].push_back({{"id", c.id}, {"verdict", to_string(c.verdict)}, {"campaign", c.campaign_value}});
    j["seconds"] = outcome.seconds;
    write_text(outcome.report_json, j.dump(2) + "\n");
    return outcome;
}

}  // namespace silo::reports
