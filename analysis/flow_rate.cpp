#include "analysis/flow_rate.hpp"
#include "analysis/sample_statistics.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace silo::analysis {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

void require(bool condition, const char* message) {
    if (!condition) throw std::invalid_argument(std::string("measure_flow_rate: ") + message);
}

void validate(const DischargeLog& log, const FlowRateOptions& o) {
    require(std::isfinite(log.end_time) && log.end_time >= 0.0, "end_time must be finite and >= 0");
    require(std::isfinite(log.initial_mass) && log.initial_mass >= 0.0, "initial_mass must be >= 0");
    for (const ExitEvent& e : log.exits) {
        require(std::isfinite(e.time) && e.time >= 0.0, "exit times must be finite and >= 0");
        require(e.time <= log.end_time, "an exit happens after end_time");
        require(std::isfinite(e.mass) && e.mass > 0.0, "exit masses must be finite and > 0");
    }
    require(o.clog_gap_threshold > 0.0, "clog_gap_threshold must be > 0");
    require(o.start_mass_fraction >= 0.0 && o.end_mass_fraction <= 1.0 &&
                o.start_mass_fraction < o.end_mass_fraction,
            "need 0 <= start_mass_fraction < end_mass_fraction <= 1");
    require(o.min_start_time >= 0.0 && o.min_start_time < o.max_end_time,
            "need 0 <= min_start_time < max_end_time");
    require(o.blocks >= 2, "blocks must be >= 2 for a standard error");
    require(o.min_exits >= 1, "min_exits must be >= 1");
}

// First time the cumulative discharged mass reaches target (the exit that completes it), 0 for
// a target of 0, +inf if never. The small relative slack keeps round-off in the running sum
// from pushing the bound one exit later than intended.
double time_mass_reached(const std::vector<ExitEvent>& sorted, double target) {
    if (target <= 0.0) return 0.0;
    double cumulative = 0.0;
    for (const ExitEvent& e : sorted) {
        cumulative += e.mass;
        if (cumulative >= target * (1.0 - 1e-12)) return e.time;
    }
    return kInfinity;
}

double sample_std(const std::vector<double>& x, double mean) {
    double sum2 = 0.0;
    for (double v : x) sum2 += (v - mean) * (v - mean);
    return std::sqrt(sum2 / static_cast<double>(x.size() - 1));
}

double mean_of(const std::vector<double>& x, std::size_t first, std::size_t last) {
    double sum = 0.0;
    for (std::size_t i = first; i < last; ++i) sum += x[i];
    return sum / static_cast<double>(last - first);
}

FlowClassification classify(const DischargeLog& log, const FlowRateResult& r) {
    if (log.ended_clogged) return FlowClassification::permanent_clog;
    if (!r.has_flow_rate) return FlowClassification::no_flow;
    if (r.excluded_gaps > 0) return FlowClassification::intermittent;
    return FlowClassification::continuous;
}

std::vector<ExitEvent> sorted_by_time(const std::vector<ExitEvent>& exits) {
    std::vector<ExitEvent> sorted = exits;
    std::stable_sort(sorted.begin(), sorted.end(),
                     [](const ExitEvent& a, const ExitEvent& b) { return a.time < b.time; });
    return sorted;
}

// The window: the stricter of the mass-fraction bounds and the absolute time bounds, never past
// the run's end. False (with the note) when it is empty.
bool open_window(const DischargeLog& log, const FlowRateOptions& options, const std::vector<ExitEvent>& exits,
                 double reference_mass, FlowRateResult& r) {
    const double start_reached = time_mass_reached(exits, options.start_mass_fraction * reference_mass);
    const double end_reached = time_mass_reached(exits, options.end_mass_fraction * reference_mass);
    r.t_begin = std::max(start_reached, options.min_start_time);
    // A run that stopped on a permanent clog flowed until its last exit: what follows is the clog
    // itself (clog_time long, which may be shorter than clog_gap_threshold), not flowing time.
    const double flow_end = log.ended_clogged ? exits.back().time : log.end_time;
    r.t_end = std::min({end_reached, options.max_end_time, flow_end});
    if (!std::isfinite(r.t_begin)) {
        r.t_begin = r.t_end = log.end_time;
        r.note = "start_mass_fraction of the reference mass never left: empty window";
        return false;
    }
    if (!(r.t_end > r.t_begin)) {
        r.t_end = r.t_begin;
        r.note = "the window closes before it opens: empty window";
        return false;
    }
    return true;
}

