#include "engine/core/config.hpp"

#include <algorithm>
#include <limits>

#include <cmath>
#include <functional>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "engine/core/json_input.hpp"
#include "engine/core/names.hpp"

namespace silo {
namespace {

using nlohmann::json;

// Reads one JSON object strictly: every key must be known, every value of the right type.
class ObjectReader {
public:
    ObjectReader(const json& j, std::string path) : j_(j), path_(std::move(path)) {
        if (!j_.is_object()) fail(path_.empty() ? "config" : path_, "must be a JSON object");
    }

    template <class T>
    void get(const char* key, T& out) {
        known_.insert(key);
        auto it = j_.find(key);
        if (it == j_.end()) return;  // keep the default
        read(*it, field(key), out);
    }

    // An integer in [lo, hi], checked before it is narrowed: 4294967396 must not wrap to 100.
    template <class T>
    void get_integer(const char* key, T& out, std::uint64_t lo, std::uint64_t hi) {
        known_.insert(key);
        auto it = j_.find(key);
        if (it == j_.end()) return;
        const json& value = *it;
        const std::string allowed = "must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
        if (!value.is_number_integer()) fail(field(key), "= " + shown(value) + ": " + allowed);
        if (value.is_number_unsigned()) {
            const auto u = value.get<std::uint64_t>();
            if (u < lo || u > hi) fail(field(key), "= " + shown(value) + ": " + allowed);
            out = static_cast<T>(u);
        } else {
            const auto i = value.get<std::int64_t>();
            if (i < 0 || static_cast<std::uint64_t>(i) < lo || static_cast<std::uint64_t>(i) > hi)
                fail(field(key), "= " + shown(value) + ": " + allowed);
            out = static_cast<T>(i);
        }
    }

    void object(const char* key, const std::function<void(ObjectReader&)>& body) {
        known_.insert(key);
        auto it = j_.find(key);
        if (it == j_.end()) return;
        ObjectReader sub(*it, field(key));
        body(sub);
        sub.finish();
    }

    void finish() const {
        for (auto it = j_.begin(); it != j_.end(); ++it) {
            if (known_.count(it.key())) continue;
            std::string allowed;
            for (const auto& k : known_) allowed += (allowed.empty() ? "" : ", ") + k;
            throw ConfigError("config: unknown key '" + printable(field(it.key().c_str()), 120) +
                              "' (allowed here: " + allowed + ")");
        }
    }

    std::string field(const char* key) const { return path_.empty() ? key : path_ + "." + key; }

    [[noreturn]] static void fail(const std::string& f, const std::string& what) {
        throw ConfigError("config: '" + f + "' " + what);
    }

    // A value as JSON for a message: non-ASCII escaped (no terminal controls), long text cut.
    static std::string shown(const json& value) {
        return printable(value.dump(-1, ' ', true, json::error_handler_t::replace), 120);
    }

private:
    static void read(const json& value, const std::string& f, double& out) {
        if (!value.is_number()) fail(f, "= " + shown(value) + ": must be a number");
        out = value.get<double>();
    }
    static void read(const json& value, const std::string& f, std::vector<double>& out) {
        if (!value.is_array() || value.size() > 1000)
            fail(f, "= " + shown(value) + ": must be an array of at most 1000 numbers");
        out.clear();
        for (const json& x : value) {
            if (!x.is_number()) fail(f, "= " + shown(value) + ": must be an array of numbers");
            out.push_back(x.get<double>());
        }
    }
    static void read(const json& value, const std::string& f, std::string& out) {
        if (!value.is_string()) fail(f, "= " + shown(value) + ": must be a string");
        out = value.get<std::string>();
    }

