#include "engine/run/run_driver.hpp"

#include <algorithm>
#include <chrono>
#include <deque>
#include <cstring>
#include <cmath>
#include <filesystem>
#include <future>
#include <limits>
#include <fstream>
#include <optional>
#include <stdexcept>

#include "analysis/cg_output.hpp"
#include "analysis/in_run_analysis.hpp"
#include "analysis/run_snapshots.hpp"
#include "engine/core/batch.hpp"
#include "engine/io/checkpoint.hpp"
#include "engine/io/json_file.hpp"
#include "engine/io/run_file.hpp"
#include "engine/protocols/initial_state.hpp"
#include "engine/run/precision_stop.hpp"
#include "engine/run/run_chunk_ends.hpp"
#include "engine/run/run_outputs.hpp"
#include "engine/version.hpp"

namespace silo {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// One run of a batch: its config, directory, run file and progress.
struct RunSlot {
    RunConfig cfg;
    RunParams params;  // derived once from cfg (mass, radius, contact constants)
    fs::path dir;
    std::string config_text;
    std::optional<RunFileWriter> file;
    DriverProgress progress;
    Diagnostics last;
    bool done = false;
    RunSummary summary;
    int first = 0, count = 0;  // its particles in the batch state
    int batch_run = -1;        // its run in the uploaded state (-1: not in it)
    std::int64_t offset = 0;   // the batch's step at the run's own step 0
    RunChunkEnds ends;         // where its chunks end, in its own steps
    std::int64_t last_end = 0;       // its own step at its last chunk end (or its start)
    std::int64_t session_start = 0;  // its own step when this process took it up
    double wall_start = 0.0;         // this process's wall seconds when it took it up
    std::int64_t analysis_steps = 0;  // steps between in-run analysis instants (0: none)
    std::optional<analysis::InRunAnalysis> analysis;
    ParticleAttributes particle{};  // of its state (what run.h5 records)
    std::chrono::steady_clock::time_point last_progress_write{};
    PrecisionEstimate precision;  // the last check of discharge.precision (none yet: not measured)
};

class Driver {
public:
    Driver(const std::vector<RunConfig>& configs, const std::vector<std::string>& dirs, Backend& b,
           const RunOptions& o)
        : backend_(b), opt_(o) {
        if (configs.empty() || configs.size() != dirs.size())
            throw std::invalid_argument("run_batch: one directory per config is needed");
        const TimeConfig& t = configs[0].time;
        time_ = t;
        dt_ = t.dt;
        sample_steps_ = std::max<std::int64_t>(1, std::llround(t.sample_interval / t.dt));
        snapshot_steps_ = t.snapshot_interval > 0 ? std::max<std::int64_t>(1, std::llround(t.snapshot_interval / t.dt)) : 0;
        checkpoint_wall_interval_ = t.checkpoint_wall_interval;
        for (std::size_t k = 0; k < configs.size(); ++k) slots_.push_back(make_slot(configs[k], dirs[k]));
    }

