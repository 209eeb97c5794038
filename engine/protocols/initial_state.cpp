#include "engine/protocols/initial_state.hpp"
#include "engine/protocols/particle_order.hpp"

#include <sstream>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "engine/io/checkpoint.hpp"

namespace silo {

namespace {
std::uint64_t splitmix64(std::uint64_t& x) {
    std::uint64_t z = (x += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
}
std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

// Uniformly random rotation (Shoemake 1992).
Quat random_orientation(Rng& rng) {
    const double u1 = rng.uniform(), u2 = rng.uniform(), u3 = rng.uniform();
    const double a = std::sqrt(1.0 - u1), b = std::sqrt(u1);
    return normalized(Quat{a * std::sin(2 * kPi * u2), a * std::cos(2 * kPi * u2),
                           b * std::sin(2 * kPi * u3), b * std::cos(2 * kPi * u3)});
}

void derive_cached(SimState& state) {
    for (int i = 0; i < state.size(); ++i) {
        const RunParams& params = state.runs[state.run[i]];
        state.axis[i] = body_axis(state.q[i]);
        state.omega[i] = angular_velocity(state.axis[i], state.L[i], inertia_of(params));
    }
}
}  // namespace

Rng::Rng(std::uint64_t seed) {
    for (auto& w : s_) w = splitmix64(seed);
}

std::uint64_t Rng::next() {
    const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
}

double Rng::uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }

SimState make_fill_gas(const RunConfig& config) {
    SimState state;
    state.runs = {make_run_params(config)};
    state.dt = config.time.dt;
    state.skin = config.skin_ratio * sphero_diameter(config.particles);
    const int n = config.particles.count;
    state.resize(n);
    const double len = particle_length(config.particles);
    const double spacing = config.fill.lattice_spacing_ratio * len;
    const double jitter = 0.5 * (spacing - len);
    const double R = 0.5 * config.silo.diameter - 0.5 * len - 1e-3 * len;  // bounding sphere inside
    std::vector<Vec3> layer;
    const int m = static_cast<int>(std::floor(R / spacing));
    for (int iy = -m; iy <= m; ++iy)
        for (int ix = -m; ix <= m; ++ix) {
            const double x = ix * spacing, y = iy * spacing;
            if (std::hypot(x, y) + jitter <= R) layer.push_back({x, y, 0.0});
        }
    if (layer.empty())
        throw ConfigError("config: 'silo.diameter' = " + std::to_string(config.silo.diameter) +
                          ": too narrow to hold one particle of length " + std::to_string(len));
    Rng rng(config.seed);
    for (int i = 0; i < n; ++i) {
        const int level = i / static_cast<int>(layer.size());
        const Vec3 site = layer[i % layer.size()];
        const Vec3 j{jitter * (2 * rng.uniform() - 1), jitter * (2 * rng.uniform() - 1),
                     jitter * (2 * rng.uniform() - 1)};
        state.x[i] = site + j + Vec3{0.0, 0.0, 0.5 * spacing + level * spacing};
        state.q[i] = random_orientation(rng);
    }
    derive_cached(state);
    return state;
}

SimState make_discharge_start(const RunConfig& config) {
    SimState state;
    DriverProgress progress;
    std::string fill_config;
    read_checkpoint(config.discharge.initial_state, state, progress, fill_config);
    if (state.runs.size() != 1) throw ConfigError("config: 'discharge.initial_state' holds a batch, not a single fill");
    const RunParams want = make_run_params(config);
    const ShapeProperties& have = state.runs[0].shape;
    auto close = [](double a, double b) { return std::abs(a - b) <= 1e-12 * std::max(std::abs(a), std::abs(b)); };
    if (!close(have.radius, want.shape.radius) || !close(have.half_axis, want.shape.half_axis) ||
        !close(have.mass, want.shape.mass))
        throw ConfigError("config: 'discharge.initial_state' = \"" + config.discharge.initial_state +
                          "\": its particles differ from 'particles' of this config");
    // The packing fills the fill's silo: in a wider one it would collapse, in a narrower one the
    // particles would start inside the wall.
    if (!close(state.runs[0].silo.silo_radius, want.silo.silo_radius)) {
        std::ostringstream m;
        m << "config: 'silo.diameter' = " << config.silo.diameter
          << ": the fill in 'discharge.initial_state' was made in a silo of diameter "
          << 2.0 * state.runs[0].silo.silo_radius << " m; a discharge must use its fill's";
        throw ConfigError(m.str());
    }
    if (state.size() != config.particles.count)
        throw ConfigError("config: 'particles.count' = " + std::to_string(config.particles.count) +
                          ": the fill in 'discharge.initial_state' has " + std::to_string(state.size()));
    state.runs[0] = want;
    state.dt = config.time.dt;
    state.step = 0;
    state.forces_valid = false;  // the walls changed: evaluate forces afresh
    std::fill(state.exit_step.begin(), state.exit_step.end(), -1);
    // Numbered by vertical slabs where the bed is wider than tall: the fill's gas is numbered
    // upwards, and the CPU's contiguous chunks of particles would then cut such a bed across its
    // widest section (engine/protocols/particle_order.hpp).
    renumber_particles(state, slab_order(state));
    return state;
}

PackingReport measure_packing(const SimState& state) {
    const RunParams& params = state.runs[0];
    std::vector<double> tops;
    for (int i = 0; i < state.size(); ++i)
        if (state.status[i] & kActive)
            tops.push_back(state.x[i].z + std::abs(state.axis[i].z) * params.shape.half_axis + params.shape.radius);
    if (tops.empty()) return {0.0, 0.0};
    std::sort(tops.begin(), tops.end());
    // The surface is rough: take the level below which 99 % of the particle tops lie.
    const double height = tops[static_cast<std::size_t>(0.99 * (tops.size() - 1))];
    const double z0 = 0.2 * height, z1 = 0.8 * height;
    const double r = params.silo.silo_radius - 2.0 * (params.shape.radius + params.shape.half_axis);
    double volume = 0.0;
    for (int i = 0; i < state.size(); ++i) {
        if (!(state.status[i] & kActive)) continue;
        const Vec3 x = state.x[i];
        if (x.z >= z0 && x.z < z1 && std::hypot(x.x, x.y) < r) volume += params.shape.volume;
    }
    const double slab = kPi * r * r * (z1 - z0);
    return {height, slab > 0 ? volume / slab : 0.0};
}

}  // namespace silo
