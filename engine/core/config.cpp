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
        const json& v = *it;
        const std::string allowed = "must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
        if (!v.is_number_integer()) fail(field(key), "= " + shown(v) + ": " + allowed);
        if (v.is_number_unsigned()) {
            const auto u = v.get<std::uint64_t>();
            if (u < lo || u > hi) fail(field(key), "= " + shown(v) + ": " + allowed);
            out = static_cast<T>(u);
        } else {
            const auto i = v.get<std::int64_t>();
            if (i < 0 || static_cast<std::uint64_t>(i) < lo || static_cast<std::uint64_t>(i) > hi)
                fail(field(key), "= " + shown(v) + ": " + allowed);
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
    static std::string shown(const json& v) {
        return printable(v.dump(-1, ' ', true, json::error_handler_t::replace), 120);
    }

private:
    static void read(const json& v, const std::string& f, double& out) {
        if (!v.is_number()) fail(f, "= " + shown(v) + ": must be a number");
        out = v.get<double>();
    }
    static void read(const json& v, const std::string& f, std::vector<double>& out) {
        if (!v.is_array() || v.size() > 1000) fail(f, "= " + shown(v) + ": must be an array of at most 1000 numbers");
        out.clear();
        for (const json& x : v) {
            if (!x.is_number()) fail(f, "= " + shown(v) + ": must be an array of numbers");
            out.push_back(x.get<double>());
        }
    }
    static void read(const json& v, const std::string& f, std::string& out) {
        if (!v.is_string()) fail(f, "= " + shown(v) + ": must be a string");
        out = v.get<std::string>();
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
void validate_particles(const ParticleConfig& p) {
    require(p.count > 0, "particles.count", p.count, "must be > 0");
    require(p.density > 0, "particles.density", p.density, "must be > 0");
    if (p.shape == ShapeKind::kSpherocylinder) {
        require(p.aspect_ratio >= 1.0, "particles.aspect_ratio", p.aspect_ratio, "must be >= 1 (L/d)");
        require(p.length > 0, "particles.length", p.length, "must be > 0 (m)");
    } else {
        require(p.diameter > 0, "particles.diameter", p.diameter, "must be > 0 (m)");
    }
}

// The silo against the particle length; its orifice, rotation and initial state for a discharge.
void validate_silo(const RunConfig& c) {
    const double len = particle_length(c.particles);
    require(c.silo.diameter > 0, "silo.diameter", c.silo.diameter, "must be > 0 (m)");
    require(c.silo.diameter > 2.0 * len, "silo.diameter", c.silo.diameter,
            "must exceed twice the particle length " + num(len) + " m");
    // The fill's gas lattice has (D / L)^2 sites a layer.
    require(c.silo.diameter <= kMaxSiloOverLength * len, "silo.diameter", c.silo.diameter,
            "must be at most " + num(kMaxSiloOverLength) + " particle lengths (" + num(kMaxSiloOverLength * len) + " m)");
    if (c.protocol == Protocol::kDischarge) {
        require(c.silo.orifice_diameter > 0, "silo.orifice_diameter", c.silo.orifice_diameter,
                "must be > 0 (m)");
        require(c.silo.orifice_diameter < c.silo.diameter, "silo.orifice_diameter",
                c.silo.orifice_diameter, "must be smaller than silo.diameter = " + num(c.silo.diameter));
        require(c.silo.rotation_hz >= 0, "silo.rotation_hz", c.silo.rotation_hz, "must be >= 0 (Hz)");
        if (c.discharge.initial_state.empty())
            ObjectReader::fail("discharge.initial_state", "is required for protocol 'discharge'");
        if (!std::filesystem::exists(c.discharge.initial_state))
            ObjectReader::fail("discharge.initial_state",
                               "= " + ObjectReader::shown(c.discharge.initial_state) + ": file does not exist");
    }
}

// The contact law's parameters and gravity.
void validate_contact(const RunConfig& c) {
    require(c.contact.restitution > 0 && c.contact.restitution <= 1, "contact.restitution",
            c.contact.restitution, "must be in (0, 1]");
    require(c.contact.friction >= 0, "contact.friction", c.contact.friction, "must be >= 0");
    require(c.contact.stiffness_factor > 0, "contact.stiffness_factor", c.contact.stiffness_factor, "must be > 0");
    require(c.contact.tangential_stiffness_ratio > 0, "contact.tangential_stiffness_ratio",
            c.contact.tangential_stiffness_ratio, "must be > 0");
    require(c.contact.tangential_damping_ratio >= 0, "contact.tangential_damping_ratio",
            c.contact.tangential_damping_ratio, "must be >= 0");
    require(c.gravity >= 0, "gravity", c.gravity, "must be >= 0 (m/s^2)");
}

// The time step against the contact time; the intervals against the time step.
void validate_time(const RunConfig& c) {
    require(c.time.dt > 0, "time.dt", c.time.dt, "must be > 0 (s)");
    const double tc = contact_time(make_run_params(c));
    require(c.time.dt <= tc / 10.0, "time.dt", c.time.dt,
            "must be at most a tenth of the contact time " + num(tc) + " s");
    require(c.time.max_time > 0, "time.max_time", c.time.max_time, "must be > 0 (s)");
    const std::string steps = steps_note(c.time.dt);
    require(c.time.max_time / c.time.dt <= kMaxSteps, "time.max_time", c.time.max_time,
            "must be at most " + num(kMaxSteps * c.time.dt) + " s" + steps);
    require(c.time.sample_interval >= c.time.dt, "time.sample_interval", c.time.sample_interval,
            "must be >= time.dt");
    require(c.time.sample_interval / c.time.dt <= kMaxSteps, "time.sample_interval", c.time.sample_interval,
            "must be at most " + num(kMaxSteps * c.time.dt) + " s" + steps);
    require(c.time.snapshot_interval >= 0, "time.snapshot_interval", c.time.snapshot_interval, "must be >= 0 (s)");
    require(c.time.snapshot_interval / c.time.dt <= kMaxSteps, "time.snapshot_interval", c.time.snapshot_interval,
            "must be at most " + num(kMaxSteps * c.time.dt) + " s" + steps);
    require(c.time.checkpoint_wall_interval > 0 && c.time.checkpoint_wall_interval <= 1e9,
            "time.checkpoint_wall_interval", c.time.checkpoint_wall_interval, "must be in (0, 1e9] (s)");
}

// The neighbour skin, the overlap limit, the fill's and the discharge's stop rules.
void validate_fill_and_discharge(const RunConfig& c) {
    require(c.skin_ratio > 0 && c.skin_ratio <= 2, "neighbor.skin_ratio", c.skin_ratio, "must be in (0, 2]");
    require(c.max_overlap_ratio > 0, "max_overlap_ratio", c.max_overlap_ratio, "must be > 0");
    require(c.fill.settle_energy_ratio > 0, "fill.settle_energy_ratio", c.fill.settle_energy_ratio, "must be > 0");
    require(c.fill.lattice_spacing_ratio >= 1, "fill.lattice_spacing_ratio", c.fill.lattice_spacing_ratio,
            "must be >= 1 (the gas must not overlap)");
    require(c.discharge.stop_remaining_fraction >= 0 && c.discharge.stop_remaining_fraction < 1,
            "discharge.stop_remaining_fraction", c.discharge.stop_remaining_fraction, "must be in [0, 1)");
    require(c.discharge.clog_time > 0, "discharge.clog_time", c.discharge.clog_time, "must be > 0 (s)");
    require(c.discharge.removal_depth_ratio > 0, "discharge.removal_depth_ratio",
            c.discharge.removal_depth_ratio, "must be > 0");
    const PrecisionStop& q = c.discharge.precision;
    if (q.enabled()) {
        require(q.relative_error < 1, "discharge.precision.relative_error", q.relative_error, "must be in (0, 1)");
        require(q.start_mass_fraction >= 0 && q.start_mass_fraction < 1, "discharge.precision.start_mass_fraction",
                q.start_mass_fraction, "must be in [0, 1)");
        require(q.clog_gap_threshold > 0, "discharge.precision.clog_gap_threshold", q.clog_gap_threshold,
                "must be > 0 (s)");
        require(q.check_interval >= c.time.sample_interval && q.check_interval <= 1e3,
                "discharge.precision.check_interval", q.check_interval,
                "must be at least time.sample_interval = " + num(c.time.sample_interval) + " s and at most 1000 s");
    }
}

// The in-run analysis: on a discharge only, its instants on time-series rows.
void validate_analysis(const RunConfig& c) {
    const std::string steps = steps_note(c.time.dt);
    const AnalysisConfig& a = c.analysis;
    require(a.interval >= 0 && a.interval / c.time.dt <= kMaxSteps, "analysis.interval", a.interval,
            "must be >= 0 (s; 0 = off) and at most " + num(kMaxSteps * c.time.dt) + " s" + steps);
    if (a.enabled()) {
        require(c.protocol == Protocol::kDischarge, "analysis.interval", a.interval,
                "the in-run analysis is of discharges: must be 0 for a fill");
        // Analysis instants fall on time-series rows, so that switching the analysis on changes
        // neither the rows nor the steps at which the stop conditions are checked.
        const long long sample_steps = std::max(1LL, std::llround(c.time.sample_interval / c.time.dt));
        const long long analysis_steps = std::llround(a.interval / c.time.dt);
        require(analysis_steps > 0 && analysis_steps % sample_steps == 0, "analysis.interval", a.interval,
                "must be a multiple of time.sample_interval = " + num(c.time.sample_interval) + " s");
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

void validate(const RunConfig& c) {
    validate_particles(c.particles);
    validate_silo(c);
    validate_contact(c);
    validate_time(c);
    validate_fill_and_discharge(c);
    validate_analysis(c);
}

// The particles block: shape, size, density, count.
void read_particles(ObjectReader& top, RunConfig& c) {
    top.object("particles", [&](ObjectReader& r) {
        std::string shape = "spherocylinder";
        r.get("shape", shape);
        if (shape == "sphere")
            c.particles.shape = ShapeKind::kSphere;
        else if (shape == "spherocylinder")
            c.particles.shape = ShapeKind::kSpherocylinder;
        else
            ObjectReader::fail("particles.shape",
                               "= " + ObjectReader::shown(shape) + ": allowed: \"sphere\", \"spherocylinder\"");
        r.get("aspect_ratio", c.particles.aspect_ratio);
        r.get("length", c.particles.length);
        r.get("diameter", c.particles.diameter);
        r.get("density", c.particles.density);
        r.get_integer("count", c.particles.count, 1, kMaxParticles);
    });
}

// The discharge block, its precision stop within.
void read_discharge(ObjectReader& top, RunConfig& c) {
    top.object("discharge", [&](ObjectReader& r) {
        r.get("initial_state", c.discharge.initial_state);
        r.get("stop_remaining_fraction", c.discharge.stop_remaining_fraction);
        r.get("clog_time", c.discharge.clog_time);
        r.get("removal_depth_ratio", c.discharge.removal_depth_ratio);
        r.object("precision", [&](ObjectReader& q) {
            PrecisionStop& p = c.discharge.precision;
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
void read_in_run_analysis(ObjectReader& top, RunConfig& c) {
    top.object("analysis", [&](ObjectReader& r) {
        r.get("interval", c.analysis.interval);
        r.object("orifice", [&](ObjectReader& o) {
            o.get("height", c.analysis.orifice_height);
            o.get_integer("aeff_bins", c.analysis.aeff_bins, 1, 10000);
            o.get("aeff_z_over_d_max", c.analysis.aeff_z_over_d_max);
        });
        r.object("fields", [&](ObjectReader& f) {
            f.get("times", c.analysis.field_times);
            f.get("half_width", c.analysis.field_half_width);
            f.get_integer("nr", c.analysis.field_nr, 1, 1000);
            f.get_integer("nz", c.analysis.field_nz, 1, 1000);
            f.get("bin_width", c.analysis.field_bin_width);
            // Each bin holds its field sums (about 1.3 MB on the default grid) in memory and in
            // the checkpoints.
            f.get_integer("max_bins", c.analysis.field_max_bins, 1, 1000);
            f.get_integer("frames", c.analysis.field_frames, 1, 50);
        });
    });
}

}  // namespace

double sphero_diameter(const ParticleConfig& p) {
    return p.shape == ShapeKind::kSphere ? p.diameter : p.length / p.aspect_ratio;
}

double particle_length(const ParticleConfig& p) {
    return p.shape == ShapeKind::kSphere ? p.diameter : p.length;
}

RunParams make_run_params(const RunConfig& c) {
    const double d = sphero_diameter(c.particles);
    const double a = particle_length(c.particles) - d;
    RunParams rp{};
    rp.shape = spherocylinder_properties(d, a, c.particles.density);
    rp.contact = derive_contact_params(rp.shape.mass, d, c.gravity > 0 ? c.gravity : 9.8,
                                       c.contact.stiffness_factor, c.contact.restitution,
                                       c.contact.tangential_stiffness_ratio,
                                       c.contact.tangential_damping_ratio, c.contact.friction);
    rp.silo.silo_radius = 0.5 * c.silo.diameter;
    const bool open = c.protocol == Protocol::kDischarge;
    rp.silo.orifice_radius = open ? 0.5 * c.silo.orifice_diameter : 0.0;
    rp.silo.bottom_omega = open ? 2.0 * kPi * c.silo.rotation_hz : 0.0;
    rp.gravity = Vec3{0.0, 0.0, -c.gravity};
    rp.removal_depth = c.discharge.removal_depth_ratio * particle_length(c.particles);
    rp.grid_offset = zero3();
    return rp;
}

double contact_time(const RunParams& p) {
    const double meff = 0.5 * p.shape.mass;
    const double w0 = std::sqrt(p.contact.kn / meff);
    const double zeta = p.contact.gamma_n / (2.0 * meff);
    return kPi / std::sqrt(w0 * w0 - zeta * zeta);
}

RunConfig parse_run_config(const json& j, const std::string& base_dir) {
    RunConfig c;
    c.source = j;
    ObjectReader top(j, "");
    std::string protocol = "fill";
    top.get("name", c.name);
    if (auto problem = name_problem(c.name, NameRule::label))
        ObjectReader::fail("name", "= " + ObjectReader::shown(c.name) + ": " + *problem);
    top.get("protocol", protocol);
    if (protocol == "fill") c.protocol = Protocol::kFill;
    else if (protocol == "discharge") c.protocol = Protocol::kDischarge;
    else ObjectReader::fail("protocol", "= " + ObjectReader::shown(protocol) + ": allowed: \"fill\", \"discharge\"");
    top.get_integer("seed", c.seed, 0, kMaxSeed);
    read_particles(top, c);
    top.object("silo", [&](ObjectReader& r) {
        r.get("diameter", c.silo.diameter);
        r.get("orifice_diameter", c.silo.orifice_diameter);
        r.get("rotation_hz", c.silo.rotation_hz);
    });
    top.object("contact", [&](ObjectReader& r) {
        r.get("restitution", c.contact.restitution);
        r.get("friction", c.contact.friction);
        r.get("stiffness_factor", c.contact.stiffness_factor);
        r.get("tangential_stiffness_ratio", c.contact.tangential_stiffness_ratio);
        r.get("tangential_damping_ratio", c.contact.tangential_damping_ratio);
    });
    top.get("gravity", c.gravity);
    top.object("time", [&](ObjectReader& r) {
        r.get("dt", c.time.dt);
        r.get("max_time", c.time.max_time);
        r.get("snapshot_interval", c.time.snapshot_interval);
        r.get("sample_interval", c.time.sample_interval);
        r.get("checkpoint_wall_interval", c.time.checkpoint_wall_interval);
    });
    top.object("neighbor", [&](ObjectReader& r) { r.get("skin_ratio", c.skin_ratio); });
    top.get("max_overlap_ratio", c.max_overlap_ratio);
    top.object("fill", [&](ObjectReader& r) {
        r.get("settle_energy_ratio", c.fill.settle_energy_ratio);
        r.get("lattice_spacing_ratio", c.fill.lattice_spacing_ratio);
    });
    read_discharge(top, c);
    read_in_run_analysis(top, c);
    top.finish();
    if (!c.discharge.initial_state.empty()) {
        std::filesystem::path p(c.discharge.initial_state);
        if (p.is_relative()) c.discharge.initial_state = (std::filesystem::path(base_dir) / p).lexically_normal().string();
    }
    validate(c);
    return c;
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

json to_json(const RunConfig& c) {
    json j;
    j["name"] = c.name;
    j["protocol"] = c.protocol == Protocol::kFill ? "fill" : "discharge";
    j["seed"] = c.seed;
    json p;
    if (c.particles.shape == ShapeKind::kSphere) {
        p["shape"] = "sphere";
        p["diameter"] = c.particles.diameter;
    } else {
        p["shape"] = "spherocylinder";
        p["aspect_ratio"] = c.particles.aspect_ratio;
        p["length"] = c.particles.length;
    }
    p["density"] = c.particles.density;
    p["count"] = c.particles.count;
    j["particles"] = p;
    j["silo"] = {{"diameter", c.silo.diameter},
                 {"orifice_diameter", c.silo.orifice_diameter},
                 {"rotation_hz", c.silo.rotation_hz}};
    j["contact"] = {{"restitution", c.contact.restitution},
                    {"friction", c.contact.friction},
                    {"stiffness_factor", c.contact.stiffness_factor},
                    {"tangential_stiffness_ratio", c.contact.tangential_stiffness_ratio},
                    {"tangential_damping_ratio", c.contact.tangential_damping_ratio}};
    j["gravity"] = c.gravity;
    j["time"] = {{"dt", c.time.dt},
                 {"max_time", c.time.max_time},
                 {"snapshot_interval", c.time.snapshot_interval},
                 {"sample_interval", c.time.sample_interval},
                 {"checkpoint_wall_interval", c.time.checkpoint_wall_interval}};
    j["neighbor"] = {{"skin_ratio", c.skin_ratio}};
    j["max_overlap_ratio"] = c.max_overlap_ratio;
    j["fill"] = {{"settle_energy_ratio", c.fill.settle_energy_ratio},
                 {"lattice_spacing_ratio", c.fill.lattice_spacing_ratio}};
    j["discharge"] = {{"initial_state", c.discharge.initial_state},
                      {"stop_remaining_fraction", c.discharge.stop_remaining_fraction},
                      {"clog_time", c.discharge.clog_time},
                      {"removal_depth_ratio", c.discharge.removal_depth_ratio}};
    // Written only when on: runs that do not use it keep the ids (campaign/campaign_file.cpp)
    // of the runs made before it existed.
    const PrecisionStop& q = c.discharge.precision;
    if (q.enabled())
        j["discharge"]["precision"] = {{"relative_error", q.relative_error},
                                       {"min_exits", q.min_exits},
                                       {"start_mass_fraction", q.start_mass_fraction},
                                       {"blocks", q.blocks},
                                       {"clog_gap_threshold", q.clog_gap_threshold},
                                       {"check_interval", q.check_interval}};
    // Written only when on: the resolved config of a run without it (and so its checkpoints'
    // config text and a campaign's task ids) is what it was before the key existed.
    if (c.analysis.enabled())
        j["analysis"] = {{"interval", c.analysis.interval},
                         {"orifice", {{"height", c.analysis.orifice_height},
                                      {"aeff_bins", c.analysis.aeff_bins},
                                      {"aeff_z_over_d_max", c.analysis.aeff_z_over_d_max}}},
                         {"fields", {{"times", c.analysis.field_times},
                                     {"half_width", c.analysis.field_half_width},
                                     {"nr", c.analysis.field_nr},
                                     {"nz", c.analysis.field_nz}}}};
    // The bins' keys only where they differ from the defaults: configs (and task ids) of runs
    // made before the keys existed read as they did.
    const AnalysisConfig plain;
    if (c.analysis.enabled()) {
        json& f = j["analysis"]["fields"];
        if (c.analysis.field_bin_width != plain.field_bin_width) f["bin_width"] = c.analysis.field_bin_width;
        if (c.analysis.field_max_bins != plain.field_max_bins) f["max_bins"] = c.analysis.field_max_bins;
        if (c.analysis.field_frames != plain.field_frames) f["frames"] = c.analysis.field_frames;
    }
    return j;
}

}  // namespace silo