    std::vector<RunSummary> run() {
        prepare();
        t0_ = std::chrono::steady_clock::now();
        auto last_ckpt = t0_;
        std::int64_t steps_this_session = 0;

        while (any_live()) {
            const std::int64_t step = current_step_;
            std::int64_t target = std::numeric_limits<std::int64_t>::max();
            for (const RunSlot& r : slots_)
                if (in_batch(r)) target = std::min(target, r.offset + r.ends.next_after(step - r.offset));
            backend_.advance(target - step);
            current_step_ = target;
            steps_this_session += target - step;

            // The runs whose own chunk ends here; the others are between two of theirs.
            std::vector<std::size_t> at_end;
            for (std::size_t k = 0; k < slots_.size(); ++k)
                if (in_batch(slots_[k]) && slots_[k].ends.at(own_step(slots_[k]))) at_end.push_back(k);
            const std::vector<Diagnostics> diags = backend_.run_diagnostics();
            std::vector<std::int64_t> exit_step;
            std::vector<Vec3> exit_velocity;
            bool exits_loaded = false;
            auto load_exits = [&] {
                if (!exits_loaded) backend_.exits(exit_step, exit_velocity);
                exits_loaded = true;
            };
            for (const std::size_t k : at_end) {
                RunSlot& r = slots_[k];
                r.last = diags[static_cast<std::size_t>(r.batch_run)];
                append_sample(r);
                const bool check = r.cfg.protocol == Protocol::kDischarge &&
                                   precision_check_due(r.cfg.discharge.precision, dt_, r.last_end, own_step(r));
                if (r.last.exited > r.progress.exits_logged || check) {
                    load_exits();
                    const std::vector<std::int64_t> own = own_exit_steps(r, exit_step);
                    if (r.last.exited > r.progress.exits_logged) log_new_exits(r, own, exit_velocity);
                    if (check) check_precision(r, own);
                }
                r.last_end = own_step(r);
            }
            std::vector<std::size_t> snapshot_due, analysis_due;
            for (const std::size_t k : at_end) {
                if (snapshot_steps_ > 0 && own_step(slots_[k]) % snapshot_steps_ == 0) snapshot_due.push_back(k);
                if (analysis_due_now(slots_[k])) analysis_due.push_back(k);
            }
            if (!snapshot_due.empty()) write_snapshots(snapshot_due);
            if (!analysis_due.empty()) analyse(analysis_due);

            std::vector<std::pair<std::size_t, std::pair<std::string, std::string>>> ending;
            for (const std::size_t k : at_end) {
                RunSlot& r = slots_[k];
                const Diagnostics& d = r.last;
                std::string failure;
                if (!d.finite) failure = "non-finite position or velocity (numerical blow-up)";
                else if (d.max_overlap_ratio > r.cfg.max_overlap_ratio)
                    failure = "overlap of " + std::to_string(d.max_overlap_ratio) +
                              " particle diameters exceeds max_overlap_ratio = " + std::to_string(r.cfg.max_overlap_ratio);
                const std::string stop = failure.empty() ? stop_condition(r) : "";
                if (opt_.on_progress) opt_.on_progress(progress_of(r, static_cast<int>(k), elapsed()));
                if (!failure.empty()) ending.push_back({k, {"failed", failure}});
                else if (!stop.empty()) ending.push_back({k, {status_of(stop), stop}});
            }
            const bool stop_asked = opt_.stop_request && opt_.stop_request->load();
            std::optional<SimState> whole;
            if (!ending.empty()) {
                whole.emplace();
                backend_.download(*whole);
                for (const auto& [k, what] : ending) finish(slots_[k], *whole, what.first, what.second, elapsed());
            }
            std::vector<JoinOffer> offers;
            if (opt_.join_offers && !stop_asked) {
                const auto live = std::count_if(slots_.begin(), slots_.end(), [](const RunSlot& r) { return !r.done; });
                offers = opt_.join_offers(static_cast<int>(live));
            }
            if (!ending.empty() || !offers.empty()) {
                if (!whole) {
                    whole.emplace();
                    backend_.download(*whole);
                }
                // The finished runs leave, the offered ones join; the others continue unchanged.
                rebatch(*whole, std::move(offers));
                continue;
            }
            const bool halt = stop_asked || (opt_.halt_after_steps > 0 && steps_this_session >= opt_.halt_after_steps);
            const bool periodic =
                (opt_.checkpoint_every_steps > 0 && current_step_ % opt_.checkpoint_every_steps == 0) ||
                std::chrono::duration<double>(std::chrono::steady_clock::now() - last_ckpt).count() >= checkpoint_wall_interval_;
            if (periodic || halt) {
                checkpoint(elapsed());
                last_ckpt = std::chrono::steady_clock::now();
            }
            if (halt) {
                for (RunSlot& r : slots_) {
                    if (r.done) continue;
                    const std::int64_t steps = own_step(r) - r.session_start;
                    r.summary.status = "interrupted";
                    r.summary.stop_reason = stop_asked ? "stopped on request (signal) after " + std::to_string(steps) +
                                                             " steps; resume continues it"
                                                       : "halted after " + std::to_string(steps) + " steps";
                    r.summary.steps = own_step(r);
                    r.summary.simulated_time = own_step(r) * dt_;
                }
                break;
            }
        }
        wait_for_analysis();
        std::vector<RunSummary> out;
        for (const RunSlot& r : slots_) out.push_back(r.summary);
        return out;
    }

private:
    bool any_live() const {
        return std::any_of(slots_.begin(), slots_.end(), [](const RunSlot& r) { return !r.done; });
    }
    static bool in_batch(const RunSlot& r) { return !r.done && r.batch_run >= 0; }
    std::int64_t own_step(const RunSlot& r) const { return current_step_ - r.offset; }
    std::int64_t max_steps(const RunSlot& r) const { return std::llround(r.cfg.time.max_time / dt_); }
    double elapsed() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count(); }
    // The run's wall seconds so far, over all the processes that advanced it.
    double wall_of(const RunSlot& r, double session_wall) const {
        return r.progress.wall_seconds + session_wall - r.wall_start;
    }

