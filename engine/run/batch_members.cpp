// Runs entering and leaving the batch state on the backend (batch_driver.hpp): the batch's first
// members, a run that joins a running batch, and the state rebuilt without the finished runs.
#include <algorithm>
#include <filesystem>
#include <stdexcept>

#include "engine/core/batch.hpp"
#include "engine/run/batch_driver.hpp"

namespace silo::run_driver_internal {
namespace fs = std::filesystem;

RunSlot Driver::make_slot(const RunConfig& cfg, const std::string& dir) const {
    const TimeConfig& tk = cfg.time;
    if (tk.dt != time_.dt || tk.sample_interval != time_.sample_interval ||
        tk.snapshot_interval != time_.snapshot_interval)
        throw std::runtime_error(
            "runs of one batch must share time.dt, time.sample_interval and "
            "time.snapshot_interval; '" +
            cfg.name + "' differs");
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

void Driver::prepare() {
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
void Driver::make_ready(RunSlot& r, SimState& st, double session_wall) {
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
void Driver::rebatch(const SimState& whole, std::vector<JoinOffer> offers) {
    std::vector<SimState> states;
    std::vector<std::size_t> members;
    for (std::size_t k = 0; k < slots_.size(); ++k) {
        if (!in_batch(slots_[k])) continue;
        states.push_back(single_state(whole, slots_[k]));
        members.push_back(k);
    }
    for (JoinOffer& offer : offers) {
        const std::string why_not = take_in(offer, states, members);
        if (offer.answer) offer.answer(why_not.empty(), why_not);
    }
    install(std::move(states), members);
}

std::string Driver::take_in(const JoinOffer& offer, std::vector<SimState>& states, std::vector<std::size_t>& members) {
    bool added = false;
    try {
        RunSlot candidate = make_slot(offer.config, offer.out_dir);
        // A run that ended here may come again (its failed attempt put aside, retried).
        for (const RunSlot& r : slots_)
            if (!r.done && fs::weakly_canonical(r.dir) == fs::weakly_canonical(candidate.dir))
                throw std::runtime_error("the run directory '" + candidate.dir.string() + "' is already in this batch");
        if (fs::exists(candidate.dir / "result.json"))
            throw std::runtime_error("run directory '" + candidate.dir.string() +
                                     "' holds a finished run (result.json)");
        slots_.push_back(std::move(candidate));
        added = true;
        RunSlot& slot = slots_.back();
        SimState st;
        load_or_create(slot, st, true);
        make_ready(slot, st, elapsed());
        states.push_back(std::move(st));
        members.push_back(slots_.size() - 1);
        return "";
    } catch (const std::exception& e) {
        std::string why_not = e.what();
        if (why_not.empty()) why_not = "it could not be set up";
        wait_for_analysis();
        if (added) slots_.pop_back();
        return why_not;
    }
}

// Uploads states[m] (single runs at steps of their own) as the batch of slots members[m].
void Driver::install(std::vector<SimState> states, const std::vector<std::size_t>& members) {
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

std::vector<std::int64_t> Driver::own_exit_steps(const RunSlot& r,
                                                 const std::vector<std::int64_t>& batch_exit_step) const {
    std::vector<std::int64_t> own(static_cast<std::size_t>(r.count));
    for (int i = 0; i < r.count; ++i) {
        const std::int64_t e = batch_exit_step[static_cast<std::size_t>(r.first + i)];
        own[static_cast<std::size_t>(i)] = e >= 0 ? e - r.offset : -1;
    }
    return own;
}

SimState Driver::single_state(const SimState& whole, const RunSlot& r) {
    return whole.runs.size() == 1 ? whole : extract_run(whole, r.batch_run);
}

}  // namespace silo::run_driver_internal
