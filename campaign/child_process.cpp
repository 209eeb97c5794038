#include "campaign/child_process.hpp"

#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <sstream>

namespace silo::campaign {

std::optional<unsigned long long> process_start_time(pid_t pid) {
    std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
    if (!in) return std::nullopt;
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    // The command name (field 2) is in parentheses and may contain spaces: count from after it.
    const auto paren = text.rfind(')');
    if (paren == std::string::npos) return std::nullopt;
    std::istringstream fields(text.substr(paren + 1));
    std::string field;
    // Fields 3 ... 22; the start time is field 22.
    for (int k = 3; k <= 22; ++k)
        if (!(fields >> field)) return std::nullopt;
    try {
        return std::stoull(field);
    } catch (const std::exception&) {
        return std::nullopt;
    }
}

std::string host_name() {
    char name[256] = {};
    if (gethostname(name, sizeof name - 1) != 0) return "localhost";
    return name;
}

std::string make_worker_id(int index) {
    const pid_t pid = getpid();
    return host_name() + ":" + std::to_string(pid) + ":" +
           std::to_string(process_start_time(pid).value_or(0)) + ":w" + std::to_string(index);
}

std::optional<WorkerId> parse_worker_id(const std::string& text) {
    // From the right: the host is everything before the last three fields.
    const auto w = text.rfind(':');
    if (w == std::string::npos) return std::nullopt;
    const auto s = text.rfind(':', w - 1);
    if (s == std::string::npos || s == 0) return std::nullopt;
    const auto p = text.rfind(':', s - 1);
    if (p == std::string::npos) return std::nullopt;
    try {
        WorkerId id;
        id.host = text.substr(0, p);
        id.pid = static_cast<pid_t>(std::stol(text.substr(p + 1, s - p - 1)));
        id.start_time = std::stoull(text.substr(s + 1, w - s - 1));
        return id;
    } catch (const std::exception&) {
        return std::nullopt;
    }
}

bool worker_is_dead_on_this_host(const std::string& worker_id) {
    const auto id = parse_worker_id(worker_id);
    if (!id || id->host != host_name()) return false;
    const auto start = process_start_time(id->pid);
    return !start || *start != id->start_time;
}

std::string last_error_line(const std::filesystem::path& log) {
    std::ifstream in(log, std::ios::binary);
    if (!in) return "(no log)";
    in.seekg(0, std::ios::end);
    const auto size = static_cast<long long>(in.tellg());
    in.seekg(std::max<long long>(0, size - 16384));
    std::string line, last, last_silo;
    while (std::getline(in, line)) {
        if (line.empty() || line.rfind("== ", 0) == 0) continue;
        last = line;
        if (line.rfind("silo", 0) == 0) last_silo = line;
    }
    return !last_silo.empty() ? last_silo : !last.empty() ? last : "(nothing in the log)";
}

}  // namespace silo::campaign
