// plate_events: how often the bottom plate's rules matter in a discharge. From a settled state,
// opens the orifice, turns the bottom and steps the discharge, looking at every particle every
// --every steps for the cases where the plate seen from below (walls.hpp) acts differently from
// a plane that only pushes up:
//   under_plate  an end sphere of a particle that has not left is below z = 0 beyond the rim
//                (a plane pushing up would have pushed it up through the plate: overlap r - z > r)
//   left_under   an end of a particle that has left touches the underside (a plane with no
//                contact for particles that have left let it pass)
//   rim_changed  the rim contact counted under one rule and not the other (a core point beyond
//                the rim radius, below the plane, or threaded past the edge)
// Prints JSON: samples and distinct particles of each case, exits, simulated time.
//   plate_events STATE.ckpt --orifice-mm 60 --hz 0.32 --seconds 1 [--every 50] [--backend cpu|cuda]
// A discharge longer than one sitting: --wall-seconds stops it after that much wall time and
// --save PREFIX writes where it stood (PREFIX.ckpt, the state; PREFIX.json, the tallies so far and
// the step the discharge began at); --resume PREFIX goes on from there, to the same --seconds of
// discharge, and prints the tallies of the whole. The state argument is then not read.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <optional>
#include <set>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "engine/core/backend.hpp"
#include "engine/core/state_view.hpp"
#include "engine/io/checkpoint.hpp"
#include "engine/io/json_file.hpp"
#include "engine/physics/walls.hpp"

namespace {

using namespace silo;

bool old_rim_counted(const SiloGeometry& g, const BodyState& a) {
    const double R = g.orifice_radius;
    const double s = closest_segment_param_to_rim(a.x, a.axis, a.half_axis, R);
    const Vec3 p = a.x + s * a.axis;
    const double rho = std::sqrt(p.x * p.x + p.y * p.y);
    return closest_rim_point(p, R).dist2 < a.radius * a.radius && (rho < R * (1.0 - 1e-9) || p.z < 0.0);
}

struct Options {
    std::string state_file, backend_name = "cpu";
    double orifice_mm = 60, hz = 0.32, seconds = 1.0;
    int every = 50;
    double wall_seconds = 0.0;
    std::string save_prefix, resume_prefix;
};

const char* const kCase[3] = {"under_plate", "left_under", "rim_changed"};

// What the discharge saw so far: samples and distinct particles of each case, from start_step on.
struct Tally {
    long long samples[3] = {0, 0, 0};
    std::set<int> particles[3];
    std::int64_t start_step = 0;
};

// The tally of --save to go on from, under the settings it began with; false (said on stderr) if not.
bool read_saved_tally(const Options& o, Tally& tally) {
    const std::optional<nlohmann::json> saved = read_json_file(o.resume_prefix + ".json");
    if (!saved) {
        std::fprintf(stderr, "plate_events: no tallies at %s.json\n", o.resume_prefix.c_str());
        return false;
    }
    const nlohmann::json& t = *saved;
    try {
        // The discharge goes on only under the settings it began with.
        const double given[3] = {o.orifice_mm, o.hz, double(o.every)};
        static const char* kSetting[3] = {"orifice_mm", "hz", "every"};
        static const char* kOption[3] = {"orifice-mm", "hz", "every"};
        for (int k = 0; k < 3; ++k) {
            const double was = t.at(kSetting[k]).get<double>();
            if (was != given[k]) {
                std::fprintf(stderr,
                             "plate_events: --%s %g differs from the saved run's %g; resume with the same settings\n",
                             kOption[k], given[k], was);
                return false;
            }
        }
        tally.start_step = t.at("start_step").get<std::int64_t>();
        for (int k = 0; k < 3; ++k) {
            tally.samples[k] = t.at(kCase[k]).at("samples").get<long long>();
            for (int i : t.at(kCase[k]).at("particle_ids").get<std::vector<int>>()) tally.particles[k].insert(i);
        }
    } catch (const nlohmann::json::exception& e) {
        std::fprintf(stderr, "plate_events: %s.json is not a tally of --save: %s\n", o.resume_prefix.c_str(), e.what());
        return false;
    }
    return true;
}

// Every active particle of the state, looked at for the three cases.
void tally_sample(const SimState& s, Tally& tally) {
    for (int i = 0; i < s.size(); ++i) {
        if (!(s.status[i] & kActive)) continue;
        const RunParams& rp = s.runs[s.run[i]];
        const BodyState a{s.x[i], s.axis[i], s.v[i], s.omega[i], rp.shape.half_axis, rp.shape.radius};
        const bool left = (s.status[i] & kExited) != 0;
        const double R2 = rp.silo.orifice_radius * rp.silo.orifice_radius;
        bool under = false, left_under = false;
        for (int e = 0; e < end_spheres(a); ++e) {
            const Vec3 p = end_centre(a, e);
            if (p.z >= 0.0 || p.x * p.x + p.y * p.y < R2) continue;
            if (!left) under = true;
            if (left && -p.z < a.radius) left_under = true;
        }
        Vec3 h = zero3();
        const bool new_rim = rim_contact(rp.contact, rp.silo, a, h, s.dt).overlap > 0.0;
        const bool rim_changed = rim_needs_search(rp.silo, a) && new_rim != old_rim_counted(rp.silo, a);
        const bool hit[3] = {under, left_under, rim_changed};
        for (int k = 0; k < 3; ++k)
            if (hit[k]) {
                ++tally.samples[k];
                tally.particles[k].insert(i);
            }
    }
}

// Steps the discharge to `steps` (or --wall-seconds), every --every steps a sample; returns the
// steps done since the discharge began.
long long run_discharge(Backend& backend, SimState& s, const Options& o, long long steps, Tally& tally) {
    const auto began = std::chrono::steady_clock::now();
    auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count(); };
    long long done = s.step - tally.start_step;
    for (; done < steps; done += o.every) {
        if (o.wall_seconds > 0.0 && elapsed() > o.wall_seconds) break;
        backend.advance(o.every);
        backend.download(s);
        tally_sample(s, tally);
        // A running tally on stderr: a long run cut short still says what it saw.
        if ((done / o.every) % 100 == 99)
            std::fprintf(stderr, "t %.4f s: under_plate %zu, left_under %zu, rim_changed %zu particles\n",
                         (done + o.every) * s.dt, tally.particles[0].size(), tally.particles[1].size(),
                         tally.particles[2].size());
    }
    return done;
}

