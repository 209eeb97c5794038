// Run configuration: the JSON file of `silo simulate`, resolved against the paper's defaults
// (PHYSICS.md) and validated. Every error names the field, the value and what is allowed.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/core/run_params.hpp"

namespace silo {

class ConfigError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// Explicit ranges of the numbers that size or count something (docs/security.md).
inline constexpr std::uint64_t kMaxParticles = 1'000'000'000;
// Seeds are stored as signed 64-bit integers (the campaign database): at most 2^63 - 1.
inline constexpr std::uint64_t kMaxSeed = 9'223'372'036'854'775'807ull;
inline constexpr double kMaxSteps = 1e12;          // max_time, sample and snapshot intervals / dt
inline constexpr double kMaxSiloOverLength = 1000;  // silo.diameter / particle length

enum class Protocol { kFill, kDischarge };
enum class ShapeKind { kSphere, kSpherocylinder };

struct ParticleConfig {
    ShapeKind shape = ShapeKind::kSpherocylinder;
    double aspect_ratio = 3.3;  // L / d (spherocylinders)
    double length = 0.020;      // L, end to end (spherocylinders)
    double diameter = 0.0099;   // d (spheres); derived as L / (L/d) for spherocylinders
    double density = 620.0;
    int count = 10000;
};

struct SiloConfig {
    double diameter = 0.19;           // D_c
    double orifice_diameter = 0.06;   // D (discharge only; the fill is closed)
    double rotation_hz = 0.0;         // f (discharge only)
};

struct ContactConfig {
    double restitution = 0.9;
    double friction = 0.5;
    double stiffness_factor = 2e5;              // k_n = factor * m g / d
    double tangential_stiffness_ratio = 2.0 / 7.0;  // k_t / k_n
    double tangential_damping_ratio = 1.0;      // gamma_t / gamma_n
};

struct TimeConfig {
    double dt = 1e-6;
    double max_time = 30.0;            // simulated seconds
    double snapshot_interval = 0.05;   // s; 0 = only the final state
    double sample_interval = 1e-3;     // s between time-series rows and stop checks
    double checkpoint_wall_interval = 600.0;  // wall-clock seconds between checkpoints
};

struct FillConfig {
    // Settled when the mean kinetic energy per particle (translation + rotation) drops below
    // settle_energy_ratio * m g d after having risen above it (the gas starts at rest).
    double settle_energy_ratio = 1e-4;
    double lattice_spacing_ratio = 1.05;  // gas lattice spacing / L (bounding sphere)
};

// An optional stop on precision: the discharge ends once Q over its stationary window (opened
// when start_mass_fraction of the grains have left, closed at the present) has a relative block
// error of at most relative_error with at least min_exits exits in the window, or at
// stop_remaining_fraction, whichever comes first. The window, blocks and clog rule are those of
// the flow-rate analysis (analysis/flow_rate.hpp), so the Q that ends the run is the Q measured.
// It is checked every check_interval of simulated time, at steps that do not depend on where a
// run was resumed. Off (relative_error = 0) by default: the paper's protocol runs to a fraction.
struct PrecisionStop {
    double relative_error = 0.0;  // 0: off
    std::int64_t min_exits = 1000;
    double start_mass_fraction = 0.1;
    int blocks = 20;
    double clog_gap_threshold = 1.0;  // s
    double check_interval = 0.1;      // s
    bool enabled() const { return relative_error > 0; }
};

struct DischargeConfig {
    std::string initial_state;          // final_state.ckpt of a fill run
    double stop_remaining_fraction = 0.0;  // stop when this fraction of particles is left
    double clog_time = 5.0;             // no exit for this long: permanent clog
    double removal_depth_ratio = 1.0;   // remove exited particles below z = -ratio * L
    PrecisionStop precision;
};

// Analyses computed while a discharge runs, from its state every `interval` seconds
// (analysis/in_run_analysis.hpp), written to analysis.h5; off (interval 0) unless asked for, and
// then absent from the resolved config, so that configs without it read as they always did.
struct AnalysisConfig {
    double interval = 0.0;          // s between analysis instants (the paper's 0.05); 0 = off
    double orifice_height = 0.01;   // m, the cylinder of the orifice averages
    int aeff_bins = 20;             // a_eff(z/D) bins over [0, aeff_z_over_d_max)
    double aeff_z_over_d_max = 5.0;
    std::vector<double> field_times;  // s: (r, z) fields averaged over [t - h, t + h) around each
    double field_half_width = 0.5;    // h (s)
    int field_nr = 40, field_nz = 120;  // grid nodes over the silo radius and the column height
    // Every instant's fields summed in bins of this width (s; 0 = none), at most field_max_bins
    // of them, for the stationary window's map after the run; without field_times, field_frames
    // frames evenly spread over the run come from them. Off by default: each bin is about 1.3 MB
    // of sums on the default grid, carried by every checkpoint of the run.
    double field_bin_width = 0.0;
    int field_max_bins = 240;
    int field_frames = 3;
    bool enabled() const { return interval > 0; }
};

struct RunConfig {
    std::string name = "run";
    Protocol protocol = Protocol::kFill;
    std::uint64_t seed = 1;
    ParticleConfig particles;
    SiloConfig silo;
    ContactConfig contact;
    double gravity = 9.8;
    TimeConfig time;
    double skin_ratio = 0.15;  // Verlet skin / d
    double max_overlap_ratio = 0.2;  // overlap / d beyond which the run is failed as blown up
    FillConfig fill;
    DischargeConfig discharge;
    AnalysisConfig analysis;

    nlohmann::json source;  // the file as given
};

// Parses and validates; `base_dir` resolves relative paths (discharge.initial_state).
RunConfig parse_run_config(const nlohmann::json& claim, const std::string& base_dir = ".");
RunConfig load_run_config(const std::string& path);
nlohmann::json to_json(const RunConfig& config);  // fully resolved, every default written out

// Derived physical parameters of the run (shape, contact coefficients, walls).
RunParams make_run_params(const RunConfig& config);
double sphero_diameter(const ParticleConfig& particles);
double particle_length(const ParticleConfig& particles);  // L, end to end
double contact_time(const RunParams& params);             // of two equal particles, reduced mass m / 2

}  // namespace silo