    RunSlot make_slot(const RunConfig& cfg, const std::string& dir) const {
        const TimeConfig& tk = cfg.time;
        if (tk.dt != time_.dt || tk.sample_interval != time_.sample_interval || tk.snapshot_interval != time_.snapshot_interval)
            throw std::runtime_error("runs of one batch must share time.dt, time.sample_interval and "
                                     "time.snapshot_interval; '" + cfg.name + "' differs");
        RunSlot slot;
        slot.cfg = cfg;
        slot.params = make_run_params(cfg);
        slot.dir = dir;
        slot.config_text = to_json(cfg).dump();
        // A multiple of the sample steps (config validation): instants fall on samples.
        if (cfg.analysis.enabled())
            slot.analysis_steps = std::max<std::int64_t>(1, std::llround(cfg.analysis.interval / dt_));
        slot.ends.sample = sample_steps_;
        slot.ends.snapshot = snapshot_steps_;
        if (cfg.protocol == Protocol::kDischarge && cfg.discharge.precision.enabled())
            slot.ends.precision = precision_check_steps(cfg.discharge.precision, dt_);
        slot.ends.last = max_steps(slot);
        return slot;
    }

    // Loads (resume) or creates each run; builds the batch state and uploads it.
    void prepare() {
        std::vector<SimState> states;
        std::vector<std::size_t> members;
        for (std::size_t k = 0; k < slots_.size(); ++k) {
            SimState st;
            if (!load_or_create(slots_[k], st, opt_.resume)) continue;
            make_ready(slots_[k], st, 0.0);
            states.push_back(std::move(st));
            members.push_back(k);
        }
        install(std::move(states), members);
    }

    // A run's state made ready to join others at any step: its forces evaluated, alone on the
    // backend, where a fresh start has none (evaluating them again inside a batch would advance
    // its mates' tangential springs a second time), and the outputs of its step 0 written. The
    // state on the backend is replaced: the caller has downloaded the batch's.
    void make_ready(RunSlot& r, SimState& st, double session_wall) {
        r.session_start = r.last_end = st.step;
        r.wall_start = session_wall;
        if (st.forces_valid) return;
        backend_.upload(st);
        backend_.advance(0);
        backend_.download(st);
        if (st.step != 0) return;
        // On the backend alone, at its own step 0, while the batch's count goes on.
        r.first = 0;
        r.count = st.size();
        r.offset = current_step_;
        r.batch_run = 0;
        if (snapshot_steps_ > 0 && r.progress.next_snapshot == 0) write_snapshot(r, st, backend_.contacts(), 0);
        if (analysis_due_at(r, 0)) {
            std::vector<std::int64_t> exit_step;
            std::vector<Vec3> exit_velocity;
            backend_.exits(exit_step, exit_velocity);
            add_analysis_jobs({&r}, st, exit_step, exit_velocity);
        }
        r.batch_run = -1;
    }

