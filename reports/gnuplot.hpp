// Figures drawn by gnuplot. Each figure is a data file and a script in OUT/figures/, kept so that
// people can tweak and re-run them (`cd OUT/figures && gnuplot NAME.gp`); one run of the script
// writes NAME.pdf (vector, for the paper), NAME.png (300 dpi, print quality for slides and
// manuscripts) and NAME.svg (for the HTML page). Every script loads one style file (kStyleFile:
// terminals, fonts, line styles, palette) written beside them, so that all figures match.
// Sizes are for a two-column journal page: 8.5 cm for one column, 17 cm for two.
#pragma once

#include <filesystem>
#include <initializer_list>
#include <sstream>
#include <string>
#include <vector>

namespace silo::reports {

constexpr double kSingleColumnCm = 8.5;
constexpr double kDoubleColumnCm = 17.0;
constexpr double kPngDpi = 300.0;
constexpr const char* kStyleFile = "silo_style.gp";

struct Figure {
    std::string name;     // file stem, [a-z0-9_-]
    std::string title;    // heading in the report
    std::string caption;  // what is drawn and how
    double width_cm = kSingleColumnCm;
    double height_cm = 6.5;
    std::string data;  // contents of NAME.dat
    std::string body;  // gnuplot commands that draw; the data file name is the variable `data`
};

// The full script: for each of pdf, png, svg: reset, the style file, body.
std::string gnuplot_script(const Figure& figure);
// The style file's text.
std::string style_file();

// Gnuplot's `index` blocks of one data file: blocks separated by two blank lines.
class DataBlocks {
public:
    // Starts a new block with a comment line (sanitised); returns its index.
    int begin(const std::string& comment);
    void row(std::initializer_list<double> values);
    void blank_line();  // a scan-line break inside a block (for grids drawn `with image`)
    std::string str() const { return out_.str(); }
    int blocks() const { return blocks_; }

private:
    std::ostringstream out_;
    int blocks_ = 0;
};

// Line style n (1-based; cycles after 8) defined in every script: colour-blind-safe colours
// (Okabe & Ito) with distinct filled point types.
int line_style(std::size_t index);

struct RenderedFigure {
    std::string name;
    bool ok = false;
    std::string message;  // why not, from gnuplot's log
};

struct GnuplotOptions {
    std::string program = "gnuplot";
    int jobs = 0;              // concurrent gnuplot processes; 0: one per hardware thread
    double timeout_s = 120.0;  // per figure
};

// Writes NAME.dat and NAME.gp for every figure into dir, runs gnuplot on them (several at once)
// with dir as working directory and stdout/stderr in NAME.log, and checks that NAME.pdf, .png
// and .svg came out valid. Never throws for a figure that fails: its entry says why.
std::vector<RenderedFigure> render_figures(const std::vector<Figure>& figures, const std::filesystem::path& dir,
                                           const GnuplotOptions& options = {});

// Whether a file starts like a PDF, a PNG, or is an SVG document (XML with an <svg> root).
bool looks_like_pdf(const std::filesystem::path& path);
bool looks_like_png(const std::filesystem::path& path);
bool looks_like_svg(const std::filesystem::path& path);

}  // namespace silo::reports
