// The `silo` command line: one executable, one subcommand per job.
#include <CLI/CLI.hpp>

#include <cctype>
#include <cstdio>
#include <iostream>

#include "app/commands.hpp"
#include "engine/core/names.hpp"
#include "engine/io/json_input.hpp"
#include "engine/version.hpp"

namespace {

// CLI11 quotes the value it could not take: a 300-digit number is shown shortened.
std::string short_numbers(const std::string& text) {
    std::string out;
    std::size_t k = 0;
    while (k < text.size()) {
        std::size_t end = k;
        while (end < text.size() && std::isdigit(static_cast<unsigned char>(text[end]))) ++end;
        if (end == k) {
            out += text[k++];
            continue;
        }
        out += silo::shortened_number(std::string_view(text).substr(k, end - k));
        k = end;
    }
    return out;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"silo: DEM campaigns of granular silo discharge with a rotating bottom"};
    app.set_version_flag("--version", std::string("silo ") + silo::kSiloVersion);
    app.require_subcommand(1);
    silo::cli::register_simulate(app);
    silo::cli::register_export(app);
    silo::cli::register_extra_commands(app);
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
        // One line, like every other bad input (CLI11's own adds a second: "Run with --help").
        std::cerr << "silo: " << silo::printable(short_numbers(e.what()), 300) << " (see --help)\n";
        return 2;
    }
    return silo::cli::exit_code();
}