    // The live runs of `whole` that go on, and the offered runs that can join, as one batch on
    // the backend. An offer that cannot join is answered with the reason and changes nothing.
    void rebatch(const SimState& whole, std::vector<JoinOffer> offers) {
        std::vector<SimState> states;
        std::vector<std::size_t> members;
        for (std::size_t k = 0; k < slots_.size(); ++k) {
            if (!in_batch(slots_[k])) continue;
            states.push_back(single_state(whole, slots_[k]));
            members.push_back(k);
        }
        for (JoinOffer& offer : offers) {
            std::string why_not;
            bool added = false;
            try {
                RunSlot candidate = make_slot(offer.config, offer.out_dir);
                // A run that ended here may come again (its failed attempt put aside, retried).
                for (const RunSlot& r : slots_)
                    if (!r.done && fs::weakly_canonical(r.dir) == fs::weakly_canonical(candidate.dir))
                        throw std::runtime_error("the run directory '" + candidate.dir.string() + "' is already in this batch");
                if (fs::exists(candidate.dir / "result.json"))
                    throw std::runtime_error("run directory '" + candidate.dir.string() + "' holds a finished run (result.json)");
                slots_.push_back(std::move(candidate));
                added = true;
                RunSlot& slot = slots_.back();
                SimState st;
                load_or_create(slot, st, true);
                make_ready(slot, st, elapsed());
                states.push_back(std::move(st));
                members.push_back(slots_.size() - 1);
            } catch (const std::exception& e) {
                why_not = e.what();
                if (why_not.empty()) why_not = "it could not be set up";
                wait_for_analysis();
                if (added) slots_.pop_back();
            }
            if (offer.answer) offer.answer(why_not.empty(), why_not);
        }
        install(std::move(states), members);
    }

    // Uploads states[m] (single runs at steps of their own) as the batch of slots members[m].
    void install(std::vector<SimState> states, const std::vector<std::size_t>& members) {
        for (RunSlot& r : slots_) r.batch_run = -1;
        if (states.empty()) return;
        SimState batch = states.size() == 1 ? std::move(states[0]) : make_batch(states);
        int first = 0;
        for (std::size_t m = 0; m < members.size(); ++m) {
            RunSlot& r = slots_[members[m]];
            r.batch_run = static_cast<int>(m);
            r.first = first;
            r.count = static_cast<int>(std::count(batch.run.begin(), batch.run.end(), static_cast<int>(m)));
            r.offset = batch.step_offset.empty() ? 0 : batch.step_offset[m];
            first += r.count;
        }
        current_step_ = batch.step;
        backend_.upload(batch);
    }

    // Run r's exit steps (its own steps; -1: still inside), from the batch's.
    std::vector<std::int64_t> own_exit_steps(const RunSlot& r, const std::vector<std::int64_t>& batch_exit_step) const {
        std::vector<std::int64_t> own(static_cast<std::size_t>(r.count));
        for (int i = 0; i < r.count; ++i) {
            const std::int64_t e = batch_exit_step[static_cast<std::size_t>(r.first + i)];
            own[static_cast<std::size_t>(i)] = e >= 0 ? e - r.offset : -1;
        }
        return own;
    }

    // False when the run is already finished (resume of a batch skips it).
    bool load_or_create(RunSlot& r, SimState& st, bool resume) {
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
        const auto ckpt = newest_checkpoint(r.dir / "checkpoints");
        if (resume && ckpt) {
            std::string saved, analysis_state;
            read_checkpoint(ckpt->string(), st, r.progress, saved, analysis_state);
            if (saved != r.config_text)
                throw std::runtime_error("config differs from the one of the checkpointed run in '" +
                                         r.dir.string() + "'; refusing to resume with another config");
            r.particle = attributes_of(st.runs[0].shape);
            if (r.analysis_steps > 0) {
                r.analysis.emplace(in_run_options(r.cfg, st.runs[0].shape));
                if (analysis_state.empty())
                    throw std::runtime_error("checkpoint '" + ckpt->string() + "' holds no in-run analysis state");
                r.analysis->restore_state(analysis_state);
            }
            const fs::path copy = fs::path(*ckpt).replace_extension(".h5");
            if (fs::exists(copy)) {  // the run file as it was at the checkpoint
                fs::copy_file(copy, h5.string() + ".tmp", fs::copy_options::overwrite_existing);
                fs::rename(h5.string() + ".tmp", h5);
            }
            r.file.emplace(RunFileWriter::reopen(h5.string(), r.progress.file_extent));
            return true;
        }
        if (fs::exists(h5)) {
            if (!resume)
                throw std::runtime_error("run directory '" + r.dir.string() +
                                         "' holds an unfinished run: pass --resume, or choose another --out");
            fs::remove(h5);  // no checkpoint was ever written: nothing to keep, start afresh
        }
        // Build the start state before touching the disk: a bad input leaves no files behind.
        st = r.cfg.protocol == Protocol::kFill ? make_fill_gas(r.cfg) : make_discharge_start(r.cfg);
        fs::create_directories(r.dir);
        write_json_atomically(r.dir / "config.json", to_json(r.cfg));
        const ShapeProperties& sp = st.runs[0].shape;
        r.particle = attributes_of(sp);
        r.file.emplace(RunFileWriter::create(h5.string(), r.config_text, r.particle, time_series_columns()));
        if (r.analysis_steps > 0) r.analysis.emplace(in_run_options(r.cfg, sp));
        return true;
    }