// Exits counted in (t_begin, t_end]: when the window opens on an exit, that exit closes the
// first interval of the previous stretch, so each counted exit ends one interval inside.
std::vector<ExitEvent> exits_in_window(const std::vector<ExitEvent>& exits, FlowRateResult& r) {
    const auto before = [](double t, const ExitEvent& e) { return t < e.time; };
    const auto first = std::upper_bound(exits.begin(), exits.end(), r.t_begin, before);
    const auto last = std::upper_bound(first, exits.end(), r.t_end, before);
    const std::vector<ExitEvent> in_window(first, last);
    r.exits_in_window = in_window.size();
    for (const ExitEvent& e : in_window) r.mass_in_window += e.mass;
    return in_window;
}

// Clog exclusion over the marks t_begin, exits..., t_end. Returns each exit's flowing-time
// coordinate (time since t_begin minus the gaps before it), which places it in a block.
std::vector<double> exclude_clogs(const std::vector<ExitEvent>& in_window, const FlowRateOptions& options,
                                  FlowRateResult& r) {
    std::vector<double> flowing_clock;
    flowing_clock.reserve(in_window.size());
    double previous = r.t_begin;
    const auto account_interval = [&](double until) {
        if (until - previous > options.clog_gap_threshold) {
            ++r.excluded_gaps;
            r.excluded_time += until - previous;
        }
        previous = until;
    };
    for (const ExitEvent& e : in_window) {
        account_interval(e.time);
        flowing_clock.push_back(e.time - r.t_begin - r.excluded_time);
    }
    account_interval(r.t_end);
    const double window_time = r.t_end - r.t_begin;
    r.flowing_time = std::max(0.0, window_time - r.excluded_time);
    r.flowing_fraction = r.flowing_time / window_time;
    return flowing_clock;
}

// Block averaging: equal blocks of flowing time, one rate per block, standard error of their
// mean. Blocks much longer than the correlation time of the exits (arches forming and breaking)
// are independent, so this holds for correlated flows too, where the Poisson formula
// sqrt(Q / T) would not. Also the drift between the first and the second half of the blocks.
void block_errors(const std::vector<ExitEvent>& in_window, const std::vector<double>& flowing_clock,
                  const FlowRateOptions& options, FlowRateResult& r) {
    const auto n_blocks = static_cast<std::size_t>(options.blocks);
    const double block_time = r.flowing_time / static_cast<double>(n_blocks);
    std::vector<double> block_kg(n_blocks, 0.0), block_particles(n_blocks, 0.0);
    for (std::size_t i = 0; i < in_window.size(); ++i) {
        const auto b = std::min(n_blocks - 1, static_cast<std::size_t>(std::max(0.0, flowing_clock[i] / block_time)));
        block_kg[b] += in_window[i].mass / block_time;
        block_particles[b] += 1.0 / block_time;
    }
    const double root_n = std::sqrt(static_cast<double>(n_blocks));
    const double std_kg = sample_std(block_kg, r.q_kg_per_s);
    r.q_kg_per_s_stderr = std_kg / root_n;
    r.q_particles_per_s_stderr = sample_std(block_particles, r.q_particles_per_s) / root_n;

    const std::size_t half = n_blocks / 2;
    r.relative_drift = (mean_of(block_kg, n_blocks - half, n_blocks) - mean_of(block_kg, 0, half)) / r.q_kg_per_s;
    const double drift_stderr = std::sqrt(2.0 / static_cast<double>(half)) * std_kg / r.q_kg_per_s;
    if (drift_stderr > 0.0 && std::abs(r.relative_drift) > 3.0 * drift_stderr) {
        r.note = "the rate drifts across the window (relative drift " + std::to_string(r.relative_drift) +
                 "): the window may not be stationary";
    }
}

