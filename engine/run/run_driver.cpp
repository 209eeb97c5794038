#include "engine/run/run_driver.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <stdexcept>

#include "engine/io/checkpoint.hpp"
#include "engine/io/run_file.hpp"
#include "engine/protocols/initial_state.hpp"
#include "engine/version.hpp"

namespace silo {
namespace fs = std::filesystem;
using nlohmann::json;

json RunSummary::to_json() const {
    json j = {{"status", status},
              {"stop_reason", stop_reason},
              {"exits", exits},
              {"remaining", remaining},
              {"simulated_time", simulated_time},
              {"steps", steps},
              {"wall_seconds", wall_seconds},
              {"particle_steps_per_second", particle_steps_per_second}};
    if (column_height > 0) {
        j["column_height"] = column_height;
        j["packing_fraction"] = packing_fraction;
    }
    return j;
}

namespace {

const std::vector<std::string> kColumns = {"time",          "kinetic_translational",
                                           "kinetic_rotational", "active",
                                           "exited",        "pair_contacts",
                                           "max_overlap_ratio", "rebuilds"};

void write_json_atomically(const fs::path& path, const json& j) {
    const fs::path tmp = path.string() + ".tmp";
    {
        std::ofstream out(tmp);
        out << j.dump(2) << "\n";
        if (!out) throw std::runtime_error("cannot write '" + tmp.string() + "'");
    }
    fs::rename(tmp, path);
}

std::optional<fs::path> newest_checkpoint(const fs::path& dir) {
    std::optional<fs::path> best;
    std::int64_t best_step = -1;
    if (!fs::exists(dir)) return best;
    for (const auto& e : fs::directory_iterator(dir)) {
        const std::string n = e.path().filename().string();
        if (n.rfind("ckpt_", 0) != 0 || e.path().extension() != ".ckpt") continue;
        const std::int64_t step = std::stoll(n.substr(5, n.size() - 10));
        if (step > best_step) {
            best_step = step;
            best = e.path();
        }
    }
    return best;
}

class Driver {
public:
    Driver(const RunConfig& c, Backend& b, const RunOptions& o)
        : cfg_(c), backend_(b), opt_(o), dir_(o.out_dir), config_text_(to_json(c).dump()) {
        sample_steps_ = std::max<std::int64_t>(1, std::llround(c.time.sample_interval / c.time.dt));
        snapshot_steps_ = c.time.snapshot_interval > 0
                              ? std::max<std::int64_t>(1, std::llround(c.time.snapshot_interval / c.time.dt))
                              : 0;
        max_steps_ = std::llround(c.time.max_time / c.time.dt);
    }

