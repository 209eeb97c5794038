// What every check needs to set up a few particles on a backend: the paper's parameters, walls
// moved out of the way, a state of n particles, and small fits of time series.
#pragma once

#include <cmath>
#include <vector>

#include "analysis/sample_statistics.hpp"
#include "engine/core/config.hpp"
#include "engine/core/sim_state.hpp"

namespace silo::validation {

constexpr double kG = 9.8;
constexpr double kMu = 0.5;  // the paper's friction coefficient, the default of the config

// Paper parameters for the given shape, as the config's defaults derive them.
inline RunParams paper_params(ShapeKind shape, double aspect_ratio = 3.3) {
    RunConfig config;
    config.particles.shape = shape;
    config.particles.aspect_ratio = aspect_ratio;
    return make_run_params(config);
}

// Side wall far away, closed static bottom, no gravity: free particles high above the bottom.
inline RunParams free_space_params(ShapeKind shape, double aspect_ratio = 3.3) {
    RunParams params = paper_params(shape, aspect_ratio);
    params.gravity = {0.0, 0.0, 0.0};
    params.silo.silo_radius = 100.0;
    params.silo.orifice_radius = 0.0;
    params.silo.bottom_omega = 0.0;
    return params;
}

// A state of n particles at rest at the origin, orientation identity (axis +z); the caller
// places them. Neighbour lists are built by the backend on first advance.
inline SimState make_state(const RunParams& params, int n, double skin, double dt = 1e-6) {
    SimState state;
    state.runs = {params};
    state.dt = dt;
    state.skin = skin;
    state.resize(n);
    for (int i = 0; i < n; ++i) state.axis[i] = body_axis(state.q[i]);
    return state;
}

// The usual skin (0.15 d) for particles of these parameters.
inline double default_skin(const RunParams& params) { return 0.15 * 2 * params.shape.radius; }

// Recompute the cached axis and omega after q or L changed.
inline void refresh_derived(SimState& state) {
    for (int i = 0; i < state.size(); ++i) {
        state.axis[i] = body_axis(state.q[i]);
        state.omega[i] = angular_velocity(state.axis[i], state.L[i], inertia_of(state.runs[state.run[i]]));
    }
}

// One particle at rest at x with orientation q, with the usual skin.
inline SimState one_particle(const RunParams& params, Vec3 x, Quat q = {1, 0, 0, 0}) {
    SimState state = make_state(params, 1, default_skin(params));
    state.x[0] = x;
    state.q[0] = q;
    refresh_derived(state);
    return state;
}

// Slope of the least-squares line through (t[i], y[i]); NaN where all t are equal.
inline double slope(const std::vector<double>& t, const std::vector<double>& y) {
    return analysis::least_squares_line(t, y).slope;
}

// Continues an unwrapped angle sequence by the raw angle `raw` (in (-pi, pi]).
inline double unwrap(double prev_unwrapped, double prev_raw, double raw) {
    double d = raw - prev_raw;
    while (d > kPi) d -= 2 * kPi;
    while (d < -kPi) d += 2 * kPi;
    return prev_unwrapped + d;
}

inline double degrees(double d) { return d * kPi / 180.0; }

}  // namespace silo::validation
