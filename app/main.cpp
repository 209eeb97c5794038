// The `silo` command line: one executable, one subcommand per job.
#include <CLI/CLI.hpp>

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <iostream>

#include "app/commands.hpp"
#include "engine/core/json_input.hpp"
#include "engine/core/names.hpp"
#include "engine/version.hpp"

namespace {

// CLI11 quotes the value it could not take and the bounds of its ranges: a 300-digit number is
// shown shortened, a number with a decimal point as %g ("0.000000 to 1797...000.000000", the
// bounds of CLI::PositiveNumber, reads "0 to 1.79769e+308").
std::string short_numbers(const std::string& text) {
    std::string out;
    std::size_t k = 0;
    auto digit = [&](std::size_t at) { return at < text.size() && std::isdigit(static_cast<unsigned char>(text[at])); };
    while (k < text.size()) {
        std::size_t end = k;
        while (digit(end)) ++end;
        if (end == k) {
            out += text[k++];
            continue;
        }
        if (end < text.size() && text[end] == '.' && digit(end + 1)) {
            std::size_t stop = end + 1;
            while (digit(stop)) ++stop;
            char number[32];
            std::snprintf(number, sizeof number, "%g", std::strtod(text.substr(k, stop - k).c_str(), nullptr));
            out += number;
            k = stop;
            continue;
        }
        out += silo::shortened_number(std::string_view(text).substr(k, end - k));
        k = end;
    }
    return out;
}

// Every numeric option of every subcommand refuses an empty value, and a floating-point one NaN
// too: NaN passes CLI11's ranges (every comparison with it is false) and would run as a value.
void refuse_nan_and_empty(CLI::App& app) {
    const CLI::Validator number_given(
        [](std::string& value) -> std::string {
            if (value.empty()) return "an empty value is not a number";
            char* end = nullptr;
            const double v = std::strtod(value.c_str(), &end);
            if (end != value.c_str() && std::isnan(v)) return "'" + value + "' is not a number";
            return "";
        },
        "");
    for (CLI::Option* option : app.get_options()) {
        const std::string type = option->get_type_name();
        // As a transform it runs first, before a range says "Value  not in range".
        if (type.find("FLOAT") != std::string::npos || type.find("INT") != std::string::npos)
            option->transform(number_given);
    }
    for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) refuse_nan_and_empty(*sub);
}

// CLI11 names an option in its messages by its help group; an option hidden from --help has none
// ("silo: : Value 0 ..."). The hidden option that was given is the one the message is about.
std::string given_hidden_option(CLI::App& app) {
    for (CLI::Option* option : app.get_options())
        if (option->get_group().empty() && option->count() > 0 && !option->get_lnames().empty())
            return "--" + option->get_lnames().front();
    for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; }))
        if (std::string name = given_hidden_option(*sub); !name.empty()) return name;
    return "";
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"silo: DEM campaigns of granular silo discharge with a rotating bottom"};
    app.set_version_flag("--version", std::string("silo ") + silo::kSiloVersion);
    app.require_subcommand(1);
    silo::cli::register_simulate(app);
    silo::cli::register_export(app);
    silo::cli::register_campaign(app);
    silo::cli::register_cg(app);
    silo::cli::register_selftest(app);
    silo::cli::register_report(app);
    refuse_nan_and_empty(app);
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
        // One line, like every other bad input (CLI11's own adds a second: "Run with --help").
        std::string text = e.what();
        if (text.rfind(": ", 0) == 0) text = given_hidden_option(app) + text;
        std::cerr << "silo: " << silo::printable(short_numbers(text), 300) << " (see --help)\n";
        return 2;
    }
    return silo::cli::exit_code();
}
