#include "engine/run/run_driver.hpp"

#include <algorithm>
#include <chrono>
#include <limits>
#include <optional>
#include <stdexcept>

#include "engine/run/batch_driver.hpp"

namespace silo {

namespace run_driver_internal {

Driver::Driver(const std::vector<RunConfig>& configs, const std::vector<std::string>& dirs, Backend& b,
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

std::vector<RunSummary> Driver::run() {
    prepare();
    t0_ = std::chrono::steady_clock::now();
    last_checkpoint_ = t0_;
    steps_this_session_ = 0;
    while (any_live()) {
        const std::vector<std::size_t> at_end = advance_to_next_end();
        record_chunk_end(at_end);
        write_due_outputs(at_end);
        const std::vector<RunEnding> ending = endings_at(at_end);
        const bool stop_asked = opt_.stop_request && opt_.stop_request->load();
        if (change_members(ending, stop_asked)) continue;
        if (checkpoint_or_halt(stop_asked)) break;
    }
    wait_for_analysis();
    std::vector<RunSummary> out;
    for (const RunSlot& r : slots_) out.push_back(r.summary);
    return out;
}

std::vector<std::size_t> Driver::advance_to_next_end() {
    const std::int64_t step = current_step_;
    std::int64_t target = std::numeric_limits<std::int64_t>::max();
    for (const RunSlot& r : slots_)
        if (in_batch(r)) target = std::min(target, r.offset + r.ends.next_after(step - r.offset));
    backend_.advance(target - step);
    current_step_ = target;
    steps_this_session_ += target - step;
    std::vector<std::size_t> at_end;
    for (std::size_t k = 0; k < slots_.size(); ++k)
        if (in_batch(slots_[k]) && slots_[k].ends.at(own_step(slots_[k]))) at_end.push_back(k);
    return at_end;
}

void Driver::record_chunk_end(const std::vector<std::size_t>& at_end) {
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
}

void Driver::write_due_outputs(const std::vector<std::size_t>& at_end) {
    std::vector<std::size_t> snapshot_due, analysis_due;
    for (const std::size_t k : at_end) {
        if (snapshot_steps_ > 0 && own_step(slots_[k]) % snapshot_steps_ == 0) snapshot_due.push_back(k);
        if (analysis_due_now(slots_[k])) analysis_due.push_back(k);
    }
    if (!snapshot_due.empty()) write_snapshots(snapshot_due);
    if (!analysis_due.empty()) analyse(analysis_due);
}

std::vector<RunEnding> Driver::endings_at(const std::vector<std::size_t>& at_end) {
    std::vector<RunEnding> ending;
    for (const std::size_t k : at_end) {
        RunSlot& r = slots_[k];
        const std::string failure = failure_of(r);
        const std::string stop = failure.empty() ? stop_condition(r) : "";
        if (opt_.on_progress) opt_.on_progress(progress_of(r, static_cast<int>(k), elapsed()));
        if (!failure.empty()) ending.push_back({k, "failed", failure});
        else if (!stop.empty()) ending.push_back({k, status_of(stop), stop});
    }
    return ending;
}

bool Driver::change_members(const std::vector<RunEnding>& ending, bool stop_asked) {
    std::optional<SimState> whole;
    if (!ending.empty()) {
        whole.emplace();
        backend_.download(*whole);
        for (const RunEnding& e : ending) finish(slots_[e.slot], *whole, e.status, e.reason, elapsed());
    }
    std::vector<JoinOffer> offers;
    if (opt_.join_offers && !stop_asked) {
        const auto live = std::count_if(slots_.begin(), slots_.end(), [](const RunSlot& r) { return !r.done; });
        offers = opt_.join_offers(static_cast<int>(live));
    }
    if (ending.empty() && offers.empty()) return false;
    if (!whole) {
        whole.emplace();
        backend_.download(*whole);
    }
    // The finished runs leave, the offered ones join; the others continue unchanged.
    rebatch(*whole, std::move(offers));
    return true;
}

bool Driver::checkpoint_or_halt(bool stop_asked) {
    const bool halt = stop_asked || (opt_.halt_after_steps > 0 && steps_this_session_ >= opt_.halt_after_steps);
    const bool periodic =
        (opt_.checkpoint_every_steps > 0 && current_step_ % opt_.checkpoint_every_steps == 0) ||
        std::chrono::duration<double>(std::chrono::steady_clock::now() - last_checkpoint_).count() >=
            checkpoint_wall_interval_;
    if (periodic || halt) {
        checkpoint(elapsed());
        last_checkpoint_ = std::chrono::steady_clock::now();
    }
    if (halt) mark_interrupted(stop_asked);
    return halt;
}

bool Driver::any_live() const {
    return std::any_of(slots_.begin(), slots_.end(), [](const RunSlot& r) { return !r.done; });
}

double Driver::elapsed() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
}

}  // namespace run_driver_internal

RunSummary run_protocol(const RunConfig& config, Backend& backend, const RunOptions& options) {
    run_driver_internal::Driver d({config}, {options.out_dir}, backend, options);
    return d.run().at(0);
}

std::vector<RunSummary> run_batch(const std::vector<RunConfig>& configs,
                                  const std::vector<std::string>& out_dirs, Backend& backend,
                                  const RunOptions& options) {
    run_driver_internal::Driver d(configs, out_dirs, backend, options);
    return d.run();
}

}  // namespace silo
