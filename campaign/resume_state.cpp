#include "campaign/resume_state.hpp"

#include <algorithm>
#include <cctype>
#include <system_error>

#include "campaign/campaign_dir.hpp"
#include "campaign/layout.hpp"
#include "engine/io/checkpoint.hpp"

namespace silo::campaign {
namespace fs = std::filesystem;

namespace {

// The step of "ckpt_000000012000.ckpt", or -1 for any other name (those are not the driver's).
std::int64_t checkpoint_step(const fs::path& file) {
    const std::string name = file.filename().string();
    if (name.rfind("ckpt_", 0) != 0 || file.extension() != ".ckpt") return -1;
    const std::string digits = name.substr(5, name.size() - 10);
    if (digits.empty() || digits.size() > 18) return -1;
    for (const char c : digits)
        if (!std::isdigit(static_cast<unsigned char>(c))) return -1;
    return std::stoll(digits);
}

std::string first_line(std::string text) {
    if (const auto nl = text.find('\n'); nl != std::string::npos) text.resize(nl);
    return text;
}

}  // namespace

ResumeState resume_state(const fs::path& run_dir) {
    ResumeState state;
    std::error_code ec;
    if (fs::exists(run_dir / "result.json", ec)) {
        state.kind = ResumeState::Kind::finished;
        return state;
    }
    std::vector<std::pair<std::int64_t, fs::path>> checkpoints;
    // progress.json counts too: a run directory moved without its checkpoints (a pack taken
    // elsewhere, a copy of the database and logs) still says how far the run had come.
    bool run_files = fs::exists(run_dir / "run.h5", ec) || fs::exists(run_dir / "progress.json", ec);
    for (const auto& e : fs::directory_iterator(run_dir / "checkpoints", ec)) {
        if (const std::int64_t step = checkpoint_step(e.path()); step >= 0) checkpoints.emplace_back(step, e.path());
        if (e.path().extension() == ".h5") run_files = true;
    }
    std::sort(checkpoints.rbegin(), checkpoints.rend());
    for (const auto& [step, file] : checkpoints) {
        try {
            SimState s;
            DriverProgress progress;
            std::string config, analysis;
            read_checkpoint(file.string(), s, progress, config, analysis);
            state.kind = ResumeState::Kind::resumable;
            state.step = step;
            return state;
        } catch (const std::exception& e) {
            state.damaged.push_back({file, first_line(e.what())});
        }
    }
    if (!checkpoints.empty()) state.kind = ResumeState::Kind::unreadable;
    else if (run_files) state.kind = ResumeState::Kind::missing;
    return state;
}

std::string ResumeState::note() const {
    switch (kind) {
        case Kind::fresh:
        case Kind::finished: return "";
        case Kind::resumable:
            if (damaged.empty()) return "";
            return "newest checkpoint " + damaged.front().file.filename().string() +
                   " cannot be read: resumes from the older one at step " + std::to_string(step);
        case Kind::missing: return "checkpoint missing (run files or progress but no checkpoints/ckpt_*.ckpt): starts afresh";
        case Kind::unreadable:
            return "no checkpoint can be read (" + damaged.front().reason + "): starts afresh";
    }
    return "";
}

fs::path set_damaged_checkpoints_aside(const fs::path& task_dir, const ResumeState& state) {
    fs::path to;
    for (int k = 1;; ++k) {
        to = task_dir / ("damaged-checkpoints-" + std::to_string(k));
        if (!fs::exists(to)) break;
    }
    fs::create_directories(to);
    for (const auto& d : state.damaged) {
        fs::rename(d.file, to / d.file.filename());
        const fs::path copy = fs::path(d.file).replace_extension(".h5");
        if (fs::exists(copy)) fs::rename(copy, to / copy.filename());
    }
    return to;
}

ResumePreparation prepare_resume(const fs::path& task_dir) {
    const ResumeState state = resume_state(layout::run_dir(task_dir));
    if (state.kind == ResumeState::Kind::missing || state.kind == ResumeState::Kind::unreadable) {
        int k = 1;
        while (fs::exists(task_dir / ("unresumable-" + std::to_string(k)))) ++k;
        archive_run(task_dir, "unresumable");
        return {"resume_failed", state.note() + "; the run's files are kept in unresumable-" + std::to_string(k)};
    }
    if (state.kind == ResumeState::Kind::resumable && !state.damaged.empty()) {
        const fs::path aside = set_damaged_checkpoints_aside(task_dir, state);
        return {"resume_fallback", state.note() + " (" + state.damaged.front().reason +
                                       "); the damaged files are kept in " + aside.filename().string()};
    }
    return {};
}

}  // namespace silo::campaign
