// What a run records at its chunk ends (batch_driver.hpp): a time-series row, its new exits, the
// precision estimate, snapshots, and the instants of its in-run analysis.
#include <algorithm>
#include <future>

#include "analysis/cg_output.hpp"
#include "analysis/run_snapshots.hpp"
#include "engine/run/batch_driver.hpp"

namespace silo::run_driver_internal {

void Driver::append_sample(RunSlot& r) {
    const Diagnostics& d = r.last;
    r.file->append_timeseries({own_step(r) * dt_, d.kinetic_translational, d.kinetic_rotational,
                               static_cast<double>(d.active), static_cast<double>(d.exited),
                               static_cast<double>(d.pair_contacts), d.max_overlap_ratio,
                               static_cast<double>(d.rebuilds)});
    if (energy_per_particle(d) > settle_threshold(r)) r.progress.fill_energy_risen = true;
}

// discharge.precision: Q over the window so far, from the exit steps of the run's grains.
// own_exit: the exit steps of the run's particles (own_exit_steps).
void Driver::check_precision(RunSlot& r, const std::vector<std::int64_t>& own_exit) {
    std::vector<double> times;
    for (const std::int64_t e : own_exit)
        if (e >= 0) times.push_back(static_cast<double>(e) * dt_);
    std::sort(times.begin(), times.end());
    r.precision = estimate_precision(r.cfg.discharge.precision, times, r.params.shape.mass, r.cfg.particles.count,
                                     own_step(r) * dt_);
}

// Every exit of the run so far in (step, particle) order; the new ones follow those logged.
// own_exit: the run's own exit steps (own_exit_steps); vel: the batch's exit velocities.
void Driver::log_new_exits(RunSlot& r, const std::vector<std::int64_t>& own_exit, const std::vector<Vec3>& vel) {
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

// The run's active particles at `step` (its own), numbered within the run; local[i]: particle
// i's position in the snapshot (-1: not active). The one picture of a state of both the
// snapshots and the in-run analysis.
Snapshot Driver::particles_of(const RunSlot& r, const SimState& s, std::int64_t step, std::vector<int>& local) const {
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

// One in-run analysis instant of the runs `due` (at their own steps now): the state as a
// snapshot would hold it (without contacts: no in-run analysis needs them) and the exits since
// the last one.
void Driver::analyse(const std::vector<std::size_t>& due) {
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
void Driver::add_analysis_jobs(const std::vector<RunSlot*>& runs, const SimState& s,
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
            if (e > step - r.analysis_steps && e <= step)
                job.left.push_back({i, e * dt_, exit_velocity[r.first + i].z});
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

void Driver::wait_for_analysis() {
    if (pending_analysis_.valid()) pending_analysis_.get();
}

void Driver::write_snapshots(const std::vector<std::size_t>& due) {
    SimState s;
    backend_.download(s);
    const std::vector<ContactRecord> contacts = backend_.contacts();
    for (const std::size_t k : due) write_snapshot(slots_[k], s, contacts, own_step(slots_[k]));
}

// Run r's snapshot at its own step `step`, from the state s on the backend and its contacts.
void Driver::write_snapshot(RunSlot& r, const SimState& s, const std::vector<ContactRecord>& contacts,
                            std::int64_t step) {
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

}  // namespace silo::run_driver_internal