    RunSummary run() {
        prepare();
        const auto t0 = std::chrono::steady_clock::now();
        auto last_ckpt = t0;
        std::int64_t steps_this_session = 0;
        RunSummary sum;
        const double wall_before = progress_.wall_seconds;
        wall_at_start_ = wall_before;
        auto wall = [&] {
            return wall_before + std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        };

        if (state_.step == 0 && progress_.next_snapshot == 0 && snapshot_steps_ > 0) {
            backend_.advance(0, true);
            write_snapshot(0);
        }
        for (;;) {
            const std::int64_t step = current_step_;
            std::int64_t target = (step / sample_steps_ + 1) * sample_steps_;
            if (snapshot_steps_ > 0) target = std::min(target, (step / snapshot_steps_ + 1) * snapshot_steps_);
            target = std::min(target, max_steps_);
            const bool snapshot_due = snapshot_steps_ > 0 && target % snapshot_steps_ == 0;
            backend_.advance(target - step, snapshot_due);
            current_step_ = target;
            steps_this_session += target - step;

            const Diagnostics d = backend_.diagnostics();
            append_sample(d);
            log_new_exits();
            if (snapshot_due) write_snapshot(target);

            std::string failure;
            if (!d.finite) failure = "non-finite position or velocity (numerical blow-up)";
            else if (d.max_overlap_ratio > cfg_.max_overlap_ratio)
                failure = "overlap of " + std::to_string(d.max_overlap_ratio) +
                          " particle diameters exceeds max_overlap_ratio = " +
                          std::to_string(cfg_.max_overlap_ratio);
            const std::string stop = failure.empty() ? stop_condition(d) : "";

            if (opt_.on_progress) opt_.on_progress(progress_of(d, wall()));
            const bool halt = opt_.halt_after_steps > 0 && steps_this_session >= opt_.halt_after_steps;
            const bool periodic =
                (opt_.checkpoint_every_steps > 0 && current_step_ % opt_.checkpoint_every_steps == 0) ||
                std::chrono::duration<double>(std::chrono::steady_clock::now() - last_ckpt).count() >=
                    cfg_.time.checkpoint_wall_interval;
            if (!failure.empty() || !stop.empty()) {
                sum = finish(d, failure.empty() ? status_of(stop) : "failed",
                             failure.empty() ? stop : failure, wall(), steps_this_session);
                break;
            }
            if (periodic || halt) {
                progress_.wall_seconds = wall();
                checkpoint();
                last_ckpt = std::chrono::steady_clock::now();
            }
            if (halt) {
                sum.status = "interrupted";
                sum.stop_reason = "halted after " + std::to_string(steps_this_session) + " steps";
                sum.steps = current_step_;
                sum.simulated_time = current_step_ * cfg_.time.dt;
                return sum;
            }
        }
        return sum;
    }

private:
    void prepare() {
        const fs::path result = dir_ / "result.json";
        const fs::path h5 = dir_ / "run.h5";
        if (fs::exists(result))
            throw std::runtime_error("run directory '" + dir_.string() +
                                     "' holds a finished run (result.json); refusing to overwrite it");
        const auto ckpt = newest_checkpoint(dir_ / "checkpoints");
        if (opt_.resume && ckpt) {
            std::string saved;
            read_checkpoint(ckpt->string(), state_, progress_, saved);
            if (saved != config_text_)
                throw std::runtime_error("config differs from the one of the checkpointed run in '" +
                                         dir_.string() + "'; refusing to resume with another config");
            file_.emplace(RunFileWriter::reopen(h5.string(), progress_.file_extent));
            backend_.upload(state_);
            current_step_ = state_.step;
            return;
        }
        if (fs::exists(h5)) {
            if (!opt_.resume)
                throw std::runtime_error("run directory '" + dir_.string() +
                                         "' holds an unfinished run: pass --resume, or choose another --out");
            fs::remove(h5);  // no checkpoint was ever written: nothing to keep, start afresh
        }
        // Build the start state before touching the disk: a bad input leaves no files behind.
        state_ = cfg_.protocol == Protocol::kFill ? make_fill_gas(cfg_) : make_discharge_start(cfg_);
        fs::create_directories(dir_);
        write_json_atomically(dir_ / "config.json", to_json(cfg_));
        const ShapeProperties& sp = state_.runs[0].shape;
        json attrs = to_json(cfg_);
        file_.emplace(RunFileWriter::create(
            h5.string(), attrs.dump(),
            ParticleAttributes{sp.radius, sp.half_axis, sp.volume, sp.mass, sp.equivalent_diameter},
            kColumns));
        backend_.upload(state_);
        current_step_ = 0;
    }

    void append_sample(const Diagnostics& d) {
        file_->append_timeseries({current_step_ * cfg_.time.dt, d.kinetic_translational,
                                  d.kinetic_rotational, static_cast<double>(d.active),
                                  static_cast<double>(d.exited), static_cast<double>(d.pair_contacts),
                                  d.max_overlap_ratio, static_cast<double>(d.rebuilds)});
        const double ke = (d.kinetic_translational + d.kinetic_rotational) / std::max<std::int64_t>(1, d.active);
        const RunParams& rp = state_.runs[0];
        if (ke > cfg_.fill.settle_energy_ratio * rp.shape.mass * cfg_.gravity * 2.0 * rp.shape.radius)
            progress_.fill_energy_risen = true;
        last_diag_ = d;
    }