    double settle_threshold(const RunSlot& r) const {
        const RunParams& p = r.params;
        return r.cfg.fill.settle_energy_ratio * p.shape.mass * r.cfg.gravity * 2.0 * p.shape.radius;
    }

    static double energy_per_particle(const Diagnostics& d) {
        return (d.kinetic_translational + d.kinetic_rotational) / std::max<std::int64_t>(1, d.active);
    }

    void append_sample(RunSlot& r) {
        const Diagnostics& d = r.last;
        r.file->append_timeseries({own_step(r) * dt_, d.kinetic_translational, d.kinetic_rotational,
                                   static_cast<double>(d.active), static_cast<double>(d.exited),
                                   static_cast<double>(d.pair_contacts), d.max_overlap_ratio,
                                   static_cast<double>(d.rebuilds)});
        if (energy_per_particle(d) > settle_threshold(r)) r.progress.fill_energy_risen = true;
    }

    // Every exit of the run so far in (step, particle) order; the new ones follow those logged.
    // discharge.precision: Q over the window so far, from the exit steps of the run's grains.
    // own_exit: the exit steps of the run's particles (own_exit_steps).
    void check_precision(RunSlot& r, const std::vector<std::int64_t>& own_exit) {
        std::vector<double> times;
        for (const std::int64_t e : own_exit)
            if (e >= 0) times.push_back(static_cast<double>(e) * dt_);
        std::sort(times.begin(), times.end());
        r.precision = estimate_precision(r.cfg.discharge.precision, times, r.params.shape.mass,
                                         r.cfg.particles.count, own_step(r) * dt_);
    }

    // own_exit: the run's own exit steps (own_exit_steps); vel: the batch's exit velocities.
    void log_new_exits(RunSlot& r, const std::vector<std::int64_t>& own_exit, const std::vector<Vec3>& vel) {
        std::vector<std::pair<std::int64_t, std::int64_t>> all;
        for (int i = 0; i < r.count; ++i)
            if (own_exit[i] >= 0) all.push_back({own_exit[i], i});
        std::sort(all.begin(), all.end());
        const double mass = r.params.shape.mass;
        std::vector<ExitRecord> rec;
        for (std::size_t k = static_cast<std::size_t>(r.progress.exits_logged); k < all.size(); ++k) {
            const auto [s, id] = all[k];
            rec.push_back({id, s * dt_, mass, vel[r.first + id]});
        }
        r.file->append_exits(rec);
        r.progress.exits_logged = static_cast<std::int64_t>(all.size());
        if (!all.empty()) r.progress.last_exit_step = all.back().first;
    }

    // The run's active particles at `step`, numbered within the run; local[i]: particle i's
    // position in the snapshot (-1: not active). The one picture of a state of both the
    // snapshots and the in-run analysis.
    Snapshot particles_of(const RunSlot& r, const SimState& s, std::int64_t step, std::vector<int>& local) const {
        // step: the run's own.
        Snapshot snap;
        snap.time = step * dt_;
        snap.step = step;
        local.assign(r.count, -1);
        for (int i = 0; i < r.count; ++i) {
            const int g = r.first + i;
            if (!(s.status[g] & kActive)) continue;
            local[i] = static_cast<int>(snap.id.size());
            snap.id.push_back(i);
            snap.position.push_back(s.x[g]);
            snap.velocity.push_back(s.v[g]);
            snap.axis.push_back(s.axis[g]);
            snap.angular_velocity.push_back(s.omega[g]);
        }
        return snap;
    }

    bool analysis_due_at(const RunSlot& r, std::int64_t own) const {
        return !r.done && r.analysis && own % r.analysis_steps == 0;
    }
    bool analysis_due_now(const RunSlot& r) const { return analysis_due_at(r, own_step(r)); }

