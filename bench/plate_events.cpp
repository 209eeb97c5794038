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

bool old_rim_counted(const SiloGeometry& geometry, const BodyState& a) {
    const double R = geometry.orifice_radius;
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
bool read_saved_tally(const Options& options, Tally& tally) {
    const std::optional<nlohmann::json> saved = read_json_file(options.resume_prefix + ".json");
    if (!saved) {
        std::fprintf(stderr, "plate_events: no tallies at %s.json\n", options.resume_prefix.c_str());
        return false;
    }
    const nlohmann::json& t = *saved;
    try {
        // The discharge goes on only under the settings it began with.
        const double given[3] = {options.orifice_mm, options.hz, double(options.every)};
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
        std::fprintf(stderr, "plate_events: %s.json is not a tally of --save: %s\n", options.resume_prefix.c_str(),
                     e.what());
        return false;
    }
    return true;
}

// Every active particle of the state, looked at for the three cases.
void tally_sample(const SimState& state, Tally& tally) {
    for (int i = 0; i < state.size(); ++i) {
        if (!(state.status[i] & kActive)) continue;
        const RunParams& params = state.runs[state.run[i]];
        const BodyState a{state.x[i],     state.axis[i],          state.v[i],
                          state.omega[i], params.shape.half_axis, params.shape.radius};
        const bool left = (state.status[i] & kExited) != 0;
        const double R2 = params.silo.orifice_radius * params.silo.orifice_radius;
        bool under = false, left_under = false;
        for (int e = 0; e < end_spheres(a); ++e) {
            const Vec3 p = end_centre(a, e);
            if (p.z >= 0.0 || p.x * p.x + p.y * p.y < R2) continue;
            if (!left) under = true;
            if (left && -p.z < a.radius) left_under = true;
        }
        Vec3 h = zero3();
        const bool new_rim = rim_contact(params.contact, params.silo, a, h, state.dt).overlap > 0.0;
        const bool rim_changed = rim_needs_search(params.silo, a) && new_rim != old_rim_counted(params.silo, a);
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
long long run_discharge(Backend& backend, SimState& state, const Options& options, long long steps, Tally& tally) {
    const auto began = std::chrono::steady_clock::now();
    auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count(); };
    long long done = state.step - tally.start_step;
    for (; done < steps; done += options.every) {
        if (options.wall_seconds > 0.0 && elapsed() > options.wall_seconds) break;
        backend.advance(options.every);
        backend.download(state);
        tally_sample(state, tally);
        // A running tally on stderr: a long run cut short still says what it saw.
        if ((done / options.every) % 100 == 99)
            std::fprintf(stderr, "t %.4f s: under_plate %zu, left_under %zu, rim_changed %zu particles\n",
                         (done + options.every) * state.dt, tally.particles[0].size(), tally.particles[1].size(),
                         tally.particles[2].size());
    }
    return done;
}

// PREFIX.ckpt and PREFIX.json of --save.
void save_tally(const Options& options, const SimState& state, const Tally& tally) {
    nlohmann::json t = {{"start_step", tally.start_step},
                        {"step", state.step},
                        {"orifice_mm", options.orifice_mm},
                        {"hz", options.hz},
                        {"every", options.every}};
    for (int k = 0; k < 3; ++k)
        t[kCase[k]] = {{"samples", tally.samples[k]},
                       {"particle_ids", std::vector<int>(tally.particles[k].begin(), tally.particles[k].end())}};
    write_checkpoint(options.save_prefix + ".ckpt", state, DriverProgress{}, "{}");
    write_json_atomically(options.save_prefix + ".json", t);
}

void print_tally(const Options& options, const SimState& state, const Tally& tally, long long simulated_steps) {
    long long exits = 0;
    for (int i = 0; i < state.size(); ++i) exits += state.exit_step[i] >= 0;
    std::printf(
        "{\"particles\": %d, \"half_axis\": %.6g, \"orifice_mm\": %g, \"hz\": %g, \"simulated_s\": %.4f, "
        "\"every_steps\": %d, \"exits\": %lld, \"under_plate\": {\"samples\": %lld, \"particles\": %zu}, "
        "\"left_under\": {\"samples\": %lld, \"particles\": %zu}, \"rim_changed\": {\"samples\": %lld, \"particles\": "
        "%zu}}\n",
        state.size(), state.runs[0].shape.half_axis, options.orifice_mm, options.hz, simulated_steps * state.dt,
        options.every, exits, tally.samples[0], tally.particles[0].size(), tally.samples[1], tally.particles[1].size(),
        tally.samples[2], tally.particles[2].size());
}

}  // namespace

int main(int argc, char** argv) {
    Options options;
    CLI::App app{"Counts the discharge events where the bottom plate's rules matter"};
    app.add_option("state", options.state_file);
    app.add_option("--orifice-mm", options.orifice_mm);
    app.add_option("--hz", options.hz);
    app.add_option("--seconds", options.seconds);
    app.add_option("--every", options.every)->check(CLI::PositiveNumber);
    app.add_option("--backend", options.backend_name)->check(CLI::IsMember(backend_names()));
    app.add_option("--wall-seconds", options.wall_seconds, "stop after this wall time (0: run to the end)")
        ->check(CLI::NonNegativeNumber);
    app.add_option("--save", options.save_prefix, "write PREFIX.ckpt and PREFIX.json where the run stops");
    app.add_option("--resume", options.resume_prefix, "go on from PREFIX.ckpt and PREFIX.json of --save");
    CLI11_PARSE(app, argc, argv);
    if (options.state_file.empty() == options.resume_prefix.empty()) {
        std::fprintf(stderr, "plate_events: give either a state file or --resume PREFIX\n");
        return 2;
    }

    SimState state =
        read_checkpoint_state(options.resume_prefix.empty() ? options.state_file : options.resume_prefix + ".ckpt");
    Tally tally;
    tally.start_step = state.step;
    if (!options.resume_prefix.empty() && !read_saved_tally(options, tally)) return 2;
    for (RunParams& rp : state.runs) {
        rp.silo.orifice_radius = 0.5e-3 * options.orifice_mm;
        rp.silo.bottom_omega = 2.0 * kPi * options.hz;
    }
    std::unique_ptr<Backend> backend;
    try {
        backend = make_backend(options.backend_name, 0, 0);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "plate_events: %s\n", e.what());
        return 2;
    }
    backend->upload(state);
    const auto steps = static_cast<long long>(options.seconds / state.dt);
    const long long done = run_discharge(*backend, state, options, steps, tally);
    if (!options.save_prefix.empty()) save_tally(options, state, tally);
    print_tally(options, state, tally, done < steps ? done : steps);
    return 0;
}