    const json& j_;
    std::string path_;
    std::set<std::string> known_;
};

std::string num(double v) {
    std::ostringstream s;
    s << v;
    return s.str();
}

void require(bool ok, const std::string& field, double value, const std::string& allowed) {
    if (!ok) ObjectReader::fail(field, "= " + num(value) + ": " + allowed);
}

// What an interval's upper limit means in steps, said after it. Step counts are 64-bit integers
// (llround of interval / dt): the limits keep them far from overflow.
std::string steps_note(double dt) { return " (" + num(kMaxSteps) + " steps of time.dt = " + num(dt) + " s)"; }

// The particles: count, density, and the size of their shape.
void validate_particles(const ParticleConfig& particles) {
    require(particles.count > 0, "particles.count", particles.count, "must be > 0");
    require(particles.density > 0, "particles.density", particles.density, "must be > 0");
    if (particles.shape == ShapeKind::kSpherocylinder) {
        require(particles.aspect_ratio >= 1.0, "particles.aspect_ratio", particles.aspect_ratio, "must be >= 1 (L/d)");
        require(particles.length > 0, "particles.length", particles.length, "must be > 0 (m)");
    } else {
        require(particles.diameter > 0, "particles.diameter", particles.diameter, "must be > 0 (m)");
    }
}

// The silo against the particle length; its orifice, rotation and initial state for a discharge.
void validate_silo(const RunConfig& config) {
    const double len = particle_length(config.particles);
    require(config.silo.diameter > 0, "silo.diameter", config.silo.diameter, "must be > 0 (m)");
    require(config.silo.diameter > 2.0 * len, "silo.diameter", config.silo.diameter,
            "must exceed twice the particle length " + num(len) + " m");
    // The fill's gas lattice has (D / L)^2 sites a layer.
    require(
        config.silo.diameter <= kMaxSiloOverLength * len, "silo.diameter", config.silo.diameter,
        "must be at most " + num(kMaxSiloOverLength) + " particle lengths (" + num(kMaxSiloOverLength * len) + " m)");
    if (config.protocol == Protocol::kDischarge) {
        require(config.silo.orifice_diameter > 0, "silo.orifice_diameter", config.silo.orifice_diameter,
                "must be > 0 (m)");
        require(config.silo.orifice_diameter < config.silo.diameter, "silo.orifice_diameter",
                config.silo.orifice_diameter, "must be smaller than silo.diameter = " + num(config.silo.diameter));
        require(config.silo.rotation_hz >= 0, "silo.rotation_hz", config.silo.rotation_hz, "must be >= 0 (Hz)");
        if (config.discharge.initial_state.empty())
            ObjectReader::fail("discharge.initial_state", "is required for protocol 'discharge'");
        if (!std::filesystem::exists(config.discharge.initial_state))
            ObjectReader::fail("discharge.initial_state",
                               "= " + ObjectReader::shown(config.discharge.initial_state) + ": file does not exist");
    }
}

// The contact law's parameters and gravity.
void validate_contact(const RunConfig& config) {
    require(config.contact.restitution > 0 && config.contact.restitution <= 1, "contact.restitution",
            config.contact.restitution, "must be in (0, 1]");
    require(config.contact.friction >= 0, "contact.friction", config.contact.friction, "must be >= 0");
    require(config.contact.stiffness_factor > 0, "contact.stiffness_factor", config.contact.stiffness_factor,
            "must be > 0");
    require(config.contact.tangential_stiffness_ratio > 0, "contact.tangential_stiffness_ratio",
            config.contact.tangential_stiffness_ratio, "must be > 0");
    require(config.contact.tangential_damping_ratio >= 0, "contact.tangential_damping_ratio",
            config.contact.tangential_damping_ratio, "must be >= 0");
    require(config.gravity >= 0, "gravity", config.gravity, "must be >= 0 (m/s^2)");
}

// The time step against the contact time; the intervals against the time step.
void validate_time(const RunConfig& config) {
    require(config.time.dt > 0, "time.dt", config.time.dt, "must be > 0 (s)");
    const double tc = contact_time(make_run_params(config));
    require(config.time.dt <= tc / 10.0, "time.dt", config.time.dt,
            "must be at most a tenth of the contact time " + num(tc) + " s");
    require(config.time.max_time > 0, "time.max_time", config.time.max_time, "must be > 0 (s)");
    const std::string steps = steps_note(config.time.dt);
    require(config.time.max_time / config.time.dt <= kMaxSteps, "time.max_time", config.time.max_time,
            "must be at most " + num(kMaxSteps * config.time.dt) + " s" + steps);
    require(config.time.sample_interval >= config.time.dt, "time.sample_interval", config.time.sample_interval,
            "must be >= time.dt");
    require(config.time.sample_interval / config.time.dt <= kMaxSteps, "time.sample_interval",
            config.time.sample_interval, "must be at most " + num(kMaxSteps * config.time.dt) + " s" + steps);
    require(config.time.snapshot_interval >= 0, "time.snapshot_interval", config.time.snapshot_interval,
            "must be >= 0 (s)");
    require(config.time.snapshot_interval / config.time.dt <= kMaxSteps, "time.snapshot_interval",
            config.time.snapshot_interval, "must be at most " + num(kMaxSteps * config.time.dt) + " s" + steps);
    require(config.time.checkpoint_wall_interval > 0 && config.time.checkpoint_wall_interval <= 1e9,
            "time.checkpoint_wall_interval", config.time.checkpoint_wall_interval, "must be in (0, 1e9] (s)");
}

// The neighbour skin, the overlap limit, the fill's and the discharge's stop rules.
void validate_fill_and_discharge(const RunConfig& config) {
    require(config.skin_ratio > 0 && config.skin_ratio <= 2, "neighbor.skin_ratio", config.skin_ratio,
            "must be in (0, 2]");
    require(config.max_overlap_ratio > 0, "max_overlap_ratio", config.max_overlap_ratio, "must be > 0");
    require(config.fill.settle_energy_ratio > 0, "fill.settle_energy_ratio", config.fill.settle_energy_ratio,
            "must be > 0");
    require(config.fill.lattice_spacing_ratio >= 1, "fill.lattice_spacing_ratio", config.fill.lattice_spacing_ratio,
            "must be >= 1 (the gas must not overlap)");
    require(config.discharge.stop_remaining_fraction >= 0 && config.discharge.stop_remaining_fraction < 1,
            "discharge.stop_remaining_fraction", config.discharge.stop_remaining_fraction, "must be in [0, 1)");
    require(config.discharge.clog_time > 0, "discharge.clog_time", config.discharge.clog_time, "must be > 0 (s)");
    require(config.discharge.removal_depth_ratio > 0, "discharge.removal_depth_ratio",
            config.discharge.removal_depth_ratio, "must be > 0");
    const PrecisionStop& q = config.discharge.precision;
    if (q.enabled()) {
        require(q.relative_error < 1, "discharge.precision.relative_error", q.relative_error, "must be in (0, 1)");
        require(q.start_mass_fraction >= 0 && q.start_mass_fraction < 1, "discharge.precision.start_mass_fraction",
                q.start_mass_fraction, "must be in [0, 1)");
        require(q.clog_gap_threshold > 0, "discharge.precision.clog_gap_threshold", q.clog_gap_threshold,
                "must be > 0 (s)");
        require(
            q.check_interval >= config.time.sample_interval && q.check_interval <= 1e3,
            "discharge.precision.check_interval", q.check_interval,
            "must be at least time.sample_interval = " + num(config.time.sample_interval) + " s and at most 1000 s");
    }
}

// The in-run analysis: on a discharge only, its instants on time-series rows.
void validate_analysis(const RunConfig& config) {
    const std::string steps = steps_note(config.time.dt);
    const AnalysisConfig& a = config.analysis;
    require(a.interval >= 0 && a.interval / config.time.dt <= kMaxSteps, "analysis.interval", a.interval,
            "must be >= 0 (s; 0 = off) and at most " + num(kMaxSteps * config.time.dt) + " s" + steps);
    if (a.enabled()) {
        require(config.protocol == Protocol::kDischarge, "analysis.interval", a.interval,
                "the in-run analysis is of discharges: must be 0 for a fill");
        // Analysis instants fall on time-series rows, so that switching the analysis on changes
        // neither the rows nor the steps at which the stop conditions are checked.
        const long long sample_steps = std::max(1LL, std::llround(config.time.sample_interval / config.time.dt));
        const long long analysis_steps = std::llround(a.interval / config.time.dt);
        require(analysis_steps > 0 && analysis_steps % sample_steps == 0, "analysis.interval", a.interval,
                "must be a multiple of time.sample_interval = " + num(config.time.sample_interval) + " s");
        require(a.orifice_height > 0 && std::isfinite(a.orifice_height), "analysis.orifice.height",
                a.orifice_height, "must be > 0 (m)");
        require(a.aeff_z_over_d_max > 0 && std::isfinite(a.aeff_z_over_d_max), "analysis.orifice.aeff_z_over_d_max",
                a.aeff_z_over_d_max, "must be > 0");
        require(a.field_half_width > 0 && std::isfinite(a.field_half_width), "analysis.fields.half_width",
                a.field_half_width, "must be > 0 (s)");
        // Each window holds its field sums (about 1.3 MB on the default grid) in memory and checkpoints.
        require(a.field_times.size() <= 50, "analysis.fields.times", static_cast<double>(a.field_times.size()),
                "holds that many instants: at most 50");
        for (const double t : a.field_times)
            require(t >= 0 && std::isfinite(t), "analysis.fields.times", t, "must be >= 0 (s)");
        require(a.field_bin_width >= 0 && std::isfinite(a.field_bin_width), "analysis.fields.bin_width",
                a.field_bin_width, "must be >= 0 (s; 0 = no bins)");
    }
}

void validate(const RunConfig& config) {
    validate_particles(config.particles);
    validate_silo(config);
    validate_contact(config);
    validate_time(config);
    validate_fill_and_discharge(config);
    validate_analysis(config);
}

// The particles block: shape, size, density, count.
void read_particles(ObjectReader& top, RunConfig& config) {
    top.object("particles", [&](ObjectReader& reader) {
        std::string shape = "spherocylinder";
        reader.get("shape", shape);
        if (shape == "sphere")
            config.particles.shape = ShapeKind::kSphere;
        else if (shape == "spherocylinder")
            config.particles.shape = ShapeKind::kSpherocylinder;
        else
            ObjectReader::fail("particles.shape",
                               "= " + ObjectReader::shown(shape) + ": allowed: \"sphere\", \"spherocylinder\"");
        reader.get("aspect_ratio", config.particles.aspect_ratio);
        reader.get("length", config.particles.length);
        reader.get("diameter", config.particles.diameter);
        reader.get("density", config.particles.density);
        reader.get_integer("count", config.particles.count, 1, kMaxParticles);
    });
}

// The discharge block, its precision stop within.
void read_discharge(ObjectReader& top, RunConfig& config) {
    top.object("discharge", [&](ObjectReader& reader) {
        reader.get("initial_state", config.discharge.initial_state);
        reader.get("stop_remaining_fraction", config.discharge.stop_remaining_fraction);
        reader.get("clog_time", config.discharge.clog_time);
        reader.get("removal_depth_ratio", config.discharge.removal_depth_ratio);
        reader.object("precision", [&](ObjectReader& q) {
            PrecisionStop& p = config.discharge.precision;
            q.get("relative_error", p.relative_error);
            q.get_integer("min_exits", p.min_exits, 2, 100000000);
            q.get("start_mass_fraction", p.start_mass_fraction);
            q.get_integer("blocks", p.blocks, 2, 10000);
            q.get("clog_gap_threshold", p.clog_gap_threshold);
            q.get("check_interval", p.check_interval);
            if (!p.enabled())
                ObjectReader::fail("discharge.precision.relative_error",
                                   "= " + num(p.relative_error) +
                                       ": must be in (0, 1) when discharge.precision is given (leave the block out for "
                                       "no precision stop)");
        });
    });
}

// The in-run analysis block: its interval, orifice and field maps.
void read_in_run_analysis(ObjectReader& top, RunConfig& config) {
    top.object("analysis", [&](ObjectReader& reader) {
        reader.get("interval", config.analysis.interval);
        reader.object("orifice", [&](ObjectReader& orifice) {
            orifice.get("height", config.analysis.orifice_height);
            orifice.get_integer("aeff_bins", config.analysis.aeff_bins, 1, 10000);
            orifice.get("aeff_z_over_d_max", config.analysis.aeff_z_over_d_max);
        });
        reader.object("fields", [&](ObjectReader& f) {
            f.get("times", config.analysis.field_times);
            f.get("half_width", config.analysis.field_half_width);
            f.get_integer("nr", config.analysis.field_nr, 1, 1000);
            f.get_integer("nz", config.analysis.field_nz, 1, 1000);
            f.get("bin_width", config.analysis.field_bin_width);
            // Each bin holds its field sums (about 1.3 MB on the default grid) in memory and in
            // the checkpoints.
            f.get_integer("max_bins", config.analysis.field_max_bins, 1, 1000);
            f.get_integer("frames", config.analysis.field_frames, 1, 50);
        });
    });
}

}  // namespace

double sphero_diameter(const ParticleConfig& particles) {
    return particles.shape == ShapeKind::kSphere ? particles.diameter : particles.length / particles.aspect_ratio;
}

double particle_length(const ParticleConfig& particles) {
    return particles.shape == ShapeKind::kSphere ? particles.diameter : particles.length;
}

RunParams make_run_params(const RunConfig& config) {
    const double d = sphero_diameter(config.particles);
    const double a = particle_length(config.particles) - d;
    RunParams params{};
    params.shape = spherocylinder_properties(d, a, config.particles.density);
    params.contact = derive_contact_params(params.shape.mass, d, config.gravity > 0 ? config.gravity : 9.8,
                                           config.contact.stiffness_factor, config.contact.restitution,
                                           config.contact.tangential_stiffness_ratio,
                                           config.contact.tangential_damping_ratio, config.contact.friction);
    params.silo.silo_radius = 0.5 * config.silo.diameter;
    const bool open = config.protocol == Protocol::kDischarge;
    params.silo.orifice_radius = open ? 0.5 * config.silo.orifice_diameter : 0.0;
    params.silo.bottom_omega = open ? 2.0 * kPi * config.silo.rotation_hz : 0.0;
    params.gravity = Vec3{0.0, 0.0, -config.gravity};
    params.removal_depth = config.discharge.removal_depth_ratio * particle_length(config.particles);
    params.grid_offset = zero3();
    return params;
}

double contact_time(const RunParams& params) {
    const double meff = 0.5 * params.shape.mass;
    const double w0 = std::sqrt(params.contact.kn / meff);
    const double zeta = params.contact.gamma_n / (2.0 * meff);
    return kPi / std::sqrt(w0 * w0 - zeta * zeta);
}

RunConfig parse_run_config(const json& j, const std::string& base_dir) {
    RunConfig config;
    config.source = j;
    ObjectReader top(j, "");
    std::string protocol = "fill";
    top.get("name", config.name);
    if (auto problem = name_problem(config.name, NameRule::label))
        ObjectReader::fail("name", "= " + ObjectReader::shown(config.name) + ": " + *problem);
    top.get("protocol", protocol);
    if (protocol == "fill")
        config.protocol = Protocol::kFill;
    else if (protocol == "discharge")
        config.protocol = Protocol::kDischarge;
    else ObjectReader::fail("protocol", "= " + ObjectReader::shown(protocol) + ": allowed: \"fill\", \"discharge\"");
    top.get_integer("seed", config.seed, 0, kMaxSeed);
    read_particles(top, config);
    top.object("silo", [&](ObjectReader& reader) {
        reader.get("diameter", config.silo.diameter);
        reader.get("orifice_diameter", config.silo.orifice_diameter);
        reader.get("rotation_hz", config.silo.rotation_hz);
    });
    top.object("contact", [&](ObjectReader& reader) {
        reader.get("restitution", config.contact.restitution);
        reader.get("friction", config.contact.friction);
        reader.get("stiffness_factor", config.contact.stiffness_factor);
        reader.get("tangential_stiffness_ratio", config.contact.tangential_stiffness_ratio);
        reader.get("tangential_damping_ratio", config.contact.tangential_damping_ratio);
    });
    top.get("gravity", config.gravity);
    top.object("time", [&](ObjectReader& reader) {
        reader.get("dt", config.time.dt);
        reader.get("max_time", config.time.max_time);
        reader.get("snapshot_interval", config.time.snapshot_interval);
        reader.get("sample_interval", config.time.sample_interval);
        reader.get("checkpoint_wall_interval", config.time.checkpoint_wall_interval);
    });
    top.object("neighbor", [&](ObjectReader& reader) { reader.get("skin_ratio", config.skin_ratio); });
    top.get("max_overlap_ratio", config.max_overlap_ratio);
    top.object("fill", [&](ObjectReader& reader) {
        reader.get("settle_energy_ratio", config.fill.settle_energy_ratio);
        reader.get("lattice_spacing_ratio", config.fill.lattice_spacing_ratio);
    });
    read_discharge(top, config);
    read_in_run_analysis(top, config);
    top.finish();
    if (!config.discharge.initial_state.empty()) {
        std::filesystem::path p(config.discharge.initial_state);
        if (p.is_relative())
            config.discharge.initial_state = (std::filesystem::path(base_dir) / p).lexically_normal().string();
    }
    validate(config);
    return config;
}

RunConfig load_run_config(const std::string& path) {
    json j;
    try {
        j = read_json_strictly(path);
    } catch (const JsonInputError& e) {
        throw ConfigError("config: '" + printable(path, 200) + "' is not valid JSON: " + e.what());
    }
    return parse_run_config(j, std::filesystem::path(path).parent_path().string());
}

json to_json(const RunConfig& config) {
    json j;
    j["name"] = config.name;
    j["protocol"] = config.protocol == Protocol::kFill ? "fill" : "discharge";
    j["seed"] = config.seed;
    json p;
    if (config.particles.shape == ShapeKind::kSphere) {
        p["shape"] = "sphere";
        p["diameter"] = config.particles.diameter;
    } else {
        p["shape"] = "spherocylinder";
        p["aspect_ratio"] = config.particles.aspect_ratio;
        p["length"] = config.particles.length;
    }
    p["density"] = config.particles.density;
    p["count"] = config.particles.count;
    j["particles"] = p;
    j["silo"] = {{"diameter", config.silo.diameter},
                 {"orifice_diameter", config.silo.orifice_diameter},
                 {"rotation_hz", config.silo.rotation_hz}};
    j["contact"] = {{"restitution", config.contact.restitution},
                    {"friction", config.contact.friction},
                    {"stiffness_factor", config.contact.stiffness_factor},
                    {"tangential_stiffness_ratio", config.contact.tangential_stiffness_ratio},
                    {"tangential_damping_ratio", config.contact.tangential_damping_ratio}};
    j["gravity"] = config.gravity;
    j["time"] = {{"dt", config.time.dt},
                 {"max_time", config.time.max_time},
                 {"snapshot_interval", config.time.snapshot_interval},
                 {"sample_interval", config.time.sample_interval},
                 {"checkpoint_wall_interval", config.time.checkpoint_wall_interval}};
    j["neighbor"] = {{"skin_ratio", config.skin_ratio}};
    j["max_overlap_ratio"] = config.max_overlap_ratio;
    j["fill"] = {{"settle_energy_ratio", config.fill.settle_energy_ratio},
                 {"lattice_spacing_ratio", config.fill.lattice_spacing_ratio}};
    j["discharge"] = {{"initial_state", config.discharge.initial_state},
                      {"stop_remaining_fraction", config.discharge.stop_remaining_fraction},
                      {"clog_time", config.discharge.clog_time},
                      {"removal_depth_ratio", config.discharge.removal_depth_ratio}};
    // Written only when on: runs that do not use it keep the ids (campaign/campaign_file.cpp)
    // of the runs made before it existed.
    const PrecisionStop& q = config.discharge.precision;
    if (q.enabled())
        j["discharge"]["precision"] = {{"relative_error", q.relative_error},
                                       {"min_exits", q.min_exits},
                                       {"start_mass_fraction", q.start_mass_fraction},
                                       {"blocks", q.blocks},
                                       {"clog_gap_threshold", q.clog_gap_threshold},
                                       {"check_interval", q.check_interval}};
    // Written only when on: the resolved config of a run without it (and so its checkpoints'
    // config text and a campaign's task ids) is what it was before the key existed.
    if (config.analysis.enabled())
        j["analysis"] = {{"interval", config.analysis.interval},
                         {"orifice",
                          {{"height", config.analysis.orifice_height},
                           {"aeff_bins", config.analysis.aeff_bins},
                           {"aeff_z_over_d_max", config.analysis.aeff_z_over_d_max}}},
                         {"fields",
                          {{"times", config.analysis.field_times},
                           {"half_width", config.analysis.field_half_width},
                           {"nr", config.analysis.field_nr},
                           {"nz", config.analysis.field_nz}}}};
    // The bins' keys only where they differ from the defaults: configs (and task ids) of runs
    // made before the keys existed read as they did.
    const AnalysisConfig plain;
    if (config.analysis.enabled()) {
        json& f = j["analysis"]["fields"];
        if (config.analysis.field_bin_width != plain.field_bin_width) f["bin_width"] = config.analysis.field_bin_width;
        if (config.analysis.field_max_bins != plain.field_max_bins) f["max_bins"] = config.analysis.field_max_bins;
        if (config.analysis.field_frames != plain.field_frames) f["frames"] = config.analysis.field_frames;
    }
    return j;
}

}  // namespace silo
