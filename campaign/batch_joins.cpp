#include "campaign/batch_joins.hpp"

#include <algorithm>
#include <system_error>

#include "engine/core/json_input.hpp"
#include "engine/io/json_file.hpp"

namespace silo::campaign::batch_joins {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// Requests are numbered by the runner from 0; a larger number, or a name of another form, is
// not one of its files.
constexpr int kMaxRequest = 999999999;
// Far above a request's one {"config", "out"} entry; a larger file is not one of the runner's.
constexpr std::uintmax_t kMaxRequestBytes = 64 * 1024;

std::optional<int> request_number(const std::string& name, const std::string& suffix) {
    if (name.size() <= suffix.size() || name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0)
        return std::nullopt;
    const std::string digits = name.substr(0, name.size() - suffix.size());
    if (digits.empty() || digits.size() > 9 || !std::all_of(digits.begin(), digits.end(), [](char c) {
            return c >= '0' && c <= '9';
        }))
        return std::nullopt;
    const int n = std::stoi(digits);
    if (n > kMaxRequest) return std::nullopt;
    return n;
}

fs::path file(const fs::path& dir, int n, const char* suffix) { return dir / (std::to_string(n) + suffix); }

}  // namespace

fs::path join_dir(const fs::path& batch_file) {
    return batch_file.parent_path() / (batch_file.stem().string() + ".joins");
}

void write_request(const fs::path& dir, int n, const json& entry) {
    fs::create_directories(dir);
    write_json_atomically(file(dir, n, ".request.json"), entry);
}

std::optional<Answer> read_answer(const fs::path& dir, int n) {
    const auto j = read_json_file(file(dir, n, ".answer.json"));
    if (!j || !j->is_object()) return std::nullopt;
    Answer a;
    a.joined = j->value("joined", false);
    a.reason = j->value("reason", std::string("(no reason given)"));
    return a;
}

void remove_request(const fs::path& dir, int n) {
    std::error_code ec;
    for (const char* suffix : {".request.json", ".taken", ".answer.json"}) fs::remove(file(dir, n, suffix), ec);
}

std::optional<std::string> awaited_batch(const fs::path& batches_dir, const std::string& out) {
    std::error_code ec;
    for (const auto& d : fs::directory_iterator(batches_dir, ec)) {
        if (d.symlink_status(ec).type() != fs::file_type::directory || d.path().extension() != ".joins") continue;
        for (const auto& e : fs::directory_iterator(d.path(), ec)) {
            if (e.symlink_status(ec).type() != fs::file_type::regular) continue;
            const std::string name = e.path().filename().string();
            auto n = request_number(name, ".request.json");
            if (!n) n = request_number(name, ".taken");
            if (!n || fs::exists(file(d.path(), *n, ".answer.json"), ec)) continue;
            if (e.file_size(ec) > kMaxRequestBytes) continue;  // one entry is a few hundred bytes
            const auto j = read_json_file(e.path());
            if (j && j->is_object() && j->value("out", std::string()) == out) return d.path().stem().string();
        }
    }
    return std::nullopt;
}

std::vector<TakenRequest> take_requests(const fs::path& dir, int most) {
    std::vector<int> numbers;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir, ec)) {
        // A link or a directory is not one of the runner's files.
        if (e.symlink_status(ec).type() != fs::file_type::regular) continue;
        if (const auto n = request_number(e.path().filename().string(), ".request.json")) numbers.push_back(*n);
    }
    std::sort(numbers.begin(), numbers.end());
    std::vector<TakenRequest> out;
    for (const int n : numbers) {
        if (static_cast<int>(out.size()) >= most) break;
        const fs::path taken = file(dir, n, ".taken");
        fs::rename(file(dir, n, ".request.json"), taken, ec);
        if (ec) continue;  // gone meanwhile (the runner took it back)
        TakenRequest r;
        r.n = n;
        try {
            r.entry = read_json_strictly(taken.string());
        } catch (const std::exception& e) {
            r.problem = std::string("the join request is not valid JSON: ") + e.what();
        }
        out.push_back(std::move(r));
    }
    return out;
}

void write_answer(const fs::path& dir, int n, bool joined, const std::string& reason) {
    json j = {{"joined", joined}};
    if (!joined) j["reason"] = reason;
    write_json_atomically(file(dir, n, ".answer.json"), j);
    std::error_code ec;
    fs::remove(file(dir, n, ".taken"), ec);
}

}  // namespace silo::campaign::batch_joins
