// `silo report DIR --out OUT [--experiment FILE.csv]`: the paper's figures and tables from a
// campaign database (reports/, docs/reports.md).
#pragma once

#include <CLI/CLI.hpp>

namespace silo::cli {

void register_report(CLI::App& app);

}  // namespace silo::cli