// Q over the window's flowing time with its block error, or the note saying why there is none.
void rate_in_window(const std::vector<ExitEvent>& in_window, const std::vector<double>& flowing_clock,
                    const FlowRateOptions& options, FlowRateResult& r) {
    if (r.exits_in_window < options.min_exits) {
        r.note = "too few exits in the window (" + std::to_string(r.exits_in_window) + " < min_exits " +
                 std::to_string(options.min_exits) + "): no flow rate";
    } else if (!(r.flowing_time > 0.0)) {
        r.note = "no flowing time left in the window: no flow rate";
    } else {
        r.has_flow_rate = true;
        r.q_kg_per_s = r.mass_in_window / r.flowing_time;
        r.q_particles_per_s = static_cast<double>(r.exits_in_window) / r.flowing_time;
        block_errors(in_window, flowing_clock, options, r);
    }
}

}  // namespace

FlowRateResult measure_flow_rate(const DischargeLog& log, const FlowRateOptions& options) {
    validate(log, options);
    FlowRateResult r;

    const std::vector<ExitEvent> exits = sorted_by_time(log.exits);
    double logged_mass = 0.0;
    for (const ExitEvent& e : exits) logged_mass += e.mass;
    const double reference_mass = log.initial_mass > 0.0 ? log.initial_mass : logged_mass;

    if (exits.empty()) {
        r.note = "no exits in the log";
    } else if (open_window(log, options, exits, reference_mass, r)) {
        const std::vector<ExitEvent> in_window = exits_in_window(exits, r);
        const std::vector<double> flowing_clock = exclude_clogs(in_window, options, r);
        rate_in_window(in_window, flowing_clock, options, r);
    }
    r.classification = classify(log, r);
    return r;
}

SeedAverage average_over_seeds(const std::vector<FlowRateResult>& runs) {
    SeedAverage a;
    std::vector<double> kg, particles;
    for (const FlowRateResult& run : runs) {
        if (!run.has_flow_rate) {
            ++a.seeds_skipped;
            continue;
        }
        kg.push_back(run.q_kg_per_s);
        particles.push_back(run.q_particles_per_s);
    }
    a.seeds_used = kg.size();
    const MeanAndError q_kg = mean_and_standard_error(kg), q_particles = mean_and_standard_error(particles);
    a.mean_q_kg_per_s = q_kg.mean;
    a.stderr_q_kg_per_s = q_kg.standard_error;
    a.mean_q_particles_per_s = q_particles.mean;
    a.stderr_q_particles_per_s = q_particles.standard_error;
    return a;
}

const char* to_string(FlowClassification classification) {
    switch (classification) {
        case FlowClassification::no_flow: return "no_flow";
        case FlowClassification::intermittent: return "intermittent";
        case FlowClassification::continuous: return "continuous";
        case FlowClassification::permanent_clog: return "permanent_clog";
    }
    return "unknown";
}

std::string to_json(const FlowRateResult& r) {
    nlohmann::ordered_json j;
    j["has_flow_rate"] = r.has_flow_rate;
    j["classification"] = to_string(r.classification);
    j["q_kg_per_s"] = r.q_kg_per_s;
    j["q_kg_per_s_stderr"] = r.q_kg_per_s_stderr;
    j["q_particles_per_s"] = r.q_particles_per_s;
    j["q_particles_per_s_stderr"] = r.q_particles_per_s_stderr;
    j["relative_drift"] = r.relative_drift;
    j["t_begin_s"] = r.t_begin;
    j["t_end_s"] = r.t_end;
    j["exits_in_window"] = r.exits_in_window;
    j["mass_in_window_kg"] = r.mass_in_window;
    j["excluded_gaps"] = r.excluded_gaps;
    j["excluded_time_s"] = r.excluded_time;
    j["flowing_time_s"] = r.flowing_time;
    j["flowing_fraction"] = r.flowing_fraction;
    j["note"] = r.note;
    return j.dump();
}

std::string to_json(const SeedAverage& a) {
    nlohmann::ordered_json j;
    j["mean_q_kg_per_s"] = a.mean_q_kg_per_s;  // nlohmann writes NaN as null
    j["stderr_q_kg_per_s"] = a.stderr_q_kg_per_s;
    j["mean_q_particles_per_s"] = a.mean_q_particles_per_s;
    j["stderr_q_particles_per_s"] = a.stderr_q_particles_per_s;
    j["seeds_used"] = a.seeds_used;
    j["seeds_skipped"] = a.seeds_skipped;
    return j.dump();
}

}  // namespace silo::analysis
