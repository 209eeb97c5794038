#include "campaign/devices.hpp"

#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "process/child_process.hpp"

namespace silo::campaign {
namespace {

std::vector<std::string> split_commas(const std::string& text) {
    std::vector<std::string> items;
    std::stringstream in(text);
    std::string item;
    while (std::getline(in, item, ','))
        if (!item.empty()) items.push_back(item);
    return items;
}

std::string join(const std::vector<int>& v) {
    std::string out;
    for (int k : v) out += (out.empty() ? "" : ", ") + std::to_string(k);
    return out;
}

int parse_index(const std::string& item, const std::string& context) {
    std::size_t used = 0;
    int value = -1;
    try {
        value = std::stoi(item, &used);
    } catch (const std::exception&) {
        used = 0;
    }
    if (used != item.size() || value < 0)
        throw std::invalid_argument(context + ": '" + item + "' is not a device index (0, 1, ...)");
    return value;
}

// `nvidia-smi -L`'s list, nullopt where it cannot be run or fails (no driver, no GPU).
std::optional<std::string> nvidia_smi_list() {
    ChildSpec spec = captured_command({"nvidia-smi", "-L"});
    spec.stderr_to = ChildOutput::discarded;
    try {
        const ChildOutputText listed = run_to_end(spec);
        if (WIFEXITED(listed.status) && WEXITSTATUS(listed.status) == 0) return listed.out;
    } catch (const std::exception&) {  // not started: no GPU to be found this way
    }
    return std::nullopt;
}

}  // namespace

VisibleDevices visible_devices() {
    VisibleDevices found;
    if (const char* fake = std::getenv("SILO_FAKE_GPUS")) {
        found.fake = true;
        found.source = "SILO_FAKE_GPUS=" + std::string(fake);
        for (const auto& item : split_commas(fake)) found.indices.push_back(parse_index(item, "SILO_FAKE_GPUS"));
        return found;
    }
    if (const char* cvd = std::getenv("CUDA_VISIBLE_DEVICES")) {
        // The runtime numbers the listed devices 0..n-1, whatever they are called (index or
        // UUID); an invalid entry hides it and every later one.
        found.source = "CUDA_VISIBLE_DEVICES=" + std::string(cvd);
        int n = 0;
        for (const auto& item : split_commas(cvd)) {
            if (item == "-1") break;
            found.indices.push_back(n++);
        }
        return found;
    }
    found.source = "nvidia-smi -L";
    if (const auto out = nvidia_smi_list()) {
        std::istringstream lines(*out);
        std::string line;
        int n = 0;
        while (std::getline(lines, line))
            if (line.rfind("GPU ", 0) == 0) found.indices.push_back(n++);
    }
    return found;
}

std::vector<int> parse_gpu_list(const std::string& text, const VisibleDevices& visible) {
    if (visible.indices.empty())
        throw std::invalid_argument("--gpus " + text + ": no GPU is visible on this machine (" +
                                    visible.source + " found none); run with --backend cpu");
    if (text == "all") return visible.indices;
    std::vector<int> chosen;
    for (const auto& item : split_commas(text)) {
        const int index = parse_index(item, "--gpus " + text);
        if (std::find(visible.indices.begin(), visible.indices.end(), index) == visible.indices.end())
            throw std::invalid_argument("--gpus " + text + ": device " + std::to_string(index) +
                                        " is not visible (visible: " + join(visible.indices) + ", from " +
                                        visible.source + ")");
        if (std::find(chosen.begin(), chosen.end(), index) != chosen.end())
            throw std::invalid_argument("--gpus " + text + ": device " + std::to_string(index) +
                                        " is listed twice");
        chosen.push_back(index);
    }
    if (chosen.empty()) throw std::invalid_argument("--gpus: give 'all' or device indices such as 0,1");
    return chosen;
}

}  // namespace silo::campaign
