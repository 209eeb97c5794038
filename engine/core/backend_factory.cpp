// The backends by name, and without a CUDA build the CUDA backend reported as unavailable, with
// the reason.
#include <stdexcept>

#include "engine/core/backend.hpp"
#include "engine/core/names.hpp"

namespace silo {
#ifndef SILO_HAVE_CUDA
std::unique_ptr<Backend> make_cuda_backend(int, std::string& why_not) {
    why_not = "this silo was built without CUDA (no nvcc found at configure time, or SILO_CUDA=OFF)";
    return nullptr;
}
#endif

const std::vector<std::string>& backend_names() {
    static const std::vector<std::string> names{"cpu", "cuda"};
    return names;
}

void check_backend_name(const std::string& name) {
    for (const std::string& allowed : backend_names())
        if (name == allowed) return;
    std::string list;
    for (const std::string& allowed : backend_names()) list += (list.empty() ? "" : ", ") + allowed;
    throw std::invalid_argument("backend '" + printable(name) + "' is not one of " + list);
}

std::unique_ptr<Backend> make_backend(const std::string& name, int threads, int device) {
    check_backend_name(name);
    if (name == "cpu") return make_cpu_backend(threads);
    std::string why;
    std::unique_ptr<Backend> backend = make_cuda_backend(device, why);
    if (!backend) throw std::runtime_error("--backend cuda is not available: " + why);
    return backend;
}
}  // namespace silo