// PREFIX.ckpt and PREFIX.json of --save.
void save_tally(const Options& o, const SimState& s, const Tally& tally) {
    nlohmann::json t = {{"start_step", tally.start_step},
                        {"step", s.step},
                        {"orifice_mm", o.orifice_mm},
                        {"hz", o.hz},
                        {"every", o.every}};
    for (int k = 0; k < 3; ++k)
        t[kCase[k]] = {{"samples", tally.samples[k]},
                       {"particle_ids", std::vector<int>(tally.particles[k].begin(), tally.particles[k].end())}};
    write_checkpoint(o.save_prefix + ".ckpt", s, DriverProgress{}, "{}");
    write_json_atomically(o.save_prefix + ".json", t);
}

void print_tally(const Options& o, const SimState& s, const Tally& tally, long long simulated_steps) {
    long long exits = 0;
    for (int i = 0; i < s.size(); ++i) exits += s.exit_step[i] >= 0;
    std::printf(
        "{\"particles\": %d, \"half_axis\": %.6g, \"orifice_mm\": %g, \"hz\": %g, \"simulated_s\": %.4f, "
        "\"every_steps\": %d, \"exits\": %lld, \"under_plate\": {\"samples\": %lld, \"particles\": %zu}, "
        "\"left_under\": {\"samples\": %lld, \"particles\": %zu}, \"rim_changed\": {\"samples\": %lld, \"particles\": "
        "%zu}}\n",
        s.size(), s.runs[0].shape.half_axis, o.orifice_mm, o.hz, simulated_steps * s.dt, o.every, exits,
        tally.samples[0], tally.particles[0].size(), tally.samples[1], tally.particles[1].size(), tally.samples[2],
        tally.particles[2].size());
}

}  // namespace

int main(int argc, char** argv) {
    Options o;
    CLI::App app{"Counts the discharge events where the bottom plate's rules matter"};
    app.add_option("state", o.state_file);
    app.add_option("--orifice-mm", o.orifice_mm);
    app.add_option("--hz", o.hz);
    app.add_option("--seconds", o.seconds);
    app.add_option("--every", o.every)->check(CLI::PositiveNumber);
    app.add_option("--backend", o.backend_name)->check(CLI::IsMember(backend_names()));
    app.add_option("--wall-seconds", o.wall_seconds, "stop after this wall time (0: run to the end)")
        ->check(CLI::NonNegativeNumber);
    app.add_option("--save", o.save_prefix, "write PREFIX.ckpt and PREFIX.json where the run stops");
    app.add_option("--resume", o.resume_prefix, "go on from PREFIX.ckpt and PREFIX.json of --save");
    CLI11_PARSE(app, argc, argv);
    if (o.state_file.empty() == o.resume_prefix.empty()) {
        std::fprintf(stderr, "plate_events: give either a state file or --resume PREFIX\n");
        return 2;
    }

    SimState s = read_checkpoint_state(o.resume_prefix.empty() ? o.state_file : o.resume_prefix + ".ckpt");
    Tally tally;
    tally.start_step = s.step;
    if (!o.resume_prefix.empty() && !read_saved_tally(o, tally)) return 2;
    for (RunParams& rp : s.runs) {
        rp.silo.orifice_radius = 0.5e-3 * o.orifice_mm;
        rp.silo.bottom_omega = 2.0 * kPi * o.hz;
    }
    std::unique_ptr<Backend> backend;
    try {
        backend = make_backend(o.backend_name, 0, 0);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "plate_events: %s\n", e.what());
        return 2;
    }
    backend->upload(s);
    const auto steps = static_cast<long long>(o.seconds / s.dt);
    const long long done = run_discharge(*backend, s, o, steps, tally);
    if (!o.save_prefix.empty()) save_tally(o, s, tally);
    print_tally(o, s, tally, done < steps ? done : steps);
    return 0;
}
