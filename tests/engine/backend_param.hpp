// Physics tests run through the same code on every backend: TEST_P over the backend name,
// skipped with a message where a backend is not available (no CUDA build, or no GPU).
#pragma once

#include <gtest/gtest.h>

#include <memory>
#include <stdexcept>
#include <string>

#include "engine/core/backend.hpp"
#include "engine/core/config.hpp"
#include "engine/core/sim_state.hpp"
#include "validation/setup.hpp"

namespace silo::test {

// nullptr where the backend is not available: the caller skips with the reason.
inline std::unique_ptr<Backend> make_backend_or_skip(const std::string& name, int threads = 1) {
    try {
        return make_backend(name, threads, 0);
    } catch (const std::runtime_error&) {
        return nullptr;
    }
}

#define SILO_BACKEND_OR_SKIP(var, name)                                              \
    auto var = ::silo::test::make_backend_or_skip(name);                              \
    if (!var) {                                                                       \
        std::string why_;                                                             \
        ::silo::make_cuda_backend(0, why_);                                           \
        GTEST_SKIP() << "backend " << name << " not available: " << why_;             \
    }

// Paper parameters, a state of n particles, the derived axis and omega: the validation checks'
// own helpers (validation/setup.hpp).
using validation::make_state;
using validation::paper_params;
using validation::refresh_derived;
using validation::one_particle;

// Test names end in /cpu or /cuda (filter with --gtest_filter='*/cuda').
inline std::string backend_name(const ::testing::TestParamInfo<std::string>& info) { return info.param; }

inline const std::vector<std::string>& all_backends() {
    static const std::vector<std::string> b = {"cpu", "cuda"};
    return b;
}

}  // namespace silo::test
