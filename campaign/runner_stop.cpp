// Stopping `silo campaign run`: the stop request (signals), the wall budget's note, and the
// `--for` duration.
#include <cctype>
#include <stdexcept>
#include <string_view>

#include "campaign/runner.hpp"
#include "campaign/runner_internal.hpp"

namespace silo::campaign::runner_internal {

std::atomic<bool> g_stop{false};
std::atomic<bool> g_budget_spent{false};
std::atomic<bool> g_disk_full{false};
std::atomic<bool> g_cannot_start{false};

std::string stop_note() {
    if (g_disk_full) return "paused: the disk was full; it resumes from its checkpoint (no attempt charged)";
    if (g_cannot_start)
        return "paused: `silo simulate` could not be started; it resumes from its checkpoint (no attempt charged)";
    return g_budget_spent ? "paused: the wall budget (--for) was spent; it resumes from its checkpoint"
                          : "interrupted by a signal; it resumes from its checkpoint";
}

}  // namespace silo::campaign::runner_internal

namespace silo::campaign {

void request_runner_stop() { runner_internal::g_stop.store(true); }

std::chrono::seconds parse_duration(const std::string& text) {
    const auto bad = [&text] {
        return std::invalid_argument("--for " + text.substr(0, 40) +
                                     ": not a duration (a number of seconds, or one number per unit, larger units first: 90s, 9m, 2h, 1h30m, 1d)");
    };
    static constexpr long long kMax = 366LL * 86400;  // a year: no run asks for more
    if (text.empty() || text.size() > 32) throw bad();
    long long total = 0;
    std::size_t pos = 0;
    char last_unit = 0;
    while (pos < text.size()) {
        std::size_t digits = pos;
        while (digits < text.size() && std::isdigit(static_cast<unsigned char>(text[digits]))) ++digits;
        if (digits == pos || digits - pos > 9) throw bad();
        const long long value = std::stoll(text.substr(pos, digits - pos));
        long long unit = 1;
        if (digits < text.size()) {
            // One number per unit, the larger units first ("1h30m"; not "9m9m" nor "30m1h").
            if (std::string_view("dhms").find(text[digits]) == std::string_view::npos) throw bad();
            constexpr std::string_view kUnits = "dhms";
            if (last_unit != 0 && kUnits.find(text[digits]) <= kUnits.find(last_unit)) throw bad();
            last_unit = text[digits];
            switch (text[digits]) {
                case 's': unit = 1; break;
                case 'm': unit = 60; break;
                case 'h': unit = 3600; break;
                case 'd': unit = 86400; break;
                default: throw bad();
            }
            ++digits;
        } else if (pos != 0) {
            throw bad();  // "1h30": a unit is missing
        }
        total += value * unit;
        if (total > kMax) throw std::invalid_argument("--for " + text + ": at most 366 days");
        pos = digits;
    }
    if (total <= 0) throw std::invalid_argument("--for " + text + ": must be longer than 0 s");
    return std::chrono::seconds(total);
}

}  // namespace silo::campaign
