// `silo report DIR --out OUT [--experiment FILE.csv] [--times T1,T2,...]`: see reports/report.hpp.
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <vector>

#include "app/commands.hpp"
#include "campaign/integrity.hpp"
#include "campaign/layout.hpp"
#include "db/campaign_db.hpp"
#include "engine/core/names.hpp"
#include "engine/io/json_file.hpp"
#include "reports/experiment.hpp"
#include "reports/report.hpp"

namespace silo::cli {
namespace {

struct ReportArgs {
    std::string campaign;
    std::string out;
    std::string experiment;
    std::string claims;
    int jobs = 0;
    std::string gnuplot = "gnuplot";
    double bulk_packing_fraction = 0.6;
    std::vector<double> times;
    double half_width = 0.5;
    std::string picture;
    bool force = false;
};

// An existing --out must be empty or an earlier report (its report.json names a campaign and its
// figures): a report writes index.html, report.md, report.json, figures/ and tables/, which in
// another directory may be the user's own. No input may lie where the report writes, --force or not.
// A directory that `silo report` wrote: its report.json names the campaign and the figures.
bool holds_earlier_report(const std::filesystem::path& dir) {
    const auto earlier = read_json_file(dir / "report.json");
    return earlier && earlier->is_object() && earlier->contains("campaign") && earlier->contains("figures");
}

std::string report_out_problem(const ReportArgs& args) {
    namespace fs = std::filesystem;
    const fs::path out = args.out;
    std::error_code ec;
    if (!fs::exists(out, ec)) return "";
    if (!fs::is_directory(out, ec)) return "--out '" + args.out + "' exists and is not a directory";
    const auto folder_of = [](const fs::path& file) { return file.has_parent_path() ? file.parent_path() : fs::path("."); };
    const fs::path campaign_dir =
        fs::is_directory(args.campaign, ec) ? fs::path(args.campaign) : folder_of(args.campaign);
    for (const fs::path& written : {out, out / "figures", out / "tables"}) {
        if (fs::equivalent(written, campaign_dir, ec))
            return "--out '" + args.out + "' is the campaign directory: choose another directory";
        for (const std::string& input : {args.experiment, args.claims, args.picture})
            if (!input.empty() && fs::equivalent(folder_of(input), written, ec))
                return "--out '" + args.out + "' holds the input '" + input +
                       "', which the report could overwrite: choose another directory";
    }
    if (args.force || fs::is_empty(out, ec) || holds_earlier_report(out)) return "";
    std::string example;
    for (const auto& entry : fs::directory_iterator(out, ec)) {
        example = entry.path().filename().string();
        break;
    }
    return "--out '" + args.out + "' exists and is not a report directory (it holds '" + example +
           "'): give a new or empty directory, or pass --force to write into it";
}

// Hashing every run.h5 of a paper campaign would take minutes: files above this size are
// compared by size only here (`silo campaign status --check` hashes them all).
constexpr std::uint64_t kHashedArtifactBytes = 64ull << 20;

// The database must be sound, and the recorded artifacts the report reads unchanged: a field
// map drawn from a cg_fields.h5 rewritten after the campaign recorded it would not be the
// campaign's result. Returns false (after saying why) when the report must not be made.
bool check_campaign_data(const std::filesystem::path& given) {
    namespace fs = std::filesystem;
    const fs::path database = fs::is_directory(given) ? campaign::layout::database(given) : given;
    const fs::path dir = fs::is_directory(given) ? given : given.parent_path();
    try {
        campaign::require_sound_database(database);
        db::CampaignDb db = db::CampaignDb::open(database);
        // The report opens run files by the paths the database holds: one that is not the
        // campaign's (an id "../../x", an artifact "/etc/passwd") refuses the whole report.
        if (const auto refused = campaign::refused_database_paths(dir, db); !refused.empty())
            throw std::runtime_error(std::to_string(refused.size()) + (refused.size() == 1 ? " path" : " paths") +
                                     " in " + database.string() +
                                     " refused, nothing read or written: " + refused.front());
        if (const std::string where = campaign::first_text_not_utf8(db); !where.empty())
            throw std::runtime_error(database.string() + ": " + where +
                                     " is not valid UTF-8 text; the report is not made from it");
        const campaign::ArtifactCheck check = campaign::check_artifacts(dir, db, kHashedArtifactBytes);
        for (const std::string& changed : check.changed)
            std::cerr << "silo report: warning: artifact " << printable(changed, 300) << "\n";
        if (!check.changed.empty())
            std::cerr << "silo report: warning: " << check.changed.size() << " of " << check.checked
                      << " artifacts changed after the campaign recorded them; the report uses the files as they are now\n";
        // A campaign packed without its outputs (`campaign pack`) lacks run files by design: the
        // report is made from the database and the analysis outputs, and says what it could not draw.
        if (!check.absent.empty())
            std::cerr << "silo report: note: " << check.absent.size() << " of " << check.checked
                      << " recorded artifacts are not in this directory (packed without --with-outputs, or removed), e.g. "
                      << printable(check.absent.front(), 200) << "\n";
    } catch (const std::exception& e) {
        std::cerr << "silo: " << printable(e.what()) << "\n";
        return false;
    }
    return true;
}

// The checks made before anything is written: false (after saying why) when the report must not
// be made.
bool report_can_start(const ReportArgs& args) {
    // Each instant is a field map of every run with CG files: 200 of them write 200 MB.
    constexpr std::size_t kMaxInstants = 24;
    if (args.times.size() > kMaxInstants) {
        std::cerr << "silo: --times: " << args.times.size() << " instants, at most " << kMaxInstants << "\n";
        return false;
    }
    if (const std::string problem = report_out_problem(args); !problem.empty()) {
        std::cerr << "silo: " << printable(problem) << "\n";
        return false;
    }
    if (!check_campaign_data(args.campaign)) return false;
    // The experiment table is read before anything is written: a bad one leaves no half report.
    if (!args.experiment.empty()) {
        try {
            (void)reports::read_experiment_csv(args.experiment);
        } catch (const std::exception& e) {
            std::cerr << "silo: --experiment " << printable(e.what(), 300) << "\n";
            return false;
        }
    }
    return true;
}

reports::ReportOptions report_options(const ReportArgs& args) {
    reports::ReportOptions options;
    options.campaign = args.campaign;
    options.out = args.out;
    if (!args.experiment.empty()) options.experiment = args.experiment;
    if (!args.claims.empty()) options.claims = args.claims;
    options.gnuplot.jobs = args.jobs;
    options.gnuplot.program = args.gnuplot;
    options.summary.bulk_packing_fraction = args.bulk_packing_fraction;
    options.fields.times = args.times;
    options.fields.half_width = args.half_width;
    if (!args.picture.empty()) options.picture_run_file = args.picture;
    return options;
}

// The report is written into a staging directory beside --out and moved into place whole: a
// report that fails half-way leaves the earlier one (or nothing) where it was, and a figure
// the new report no longer draws does not linger from the old one. With --force into a
// directory of other files the report is written in place: that directory is not the
// report's to replace. Nullopt (after saying why) when no report was written.
std::optional<reports::ReportOutcome> write_report_into_place(const ReportArgs& args, reports::ReportOptions options) {
    namespace fs = std::filesystem;
    fs::path out = args.out;
    if (out.filename().empty()) out = out.parent_path();  // "dir/"
    std::error_code ec;
    const bool in_place = fs::exists(out, ec) && !fs::is_empty(out, ec) && !holds_earlier_report(out);
    const fs::path parent = out.has_parent_path() ? out.parent_path() : fs::path(".");
    fs::path staging;
    if (!in_place) {
        std::string name = (parent / ("." + out.filename().string() + ".report-XXXXXX")).string();
        if (!::mkdtemp(name.data())) {
            std::cerr << "silo: --out '" << printable(args.out, 200)
                      << "': cannot create a staging directory beside it\n";
            return std::nullopt;
        }
        staging = name;
        options.out = staging;
    }
    reports::ReportOutcome outcome;
    try {
        outcome = reports::write_report(options);
        if (!in_place) {
            if (fs::exists(out)) {
                std::string old = (parent / ("." + out.filename().string() + ".old-XXXXXX")).string();
                if (!::mkdtemp(old.data())) throw std::runtime_error("cannot set the earlier report aside");
                fs::rename(out, old);  // onto the empty directory just made
                fs::rename(staging, out);
                fs::remove_all(old, ec);
            } else {
                fs::rename(staging, out);
            }
            outcome.index_html = out / "index.html";
        }
    } catch (const std::exception& e) {
        if (!staging.empty()) fs::remove_all(staging, ec);
        std::cerr << "silo: " << printable(e.what(), 300) << "\n";
        return std::nullopt;
    }
    return outcome;
}

void print_report_outcome(const reports::ReportOutcome& outcome) {
    std::size_t drawn = 0;
    for (const auto& f : outcome.figures) drawn += f.ok;
    std::cout << outcome.index_html.string() << "\n";
    std::cerr << "silo report: " << drawn << " figures, " << outcome.tables.size() << " tables, "
              << outcome.missing.size() << " figures missing" << (outcome.partial ? " (partial report)" : "") << ", "
              << outcome.seconds << " s\n";
    for (const auto& m : outcome.missing)
        std::cerr << "  missing " << printable(m.name, 100) << ": " << printable(m.reason, 300) << "\n";
}

int run_report(const ReportArgs& args) {
    if (!report_can_start(args)) return 2;
    const std::optional<reports::ReportOutcome> outcome = write_report_into_place(args, report_options(args));
    if (!outcome) return 2;
    print_report_outcome(*outcome);
    return 0;
}

}  // namespace

void register_report(CLI::App& app) {
    auto args = std::make_shared<ReportArgs>();
    CLI::App* sub = app.add_subcommand("report", "Figures, tables and the paper comparison of a campaign");
    sub->add_option("dir", args->campaign, "Campaign directory (or its campaign.db)")->required()->check(CLI::ExistingPath);
    sub->add_option("--out", args->out, "Report directory to write (index.html, report.md, figures/, tables/)")->required();
    sub->add_option("--experiment", args->experiment, "Measured flow rates: CSV with columns shape, D, f, Q, error "
                                                      "(mm, Hz, g/s)")->check(CLI::ExistingFile);
    sub->add_option("--claims", args->claims, "Reference claims (JSON) instead of the built-in paper_claims.json")
        ->check(CLI::ExistingFile);
    sub->add_option("--jobs", args->jobs, "gnuplot processes at once (0 = one per core)")->check(CLI::NonNegativeNumber);
    sub->add_option("--gnuplot", args->gnuplot, "gnuplot executable");
    sub->add_option("--bulk-packing-fraction", args->bulk_packing_fraction,
                    "rho_b / rho_p in the Beverloo fit (only C depends on it)")->check(CLI::Range(0.01, 1.0));
    sub->add_option("--times", args->times, "Instants of the field maps (s since the discharge started), e.g. "
                                            "0.5,2,4 as in the paper; default: the CG files' frames")
        ->delimiter(',')
        ->check(CLI::NonNegativeNumber);
    sub->add_option("--half-width", args->half_width, "Each instant averages [t - h, t + h); h in s, default 0.5")
        ->check(CLI::PositiveNumber);
    sub->add_option("--picture", args->picture, "Run file (run.h5) for Fig. 1 when the campaign's own run files are "
                                                "not in DIR (a short discharge from the same fill)")
        ->check(CLI::ExistingFile);
    sub->add_flag("--force", args->force, "Write into an existing --out that is not an earlier report");
    sub->callback([args] { set_exit_code(run_report(*args)); });
}

}  // namespace silo::cli