    void log_new_exits() {
        if (last_diag_.exited <= progress_.exits_logged) return;
        std::vector<std::int64_t> step;
        std::vector<Vec3> vel;
        backend_.exits(step, vel);
        // Every exit so far in (step, particle) order; the new ones follow those already logged.
        std::vector<std::pair<std::int64_t, std::int64_t>> all;
        for (std::size_t i = 0; i < step.size(); ++i)
            if (step[i] >= 0) all.push_back({step[i], static_cast<std::int64_t>(i)});
        std::sort(all.begin(), all.end());
        std::vector<ExitRecord> rec;
        for (std::size_t k = static_cast<std::size_t>(progress_.exits_logged); k < all.size(); ++k) {
            const auto [s, id] = all[k];
            rec.push_back({id, s * cfg_.time.dt, state_.runs[0].shape.mass, vel[id]});
        }
        file_->append_exits(rec);
        progress_.exits_logged = static_cast<std::int64_t>(all.size());
        if (!all.empty()) progress_.last_exit_step = all.back().first;
    }

    void write_snapshot(std::int64_t step) {
        SimState s;
        backend_.download(s);
        Snapshot snap;
        snap.time = step * cfg_.time.dt;
        snap.step = step;
        std::vector<int> local(s.size(), -1);
        for (int i = 0; i < s.size(); ++i) {
            if (!(s.status[i] & kActive)) continue;
            local[i] = static_cast<int>(snap.id.size());
            snap.id.push_back(i);
            snap.position.push_back(s.x[i]);
            snap.velocity.push_back(s.v[i]);
            snap.axis.push_back(s.axis[i]);
            snap.angular_velocity.push_back(s.omega[i]);
        }
        for (ContactRecord c : backend_.contacts()) {
            if (local[c.i] < 0 || (c.j >= 0 && local[c.j] < 0)) continue;
            c.i = local[c.i];
            if (c.j >= 0) c.j = local[c.j];
            snap.contacts.push_back(c);
        }
        file_->write_snapshot(snap);
        file_->write_xdmf();
        ++progress_.next_snapshot;
    }

    std::string stop_condition(const Diagnostics& d) {
        const double t = current_step_ * cfg_.time.dt;
        if (cfg_.protocol == Protocol::kFill) {
            const RunParams& rp = state_.runs[0];
            const double ke = (d.kinetic_translational + d.kinetic_rotational) / std::max<std::int64_t>(1, d.active);
            const double threshold = cfg_.fill.settle_energy_ratio * rp.shape.mass * cfg_.gravity * 2.0 * rp.shape.radius;
            if (progress_.fill_energy_risen && ke < threshold) return "settled";
            if (current_step_ >= max_steps_) return "max_time (not settled)";
            return "";
        }
        const std::int64_t inside = cfg_.particles.count - d.exited;
        if (inside <= cfg_.discharge.stop_remaining_fraction * cfg_.particles.count) return "discharged";
        const double last_exit = progress_.last_exit_step >= 0 ? progress_.last_exit_step * cfg_.time.dt : 0.0;
        if (t - last_exit > cfg_.discharge.clog_time) return "clogged";
        if (current_step_ >= max_steps_) return "max_time";
        return "";
    }

    static std::string status_of(const std::string& stop) {
        if (stop == "clogged") return "clogged";
        if (stop == "max_time (not settled)") return "failed";
        return "completed";
    }

    Progress progress_of(const Diagnostics& d, double wall) {
        Progress p{};
        p.simulated_time = current_step_ * cfg_.time.dt;
        p.max_time = cfg_.time.max_time;
        p.exits = d.exited;
        p.remaining = cfg_.particles.count - d.exited;
        p.flow_rate_kg_s = p.simulated_time > 0 ? d.exited * state_.runs[0].shape.mass / p.simulated_time : 0.0;
        p.kinetic_energy = d.kinetic_translational + d.kinetic_rotational;
        p.wall_seconds = wall;
        const double rate = p.simulated_time / std::max(1e-9, wall);
        p.eta_seconds = rate > 0 ? (cfg_.time.max_time - p.simulated_time) / rate : -1.0;
        if (cfg_.protocol == Protocol::kDischarge && d.exited > 0 && p.simulated_time > 0) {
            const double t_left = p.remaining / (d.exited / p.simulated_time);
            p.eta_seconds = std::min(p.eta_seconds, t_left / rate);
        }
        maybe_write_progress(p);
        return p;
    }

