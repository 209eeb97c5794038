// Physics tests run through the same code on every backend: TEST_P over the backend name,
// skipped with a message where a backend is not available (no CUDA build, or no GPU).
#pragma once

#include <gtest/gtest.h>

#include <memory>
#include <string>

#include "engine/core/backend.hpp"
#include "engine/core/config.hpp"
#include "engine/core/sim_state.hpp"

namespace silo::test {

inline std::unique_ptr<Backend> make_backend_or_skip(const std::string& name, int threads = 1) {
    if (name == "cpu") return make_cpu_backend(threads);
    std::string why;
    auto b = make_cuda_backend(0, why);
    return b;  // nullptr: caller skips with `why`
}

#define SILO_BACKEND_OR_SKIP(var, name)                                              \
    auto var = ::silo::test::make_backend_or_skip(name);                              \
    if (!var) {                                                                       \
        std::string why_;                                                             \
        ::silo::make_cuda_backend(0, why_);                                           \
        GTEST_SKIP() << "backend " << name << " not available: " << why_;             \
    }

// Paper parameters for the given shape, as a RunParams (walls from `silo`).
inline RunParams paper_params(ShapeKind shape, double aspect_ratio = 3.3) {
    RunConfig c;
    c.particles.shape = shape;
    c.particles.aspect_ratio = aspect_ratio;
    return make_run_params(c);
}

// A state of n particles at rest at the origin, orientation identity (axis +z); the caller
// places them. Neighbour lists are built by the backend on first advance.
inline SimState make_state(const RunParams& rp, int n, double skin, double dt = 1e-6) {
    SimState s;
    s.runs = {rp};
    s.dt = dt;
    s.skin = skin;
    s.resize(n);
    for (int i = 0; i < n; ++i) s.axis[i] = body_axis(s.q[i]);
    return s;
}

// Recompute the cached axis / omega after the test changed q or L.
inline void refresh_derived(SimState& s) {
    for (int i = 0; i < s.size(); ++i) {
        s.axis[i] = body_axis(s.q[i]);
        s.omega[i] = angular_velocity(s.axis[i], s.L[i], inertia_of(s.runs[s.run[i]]));
    }
}

// Test names end in /cpu or /cuda (filter with --gtest_filter='*/cuda').
inline std::string backend_name(const ::testing::TestParamInfo<std::string>& info) { return info.param; }

inline const std::vector<std::string>& all_backends() {
    static const std::vector<std::string> b = {"cpu", "cuda"};
    return b;
}

}  // namespace silo::test
