// A report table and its four renderings: CSV (full precision, for scripts), Markdown,
// LaTeX with booktabs (for the paper) and an HTML fragment (for index.html).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace silo::reports {

struct Column {
    std::string key;    // CSV header: plain, no spaces
    std::string label;  // Markdown / HTML header (escaped when written)
    std::string latex;  // LaTeX header, written as is (may hold math); empty: the escaped label
    int decimals = -1;  // numbers: fixed decimals in Markdown / LaTeX / HTML; -1: %.4g
};

// One cell: text, a number, or empty (NaN numbers are empty too).
struct Cell {
    std::optional<std::string> text;
    std::optional<double> number;

    Cell() = default;
    Cell(std::string text) : text(std::move(text)) {}
    Cell(const char* text) : text(text) {}
    Cell(double v) : number(v) {}
    Cell(int v) : number(static_cast<double>(v)) {}
    Cell(std::optional<double> v) : number(v) {}
};

struct Table {
    std::string name;     // file stem: tables/NAME.csv, .md, .tex
    std::string title;    // caption
    std::string note;     // what the columns mean, how rows were made
    std::vector<Column> columns;
    std::vector<std::vector<Cell>> rows;

    void add_row(std::vector<Cell> cells) { rows.push_back(std::move(cells)); }
};

std::string to_csv(const Table& table);
std::string to_markdown(const Table& table);  // title as a bold line, then the pipe table
std::string to_latex(const Table& table);     // a table environment with booktabs rules
std::string to_html(const Table& table);      // <table> with a <caption>

// The text a cell shows in Markdown / LaTeX / HTML (before escaping).
std::string formatted_cell(const Cell& cell, const Column& column);

// Writes DIR/NAME.csv, .md and .tex; returns the three paths.
std::vector<std::filesystem::path> write_table_files(const Table& table, const std::filesystem::path& dir);

}  // namespace silo::reports
