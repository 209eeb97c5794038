#include "reports/gnuplot.hpp"

#include <signal.h>
#include <sys/wait.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <list>
#include <stdexcept>
#include <thread>

#include "process/child_process.hpp"

namespace silo::reports {

namespace fs = std::filesystem;

namespace {

constexpr const char* kFont = "Helvetica";  // cairo falls back to the closest installed sans

struct Style {
    const char* colour;
    int point_type;
};
// Okabe & Ito's colour-blind-safe palette (yellow replaced by black, which reads on white).
constexpr Style kStyles[] = {{"#0072B2", 7}, {"#D55E00", 5}, {"#009E73", 9}, {"#CC79A7", 13},
                             {"#E69F00", 11}, {"#56B4E9", 7}, {"#000000", 5}, {"#999999", 9}};

std::string format(const char* fmt, double a, double b) {
    char buffer[128];
    std::snprintf(buffer, sizeof buffer, fmt, a, b);
    return buffer;
}

void write_file(const fs::path& path, const std::string& text) {
    std::ofstream out(path, std::ios::binary);
    out << text;
    if (!out) throw std::runtime_error("cannot write " + path.string());
}

std::string read_head(const fs::path& path, std::size_t bytes) {
    std::ifstream in(path, std::ios::binary);
    std::string head(bytes, '\0');
    in.read(head.data(), static_cast<std::streamsize>(bytes));
    head.resize(static_cast<std::size_t>(in.gcount()));
    return head;
}

std::string log_tail(const fs::path& path) {
    std::ifstream in(path);
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (text.size() > 600) text = "..." + text.substr(text.size() - 600);
    for (char& c : text)
        if (c == '\n') c = ' ';
    return text;
}

// Text for a comment line: control characters (a newline would end the comment) as spaces.
std::string one_line(std::string text) {
    for (char& c : text)
        if (static_cast<unsigned char>(c) < 0x20) c = ' ';
    return text;
}

// One running gnuplot.
struct Job {
    std::size_t figure;
    ChildProcess process;
    std::chrono::steady_clock::time_point started;
};

// Starts gnuplot NAME.gp in dir, stdout and stderr to NAME.log (started afresh).
ChildProcess spawn_gnuplot(const std::string& program, const fs::path& dir, const std::string& name) {
    ChildSpec spec;
    spec.executable = program;
    spec.args = {name + ".gp"};
    spec.working_dir = dir;
    spec.log_file = dir / (name + ".log");
    spec.append_to_log = false;
    spec.find_in_path = true;
    spec.tied_to_parent = false;
    return ChildProcess::spawn(spec);
}

// Why gnuplot could not be started, for the figure's entry.
std::string start_failure(const std::string& program, const std::exception& failure) {
    const auto* not_started = dynamic_cast<const ChildNotStarted*>(&failure);
    return "cannot run " + program + ": " + (not_started ? std::strerror(not_started->error()) : failure.what());
}

RenderedFigure check_outputs(const fs::path& dir, const std::string& name, int exit_status) {
    RenderedFigure r{name, true, ""};
    std::string problems;
    if (!looks_like_pdf(dir / (name + ".pdf"))) problems += " no valid PDF;";
    if (!looks_like_png(dir / (name + ".png"))) problems += " no valid PNG;";
    if (!looks_like_svg(dir / (name + ".svg"))) problems += " no valid SVG;";
    if (exit_status != 0) problems += " gnuplot exit status " + std::to_string(exit_status) + ";";
    if (!problems.empty()) {
        r.ok = false;
        r.message = problems.substr(1) + " log: " + log_tail(dir / (name + ".log"));
    }
    return r;
}

}  // namespace

int line_style(std::size_t index) { return static_cast<int>(index % std::size(kStyles)) + 1; }

int DataBlocks::begin(const std::string& comment) {
    if (blocks_ > 0) out_ << "\n\n";
    std::string line = comment;
    for (char& c : line)
        if (static_cast<unsigned char>(c) < 0x20) c = ' ';
    out_ << "# [" << blocks_ << "] " << line << "\n";
    return blocks_++;
}

void DataBlocks::row(std::initializer_list<double> values) {
    bool first = true;
    for (double v : values) {
        char b[32];
        if (std::isfinite(v)) std::snprintf(b, sizeof b, "%.8g", v);
        else std::snprintf(b, sizeof b, "NaN");
        out_ << (first ? "" : " ") << b;
        first = false;
    }
    out_ << "\n";
}

void DataBlocks::blank_line() { out_ << "\n"; }

std::string style_file() {
    std::ostringstream s;
    s << "# The look of every figure of this report, loaded by each NAME.gp after it set fmt (pdf, png\n"
      << "# or svg), width_cm and height_cm. Edit here to restyle them all.\n"
      << "dpi = " << kPngDpi << "\n"
      << "if (fmt eq \"pdf\") { set terminal pdfcairo enhanced color size width_cm/2.54, height_cm/2.54 font \""
      << kFont << ",8\" linewidth 1 }\n"
      << "if (fmt eq \"png\") { set terminal pngcairo enhanced color size int(width_cm/2.54*dpi+0.5), "
         "int(height_cm/2.54*dpi+0.5) font \"" << kFont << ",8\" fontscale dpi/72 linewidth dpi/72 }\n"
      << "if (fmt eq \"svg\") { set terminal svg enhanced size width_cm/2.54*72, height_cm/2.54*72 font \"" << kFont
      << ",8\" background rgb '#ffffff' }\n";
    for (std::size_t i = 0; i < std::size(kStyles); ++i)
        s << "set style line " << i + 1 << " lc rgb '" << kStyles[i].colour << "' pt " << kStyles[i].point_type
          << " ps 0.45 lw 1.2\n";
    s << "set style line 100 lc rgb '#000000' dt 2 lw 1\n"      // reference lines
      << "set style line 101 lc rgb '#000000' pt 6 ps 0.6 lw 1\n"  // experiment: open circles
      << "set tics scale 0.6 font \",7\"\nset key samplen 1.5 spacing 0.9 font \",6\"\n"
      // Viridis (perceptually uniform, readable in grey) for every colour map.
      << "set palette defined (0 '#440154', 1 '#3b528b', 2 '#21918c', 3 '#5ec962', 4 '#fde725')\n";
    return s.str();
}

std::string gnuplot_script(const Figure& figure) {
    std::ostringstream s;
    s << "# " << one_line(figure.title) << "\n"
      << "# Written by `silo report`. Edit freely; `gnuplot " << figure.name << ".gp` in this folder rewrites\n"
      << "# " << figure.name << ".pdf (vector, " << figure.width_cm << " cm wide), " << figure.name << ".png ("
      << kPngDpi << " dpi) and " << figure.name << ".svg from " << figure.name << ".dat; " << kStyleFile
      << " holds the style.\n"
      << "set encoding utf8\n"
      << "data = '" << figure.name << ".dat'\n"
      << format("width_cm = %.3f; height_cm = %.3f\n", figure.width_cm, figure.height_cm)
      << "do for [fmt in \"pdf png svg\"] {\n"
      << "reset\n"
      << "load '" << kStyleFile << "'\n"
      << "set output '" << figure.name << ".'.fmt\n"
      << figure.body << "\nset output\n}\n";
    return s.str();
}

bool looks_like_pdf(const fs::path& path) { return read_head(path, 5) == "%PDF-"; }

bool looks_like_png(const fs::path& path) { return read_head(path, 8) == "\x89PNG\r\n\x1a\n"; }

bool looks_like_svg(const fs::path& path) {
    const std::string head = read_head(path, 4096);
    const auto root = head.find("<svg");
    if (root == std::string::npos || head.find("<?xml") != 0) return false;
    // The whole document must be closed, else gnuplot died while writing it.
    std::ifstream in(path, std::ios::binary);
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    return text.rfind("</svg>") != std::string::npos;
}

std::vector<RenderedFigure> render_figures(const std::vector<Figure>& figures, const fs::path& dir,
                                           const GnuplotOptions& options) {
    fs::create_directories(dir);
    write_file(dir / kStyleFile, style_file());
    for (const Figure& figure : figures) {
        write_file(dir / (figure.name + ".dat"), figure.data);
        write_file(dir / (figure.name + ".gp"), gnuplot_script(figure));
        for (const char* ext : {".pdf", ".png", ".svg"}) fs::remove(dir / (figure.name + ext));
    }
    std::vector<RenderedFigure> results(figures.size());
    const int jobs = options.jobs > 0 ? options.jobs : std::max(1u, std::thread::hardware_concurrency());
    std::list<Job> running;  // erased from the middle; a ChildProcess is not assignable
    std::size_t next = 0;
    while (next < figures.size() || !running.empty()) {
        while (next < figures.size() && static_cast<int>(running.size()) < jobs) {
            try {
                running.push_back(
                    {next, spawn_gnuplot(options.program, dir, figures[next].name), std::chrono::steady_clock::now()});
            } catch (const std::exception& e) {
                results[next] = {figures[next].name, false, start_failure(options.program, e)};
            }
            ++next;
        }
        bool progressed = false;
        for (auto it = running.begin(); it != running.end();) {
            const std::optional<int> status = it->process.poll();
            const double age = std::chrono::duration<double>(std::chrono::steady_clock::now() - it->started).count();
            if (!status && age > options.timeout_s) {
                it->process.kill(SIGKILL);
                it->process.wait();
                results[it->figure] = {figures[it->figure].name, false, "gnuplot timed out"};
            } else if (!status) {
                ++it;
                continue;
            } else {
                const int exit_status = WIFEXITED(*status) ? WEXITSTATUS(*status) : 128 + WTERMSIG(*status);
                results[it->figure] = check_outputs(dir, figures[it->figure].name, exit_status);
            }
            it = running.erase(it);
            progressed = true;
        }
        if (!progressed && !running.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return results;
}

}  // namespace silo::reports
