// The supervisor of `silo campaign run`: the live board or appended lines, the wall budget
// (`--for`), and the periodic look for tasks of dead workers.
#include <sys/ioctl.h>

#include <cstdio>
#include <sstream>

#include "campaign/format.hpp"
#include "campaign/layout.hpp"
#include "campaign/runner_internal.hpp"
#include "engine/io/json_file.hpp"

namespace silo::campaign::runner_internal {

namespace {

// How often the supervisor looks for tasks of dead workers while the campaign runs (another
// runner on this directory may have been killed).
constexpr auto kRecoveryInterval = std::chrono::seconds(10);

int terminal_width() {
    struct winsize w {};
    if (ioctl(STDERR_FILENO, TIOCGWINSZ, &w) == 0 && w.ws_col > 20) return w.ws_col;
    return 120;
}

}  // namespace

std::string Runner::slot_line(int index, const Slot& slot, const db::Task& task) const {
    std::ostringstream s;
    s << "  w" << index;
    if (slot.device >= 0) s << " gpu" << slot.device;
    s << "  " << (task.kind == db::TaskKind::fill ? "fill      " : "discharge ") << task_label(task);
    if (layout::task_id_problem(task.id)) return s.str() + "  (not a task id: refused)";
    // Before progress.json: that of a paused run waiting to join is its last attempt's.
    if (const auto asked = slot.joining.find(task.id); asked != slot.joining.end()) {
        const double waiting_for = std::chrono::duration<double>(SteadyClock::now() - asked->second).count();
        return s.str() + "  waiting to join batch " + slot.batch + " (" + format_duration(waiting_for) + ")";
    }
    const fs::path run = layout::run_dir(layout::task_dir(options_.campaign_dir, task.id));
    if (slot.tasks.size() > 1 && fs::exists(run / "result.json")) return s.str() + "  finished (batch goes on)";
    const auto p = read_json_file(run / "progress.json");
    const double running_for = std::chrono::duration<double>(SteadyClock::now() - slot.since).count();
    if (!p) {
        s << "  starting (" << format_duration(running_for) << ")";
        return s.str();
    }
    char text[160];
    std::snprintf(text, sizeof text, "  t %.2f/%.3g s", p->value("simulated_time", 0.0), p->value("max_time", 0.0));
    s << text;
    if (task.kind == db::TaskKind::discharge) {
        std::snprintf(text, sizeof text, "  out %lld  Q %.1f g/s", static_cast<long long>(p->value("exits", 0LL)),
                      1e3 * p->value("flow_rate_kg_s", 0.0));
        s << text;
    }
    s << "  ETA " << format_duration(p->value("eta_seconds", -1.0));
    return s.str();
}

std::vector<std::string> Runner::board(const db::StateCounts& c) {
    std::vector<std::string> lines;
    const double elapsed = std::chrono::duration<double>(SteadyClock::now() - started_).count();
    std::lock_guard lock(mutex_);
    // A task claimed to join a full batch counts as running in the database; the bar says how
    // many of those wait, so that "running" never reads as more than the batches hold.
    std::size_t joining = 0;
    for (const Slot& slot : slots_)
        if (slot.busy) joining += slot.joining.size();
    std::ostringstream bar;
    bar << progress_bar(c.done, c.total()) << " " << c.done << "/" << c.total() << " done, " << c.running << " running";
    if (joining > 0) bar << " (" << joining << " waiting to join)";
    bar << ", " << c.pending << " pending, " << c.failed << " failed   " << format_duration(elapsed);
    lines.push_back(bar.str());
    for (std::size_t k = 0; k < slots_.size(); ++k)
        if (slots_[k].busy)
            for (const db::Task& t : slots_[k].tasks) lines.push_back(slot_line(static_cast<int>(k), slots_[k], t));
    return lines;
}

void Runner::supervise(db::CampaignDb& db) {
    started_ = SteadyClock::now();
    auto last_recovery = SteadyClock::now();
    auto last_board = SteadyClock::now() - std::chrono::hours(1);
    int drawn = 0;  // lines of the live board on screen
    const int width = terminal_width();
    for (;;) {
        std::deque<std::string> messages;
        bool finished = false;
        {
            std::unique_lock lock(mutex_);
            wake_.wait_for(lock, std::chrono::seconds(1),
                           [&] { return !messages_.empty() || active_workers_ == 0; });
            messages.swap(messages_);
            finished = active_workers_ == 0;
        }
        const auto now = SteadyClock::now();
        if (!finished && options_.wall_budget.count() > 0 && now - started_ >= options_.wall_budget && !g_stop) {
            // The same path as SIGTERM: children checkpoint at the end of their chunk.
            g_budget_spent.store(true);
            g_stop.store(true);
            messages.push_back("note   the wall budget of " + format_duration(static_cast<double>(options_.wall_budget.count())) +
                               " is spent: checkpointing the running tasks");
        }
        if (!finished && now - last_recovery > kRecoveryInterval) {
            last_recovery = now;
            if (const auto n = recover(db); n > 0)
                messages.push_back("requeued " + std::to_string(n) + " tasks of workers that are gone");
        }
        if (quiet_) {
            if (finished) break;
            continue;
        }
        db::StateCounts counts;
        try {
            counts = db.counts_by_state();
        } catch (const std::exception&) {
            continue;  // busy: next time
        }
        if (live_) {
            if (drawn > 0) display_ << "\x1b[" << drawn << "F\x1b[J";  // back to the board's top, clear
            for (const auto& m : messages) display_ << printable(m) << "\n";
            drawn = 0;
            if (!finished) {
                for (std::string line : board(counts)) {
                    line = printable(line);
                    if (static_cast<int>(line.size()) >= width) line.resize(static_cast<std::size_t>(width - 1));
                    display_ << line << "\n";
                    ++drawn;
                }
            }
        } else {
            for (const auto& m : messages) display_ << printable(m) << "\n";
            if (!finished && now - last_board >= std::chrono::duration<double>(options_.lines_interval_s)) {
                last_board = now;
                for (const auto& line : board(counts)) display_ << printable(line) << "\n";
            }
        }
        display_.flush();
        if (finished) break;
    }
}

}  // namespace silo::campaign::runner_internal