    // One in-run analysis instant of the runs `due` (at their own steps now): the state as a
    // snapshot would hold it (without contacts: no in-run analysis needs them) and the exits since
    // the last one.
    void analyse(const std::vector<std::size_t>& due) {
        SimState s;
        backend_.download(s);
        std::vector<std::int64_t> exit_step;
        std::vector<Vec3> exit_velocity;
        backend_.exits(exit_step, exit_velocity);
        std::vector<RunSlot*> runs;
        for (const std::size_t k : due) runs.push_back(&slots_[k]);
        add_analysis_jobs(runs, s, exit_step, exit_velocity);
    }

    // With overlap, the instants are analysed on a host thread while the next chunk runs; whoever
    // reads an analysis (the next instant, a checkpoint, the end of a run) waits for it first.
    // s, exit_step, exit_velocity: the state on the backend (the runs at first, count, offset).
    void add_analysis_jobs(const std::vector<RunSlot*>& runs, const SimState& s,
                           const std::vector<std::int64_t>& exit_step, const std::vector<Vec3>& exit_velocity) {
        wait_for_analysis();
        struct Job {
            analysis::InRunAnalysis* analysis;
            analysis::CgSnapshot state;
            std::vector<analysis::LeavingGrain> left;
        };
        std::vector<Job> jobs;
        std::vector<int> local;
        for (RunSlot* rp : runs) {
            RunSlot& r = *rp;
            const std::int64_t step = own_step(r);
            Job job{&*r.analysis, analysis::to_cg_snapshot(particles_of(r, s, step, local), r.particle, false), {}};
            const std::vector<std::int64_t> own = own_exit_steps(r, exit_step);
            for (int i = 0; i < r.count; ++i) {
                const std::int64_t e = own[static_cast<std::size_t>(i)];
                if (e > step - r.analysis_steps && e <= step) job.left.push_back({i, e * dt_, exit_velocity[r.first + i].z});
            }
            jobs.push_back(std::move(job));
        }
        auto work = [jobs = std::move(jobs)] {
            for (const Job& j : jobs) j.analysis->add_instant(j.state, j.left);
        };
        if (opt_.overlap_analysis.value_or(backend_.name() != "cpu"))
            pending_analysis_ = std::async(std::launch::async, std::move(work));
        else
            work();
    }

    // Rethrows what the analysis thread threw.
    void wait_for_analysis() {
        if (pending_analysis_.valid()) pending_analysis_.get();
    }

    void write_snapshots(const std::vector<std::size_t>& due) {
        SimState s;
        backend_.download(s);
        const std::vector<ContactRecord> contacts = backend_.contacts();
        for (const std::size_t k : due) write_snapshot(slots_[k], s, contacts, own_step(slots_[k]));
    }

    // Run r's snapshot at its own step `step`, from the state s on the backend and its contacts.
    void write_snapshot(RunSlot& r, const SimState& s, const std::vector<ContactRecord>& contacts, std::int64_t step) {
        std::vector<int> local;
        Snapshot snap = particles_of(r, s, step, local);
        for (ContactRecord c : contacts) {
            if (c.i < r.first || c.i >= r.first + r.count) continue;
            c.i = local[c.i - r.first];
            if (c.j >= 0) c.j = local[c.j - r.first];
            if (c.i < 0 || c.j == -1 - 0x7fffffff) continue;
            if (c.j < 0 && c.j != kWallSide && c.j != kWallBottom && c.j != kWallRim) continue;
            snap.contacts.push_back(c);
        }
        r.file->write_snapshot(snap);
        r.file->write_xdmf();
        ++r.progress.next_snapshot;
    }

    std::string stop_condition(const RunSlot& r) const {
        const Diagnostics& d = r.last;
        if (r.cfg.protocol == Protocol::kFill) {
            if (r.progress.fill_energy_risen && energy_per_particle(d) < settle_threshold(r)) return "settled";
            if (own_step(r) >= max_steps(r)) return "max_time (not settled)";
            return "";
        }
        const std::int64_t inside = r.cfg.particles.count - d.exited;
        if (inside <= r.cfg.discharge.stop_remaining_fraction * r.cfg.particles.count) return "discharged";
        if (r.precision.met) return precision_stop_reason(r.cfg.discharge.precision, r.precision);
        const double last_exit = r.progress.last_exit_step >= 0 ? r.progress.last_exit_step * dt_ : 0.0;
        if (own_step(r) * dt_ - last_exit > r.cfg.discharge.clog_time) return "clogged";
        if (own_step(r) >= max_steps(r)) return "max_time";
        return "";
    }

