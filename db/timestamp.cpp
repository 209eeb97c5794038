#include "db/timestamp.hpp"

#include <cstdio>
#include <stdexcept>

namespace silo::db {

namespace chr = std::chrono;

std::string to_iso8601(TimePoint time) {
    const auto ms = chr::floor<chr::milliseconds>(time);
    const auto day = chr::floor<chr::days>(ms);
    const chr::year_month_day date{day};
    const chr::hh_mm_ss clock{ms - day};
    char text[32];
    std::snprintf(text, sizeof text, "%04d-%02u-%02uT%02d:%02d:%02d.%03dZ",
                  static_cast<int>(date.year()), static_cast<unsigned>(date.month()),
                  static_cast<unsigned>(date.day()), static_cast<int>(clock.hours().count()),
                  static_cast<int>(clock.minutes().count()),
                  static_cast<int>(clock.seconds().count()),
                  static_cast<int>(clock.subseconds().count()));
    return text;
}

TimePoint from_iso8601(std::string_view text) {
    int year = 0;
    unsigned month = 0, day = 0;
    int hour = 0, minute = 0, second = 0, millis = 0, consumed = 0;
    const std::string copy(text);  // sscanf needs a terminated string
    const int fields = std::sscanf(copy.c_str(), "%4d-%2u-%2uT%2d:%2d:%2d%n", &year, &month, &day,
                                   &hour, &minute, &second, &consumed);
    if (fields != 6) throw std::invalid_argument("not an ISO-8601 time: " + copy);
    std::string_view rest = std::string_view(copy).substr(static_cast<size_t>(consumed));
    if (!rest.empty() && rest.front() == '.') {
        // Up to three digits of fraction; more are read but ignored below a millisecond.
        int digits = 0;
        size_t i = 1;
        for (; i < rest.size() && rest[i] >= '0' && rest[i] <= '9'; ++i, ++digits)
            if (digits < 3) millis = millis * 10 + (rest[i] - '0');
        for (int d = digits; d < 3; ++d) millis *= 10;
        rest.remove_prefix(i);
    }
    if (rest != "Z") throw std::invalid_argument("not an ISO-8601 UTC time: " + copy);
    const chr::year_month_day date{chr::year{year}, chr::month{month}, chr::day{day}};
    if (!date.ok() || hour > 23 || minute > 59 || second > 60)
        throw std::invalid_argument("invalid date or time: " + copy);
    return chr::sys_days{date} + chr::hours{hour} + chr::minutes{minute} + chr::seconds{second} +
           chr::milliseconds{millis};
}

}  // namespace silo::db
