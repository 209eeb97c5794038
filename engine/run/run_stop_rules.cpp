// When a run ends and how far it has come (batch_driver.hpp): the failures that end it, its stop
// rules (a fill settled, a discharge emptied to its fraction, precise enough, clogged, or at
// max_time), and its progress with the ETA to its own stop (progress.json).
#include <algorithm>
#include <chrono>
#include <string>

#include "engine/io/json_file.hpp"
#include "engine/run/batch_driver.hpp"

namespace silo::run_driver_internal {

double Driver::settle_threshold(const RunSlot& r) const {
    const RunParams& p = r.params;
    return r.cfg.fill.settle_energy_ratio * p.shape.mass * r.cfg.gravity * 2.0 * p.shape.radius;
}

double Driver::energy_per_particle(const Diagnostics& d) {
    return (d.kinetic_translational + d.kinetic_rotational) / std::max<std::int64_t>(1, d.active);
}

std::string Driver::failure_of(const RunSlot& r) {
    const Diagnostics& d = r.last;
    if (!d.finite) return "non-finite position or velocity (numerical blow-up)";
    if (d.max_overlap_ratio > r.cfg.max_overlap_ratio)
        return "overlap of " + std::to_string(d.max_overlap_ratio) +
               " particle diameters exceeds max_overlap_ratio = " + std::to_string(r.cfg.max_overlap_ratio);
    return "";
}

std::string Driver::stop_condition(const RunSlot& r) const {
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

std::string Driver::status_of(const std::string& stop) {
    if (stop == "clogged") return "clogged";
    if (stop == "max_time (not settled)") return "failed";
    return "completed";
}

Progress Driver::progress_of(RunSlot& r, int index, double session_wall) {
    const Diagnostics& d = r.last;
    Progress p{};
    p.run_index = index;
    p.simulated_time = own_step(r) * dt_;
    p.max_time = r.cfg.time.max_time;
    p.exits = d.exited;
    p.remaining = r.cfg.particles.count - d.exited;
    p.flow_rate_kg_s = p.simulated_time > 0 ? d.exited * r.params.shape.mass / p.simulated_time : 0.0;
    p.kinetic_energy = d.kinetic_translational + d.kinetic_rotational;
    p.wall_seconds = wall_of(r, session_wall);
    p.eta_seconds = eta_of(r, p);
    const auto now = std::chrono::steady_clock::now();
    if (now - r.last_progress_write >= std::chrono::seconds(2)) {
        r.last_progress_write = now;
        write_json_atomically(r.dir / "progress.json", {{"simulated_time", p.simulated_time},
                                                        {"max_time", p.max_time},
                                                        {"exits", p.exits},
                                                        {"remaining", p.remaining},
                                                        {"flow_rate_kg_s", p.flow_rate_kg_s},
                                                        {"wall_seconds", p.wall_seconds},
                                                        {"eta_seconds", p.eta_seconds}});
    }
    return p;
}

double Driver::eta_of(const RunSlot& r, const Progress& p) const {
    const Diagnostics& d = r.last;
    const double rate = p.simulated_time / std::max(1e-9, p.wall_seconds);
    double eta = rate > 0 ? (r.cfg.time.max_time - p.simulated_time) / rate : -1.0;
    if (r.cfg.protocol == Protocol::kDischarge && d.exited > 0 && p.simulated_time > 0 && rate > 0) {
        // To the run's own stop: the grains still to leave before stop_remaining_fraction is
        // reached, and the precision target where there is one.
        const double to_leave = static_cast<double>(p.remaining) -
                                r.cfg.discharge.stop_remaining_fraction * static_cast<double>(r.cfg.particles.count);
        double t_left = std::max(0.0, to_leave) / (d.exited / p.simulated_time);
        const double t_precision = precision_time_left(r.cfg.discharge.precision, r.precision, p.simulated_time);
        if (r.cfg.discharge.precision.enabled() && t_precision >= 0) t_left = std::min(t_left, t_precision);
        eta = std::min(eta, t_left / rate);
    }
    return eta;
}

}  // namespace silo::run_driver_internal