    void maybe_write_progress(const Progress& p) {
        const auto now = std::chrono::steady_clock::now();
        if (now - last_progress_write_ < std::chrono::seconds(2)) return;
        last_progress_write_ = now;
        write_json_atomically(dir_ / "progress.json",
                              {{"simulated_time", p.simulated_time}, {"max_time", p.max_time},
                               {"exits", p.exits}, {"remaining", p.remaining},
                               {"flow_rate_kg_s", p.flow_rate_kg_s}, {"wall_seconds", p.wall_seconds},
                               {"eta_seconds", p.eta_seconds}});
    }

    void checkpoint() {
        backend_.download(state_);
        progress_.file_extent = file_->extent();
        file_->flush();
        const fs::path cdir = dir_ / "checkpoints";
        fs::create_directories(cdir);
        char name[64];
        std::snprintf(name, sizeof name, "ckpt_%012lld.ckpt", static_cast<long long>(state_.step));
        write_checkpoint((cdir / name).string(), state_, progress_, config_text_);
        // Keep the two newest.
        std::vector<fs::path> all;
        for (const auto& e : fs::directory_iterator(cdir))
            if (e.path().extension() == ".ckpt") all.push_back(e.path());
        std::sort(all.begin(), all.end());
        for (std::size_t k = 0; k + 2 < all.size(); ++k) fs::remove(all[k]);
    }

    RunSummary finish(const Diagnostics& d, const std::string& status, const std::string& reason,
                      double wall, std::int64_t session_steps) {
        backend_.download(state_);
        progress_.wall_seconds = wall;
        progress_.file_extent = file_->extent();
        file_->flush();
        file_->write_xdmf();
        write_checkpoint((dir_ / "final_state.ckpt").string(), state_, progress_, config_text_);
        RunSummary s;
        s.status = status;
        s.stop_reason = reason;
        s.exits = d.exited;
        s.remaining = cfg_.particles.count - d.exited;
        s.simulated_time = current_step_ * cfg_.time.dt;
        s.steps = current_step_;
        s.wall_seconds = wall;
        const double session_wall = wall - wall_at_start_;
        s.particle_steps_per_second =
            session_wall > 0 ? static_cast<double>(session_steps) * cfg_.particles.count / session_wall : 0.0;
        if (cfg_.protocol == Protocol::kFill) {
            const PackingReport pr = measure_packing(state_);
            s.column_height = pr.column_height;
            s.packing_fraction = pr.packing_fraction;
        }
        json r = s.to_json();
        r["name"] = cfg_.name;
        r["protocol"] = cfg_.protocol == Protocol::kFill ? "fill" : "discharge";
        r["backend"] = opt_.backend_label;
        r["threads"] = opt_.threads;
        r["silo_version"] = kSiloVersion;
        write_json_atomically(dir_ / "result.json", r);
        return s;
    }

    const RunConfig& cfg_;
    Backend& backend_;
    const RunOptions& opt_;
    fs::path dir_;
    std::string config_text_;
    SimState state_;
    DriverProgress progress_;
    std::optional<RunFileWriter> file_;
    Diagnostics last_diag_;
    std::int64_t current_step_ = 0;
    double wall_at_start_ = 0.0;
    std::int64_t sample_steps_ = 1, snapshot_steps_ = 0, max_steps_ = 0;
    std::chrono::steady_clock::time_point last_progress_write_{};
};

}  // namespace

RunSummary run_protocol(const RunConfig& config, Backend& backend, const RunOptions& options) {
    Driver d(config, backend, options);
    return d.run();
}

}  // namespace silo
