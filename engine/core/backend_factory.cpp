// Without a CUDA build the CUDA backend is reported as unavailable, with the reason.
#include "engine/core/backend.hpp"

namespace silo {
#ifndef SILO_HAVE_CUDA
std::unique_ptr<Backend> make_cuda_backend(int, std::string& why_not) {
    why_not = "this silo was built without CUDA (no nvcc found at configure time, or SILO_CUDA=OFF)";
    return nullptr;
}
#endif
}  // namespace silo
