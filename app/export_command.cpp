// `silo export STATE --format lammps-data --out FILE`: a checkpoint (a fill's final state, the
// start of a discharge) as a file another code reads. Exit 0 written, 2 bad input (nothing is
// written then: a spherocylinder state, an unreadable checkpoint, an --out that exists).
#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <memory>
#include <string>

#include "app/commands.hpp"
#include "engine/core/names.hpp"
#include "engine/io/checkpoint.hpp"
#include "engine/io/lammps_data.hpp"

namespace silo::cli {
namespace {

struct ExportArgs {
    std::string state;
    std::string format;
    std::string out;
};

int fail(const std::string& message, int code) {
    std::cerr << "silo export: " << printable(message, 400) << "\n";
    return code;
}

// Creates `path` only if it does not exist (O_EXCL: an existing file is never replaced, even one
// created between a check and the write) and removes what it began if the write fails.
int write_new_file(const std::string& path, const std::string& text) {
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL, 0644);
    if (fd < 0) {
        if (errno == EEXIST) return fail("--out '" + path + "' exists; choose a new file name", 2);
        return fail("--out '" + path + "': cannot create it: " + std::strerror(errno), 2);
    }
    std::size_t done = 0;
    while (done < text.size()) {
        const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
        if (n < 0) {
            if (errno == EINTR) continue;
            const std::string why = std::strerror(errno);
            ::close(fd);
            ::unlink(path.c_str());
            return fail("--out '" + path + "': write failed: " + why, 1);
        }
        done += static_cast<std::size_t>(n);
    }
    if (::close(fd) != 0) {
        ::unlink(path.c_str());
        return fail("--out '" + path + "': close failed", 1);
    }
    return 0;
}

int run_export(const ExportArgs& args) {
    if (args.format != "lammps-data")
        return fail("--format = '" + args.format + "' is not a known format; allowed: lammps-data", 2);
    if (::access(args.out.c_str(), F_OK) == 0)
        return fail("--out '" + args.out + "' exists; choose a new file name", 2);
    SimState state;
    DriverProgress progress;
    std::string config_json;
    try {
        read_checkpoint(args.state, state, progress, config_json);
    } catch (const std::exception& e) {
        return fail(std::string("STATE: ") + e.what(), 2);
    }
    std::string text;
    LammpsDataSummary sum;
    double silo_radius = 0.0;
    try {
        text = lammps_data_text(state, "silo state " + args.state + " at step " + std::to_string(state.step), &sum);
        silo_radius = state.runs[0].silo.silo_radius;
    } catch (const LammpsExportError& e) {
        return fail(std::string("STATE '") + args.state + "': " + e.what(), 2);
    }
    if (const int code = write_new_file(args.out, text); code != 0) return code;
    // One line with every figure a script needs to set up the other code (bench/vs_lammps.sh).
    std::printf(
        "wrote %d atoms (%d exited or removed left out), d = %.17g m, density %.17g kg/m^3, "
        "silo radius %.17g m, to %s\n",
        sum.atoms, sum.skipped, sum.diameter, sum.density, silo_radius, args.out.c_str());
    return 0;
}

}  // namespace

void register_export(CLI::App& app) {
    auto args = std::make_shared<ExportArgs>();
    CLI::App* sub = app.add_subcommand("export", "Write a checkpoint's particles for another code "
                                                 "(lammps-data: LAMMPS read_data, atom_style sphere; spheres only)");
    sub->add_option("state", args->state, "Checkpoint file (.ckpt), e.g. a fill's final_state.ckpt")
        ->required()
        ->check(CLI::ExistingFile);
    sub->add_option("--format", args->format, "Output format: lammps-data")->required();
    sub->add_option("--out", args->out, "File to write; must not exist")->required();
    sub->callback([args] { set_exit_code(run_export(*args)); });
}

}  // namespace silo::cli