    static std::string status_of(const std::string& stop) {
        if (stop == "clogged") return "clogged";
        if (stop == "max_time (not settled)") return "failed";
        return "completed";
    }

    Progress progress_of(RunSlot& r, int index, double session_wall) {
        const Diagnostics& d = r.last;
        const double wall = wall_of(r, session_wall);
        Progress p{};
        p.run_index = index;
        p.simulated_time = own_step(r) * dt_;
        p.max_time = r.cfg.time.max_time;
        p.exits = d.exited;
        p.remaining = r.cfg.particles.count - d.exited;
        p.flow_rate_kg_s = p.simulated_time > 0 ? d.exited * r.params.shape.mass / p.simulated_time : 0.0;
        p.kinetic_energy = d.kinetic_translational + d.kinetic_rotational;
        p.wall_seconds = wall;
        const double rate = p.simulated_time / std::max(1e-9, wall);
        p.eta_seconds = rate > 0 ? (r.cfg.time.max_time - p.simulated_time) / rate : -1.0;
        if (r.cfg.protocol == Protocol::kDischarge && d.exited > 0 && p.simulated_time > 0 && rate > 0) {
            // To the run's own stop: the grains still to leave before stop_remaining_fraction is
            // reached, and the precision target where there is one.
            const double to_leave = static_cast<double>(p.remaining) -
                                    r.cfg.discharge.stop_remaining_fraction * static_cast<double>(r.cfg.particles.count);
            double t_left = std::max(0.0, to_leave) / (d.exited / p.simulated_time);
            const double t_precision = precision_time_left(r.cfg.discharge.precision, r.precision, p.simulated_time);
            if (r.cfg.discharge.precision.enabled() && t_precision >= 0) t_left = std::min(t_left, t_precision);
            p.eta_seconds = std::min(p.eta_seconds, t_left / rate);
        }
        const auto now = std::chrono::steady_clock::now();
        if (now - r.last_progress_write >= std::chrono::seconds(2)) {
            r.last_progress_write = now;
            write_json_atomically(r.dir / "progress.json",
                                  {{"simulated_time", p.simulated_time}, {"max_time", p.max_time},
                                   {"exits", p.exits}, {"remaining", p.remaining},
                                   {"flow_rate_kg_s", p.flow_rate_kg_s}, {"wall_seconds", p.wall_seconds},
                                   {"eta_seconds", p.eta_seconds}});
        }
        return p;
    }

    // Run r of the state on the backend as a single run at its own step.
    static SimState single_state(const SimState& whole, const RunSlot& r) {
        return whole.runs.size() == 1 ? whole : extract_run(whole, r.batch_run);
    }

    void checkpoint(double session_wall) {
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

    void finish(RunSlot& r, const SimState& whole, const std::string& status, const std::string& reason,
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
        r.done = true;
        r.batch_run = -1;
    }

    Backend& backend_;
    const RunOptions& opt_;
    // A deque: a run that joins never moves the others (an analysis being run on a host thread
    // holds on to its run's).
    std::deque<RunSlot> slots_;
    TimeConfig time_;  // what every run of the batch shares
    std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
    double dt_ = 1e-6;
    double checkpoint_wall_interval_ = 600.0;
    std::int64_t current_step_ = 0;
    std::int64_t sample_steps_ = 1, snapshot_steps_ = 0;
    std::future<void> pending_analysis_;  // the instant being analysed beside the stepping
};

}  // namespace

RunSummary run_protocol(const RunConfig& config, Backend& backend, const RunOptions& options) {
    Driver d({config}, {options.out_dir}, backend, options);
    return d.run().at(0);
}

std::vector<RunSummary> run_batch(const std::vector<RunConfig>& configs,
                                  const std::vector<std::string>& out_dirs, Backend& backend,
                                  const RunOptions& options) {
    Driver d(configs, out_dirs, backend, options);
    return d.run();
}

}  // namespace silo
