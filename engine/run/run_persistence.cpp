// A run's files (batch_driver.hpp): its directory created or resumed from its newest checkpoint
// (with the copy of run.h5 taken there), its periodic checkpoints, and at its end the final
// state and result.json, written last.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "engine/io/json_file.hpp"
#include "engine/protocols/initial_state.hpp"
#include "engine/run/batch_driver.hpp"
#include "engine/run/run_outputs.hpp"
#include "engine/version.hpp"

namespace silo::run_driver_internal {
namespace fs = std::filesystem;
using nlohmann::json;

bool Driver::load_or_create(RunSlot& r, SimState& st, bool resume) {
    const fs::path result = r.dir / "result.json";
    const fs::path h5 = r.dir / "run.h5";
    if (fs::exists(result)) {
        if (resume && slots_.size() > 1) {
            r.done = true;
            std::ifstream in(result);
            const json j = json::parse(in);
            r.summary.status = j.value("status", "completed");
            r.summary.stop_reason = j.value("stop_reason", "");
            r.summary.exits = j.value("exits", 0);
            return false;
        }
        throw std::runtime_error("run directory '" + r.dir.string() +
                                 "' holds a finished run (result.json); refusing to overwrite it");
    }
    const auto ckpt = newest_checkpoint(checkpoint_dir(r.dir));
    if (resume && ckpt) {
        resume_from(r, st, *ckpt);
        return true;
    }
    if (fs::exists(h5)) {
        if (!resume)
            throw std::runtime_error("run directory '" + r.dir.string() +
                                     "' holds an unfinished run: pass --resume, or choose another --out");
        fs::remove(h5);  // no checkpoint was ever written: nothing to keep, start afresh
    }
    create_run(r, st);
    return true;
}

// The run as its checkpoint `ckpt` left it, and its run file as it was there.
void Driver::resume_from(RunSlot& r, SimState& st, const fs::path& ckpt) {
    const fs::path h5 = r.dir / "run.h5";
    std::string saved, analysis_state;
    read_checkpoint(ckpt.string(), st, r.progress, saved, analysis_state);
    if (saved != r.config_text)
        throw std::runtime_error("config differs from the one of the checkpointed run in '" + r.dir.string() +
                                 "'; refusing to resume with another config");
    r.particle = attributes_of(st.runs[0].shape);
    if (r.analysis_steps > 0) {
        r.analysis.emplace(in_run_options(r.cfg, st.runs[0].shape), checkpoint_dir(r.dir));
        if (analysis_state.empty())
            throw std::runtime_error("checkpoint '" + ckpt.string() + "' holds no in-run analysis state");
        r.analysis->restore_state(analysis_state);
    }
    const fs::path copy = fs::path(ckpt).replace_extension(".h5");
    if (fs::exists(copy)) {  // the run file as it was at the checkpoint
        fs::copy_file(copy, h5.string() + ".tmp", fs::copy_options::overwrite_existing);
        fs::rename(h5.string() + ".tmp", h5);
    }
    r.file.emplace(RunFileWriter::reopen(h5.string(), r.progress.file_extent));
}

void Driver::create_run(RunSlot& r, SimState& st) {
    // Build the start state before touching the disk: a bad input leaves no files behind.
    st = r.cfg.protocol == Protocol::kFill ? make_fill_gas(r.cfg) : make_discharge_start(r.cfg);
    fs::create_directories(r.dir);
    write_json_atomically(r.dir / "config.json", to_json(r.cfg));
    const ShapeProperties& sp = st.runs[0].shape;
    r.particle = attributes_of(sp);
    r.file.emplace(
        RunFileWriter::create((r.dir / "run.h5").string(), r.config_text, r.particle, time_series_columns()));
    if (r.analysis_steps > 0) r.analysis.emplace(in_run_options(r.cfg, sp), checkpoint_dir(r.dir));
}

void Driver::checkpoint(double session_wall) {
    wait_for_analysis();
    SimState whole;
    backend_.download(whole);
    for (RunSlot& r : slots_) {
        if (!in_batch(r)) continue;
        const SimState mine = single_state(whole, r);
        DriverProgress prog = r.progress;
        prog.wall_seconds = wall_of(r, session_wall);
        prog.file_extent = r.file->extent();
        r.file->flush();
        write_run_checkpoint(r.dir, mine, prog, r.config_text, r.analysis ? r.analysis->save_state() : std::string());
    }
}

void Driver::finish(RunSlot& r, const SimState& whole, const std::string& status, const std::string& reason,
                    double session_wall) {
    wait_for_analysis();
    const SimState mine = single_state(whole, r);
    DriverProgress prog = r.progress;
    const double wall = wall_of(r, session_wall);
    const double my_session_wall = session_wall - r.wall_start;
    const std::int64_t session_steps = own_step(r) - r.session_start;
    prog.wall_seconds = wall;
    prog.file_extent = r.file->extent();
    r.file->flush();
    r.file->write_xdmf();
    write_checkpoint((r.dir / "final_state.ckpt").string(), mine, prog, r.config_text);
    if (r.analysis) write_analysis_outputs(r.dir, *r.analysis);
    RunSummary& s = r.summary;
    s.status = status;
    s.stop_reason = reason;
    s.exits = r.last.exited;
    s.remaining = r.cfg.particles.count - r.last.exited;
    s.simulated_time = own_step(r) * dt_;
    s.steps = own_step(r);
    s.wall_seconds = wall;
    s.particle_steps_per_second =
        my_session_wall > 0 ? static_cast<double>(session_steps) * r.cfg.particles.count / my_session_wall : 0.0;
    if (r.cfg.protocol == Protocol::kFill) {
        const PackingReport pr = measure_packing(mine);
        s.column_height = pr.column_height;
        s.packing_fraction = pr.packing_fraction;
    }
    json j = s.to_json();
    j["name"] = r.cfg.name;
    j["protocol"] = r.cfg.protocol == Protocol::kFill ? "fill" : "discharge";
    j["backend"] = opt_.backend_label;
    j["threads"] = opt_.threads;
    // The runs that shared the device when it ended (a refilled batch takes in more over time).
    j["batch_size"] = std::count_if(slots_.begin(), slots_.end(), [](const RunSlot& o) { return in_batch(o); });
    j["silo_version"] = kSiloVersion;
    // Closed before result.json appears: in a batch the other runs go on, and whoever reads
    // a finished run (the campaign runner's analysis) must find run.h5 complete and unlocked.
    r.file.reset();
    write_json_atomically(r.dir / "result.json", j, Durability::to_disk);  // marks finished work
    // Only now: a run resumed before result.json existed needs them for its outputs.
    if (r.analysis) r.analysis->remove_closed_files();
    r.done = true;
    r.batch_run = -1;
}

void Driver::mark_interrupted(bool stop_asked) {
    for (RunSlot& r : slots_) {
        if (r.done) continue;
        const std::int64_t steps = own_step(r) - r.session_start;
        r.summary.status = "interrupted";
        r.summary.stop_reason =
            stop_asked ? "stopped on request (signal) after " + std::to_string(steps) + " steps; resume continues it"
                       : "halted after " + std::to_string(steps) + " steps";
        r.summary.steps = own_step(r);
        r.summary.simulated_time = own_step(r) * dt_;
    }
}

}  // namespace silo::run_driver_internal
