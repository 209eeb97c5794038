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
#include <cmath>
#include <cstdio>
#include <set>
#include <string>

#include <CLI/CLI.hpp>

#include "engine/core/backend.hpp"
#include "engine/core/state_view.hpp"
#include "engine/io/checkpoint.hpp"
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

}  // namespace

int main(int argc, char** argv) {
    std::string state_file, backend_name = "cpu";
    double orifice_mm = 60, hz = 0.32, seconds = 1.0;
    int every = 50;
    CLI::App app{"Counts the discharge events where the bottom plate's rules matter"};
    app.add_option("state", state_file)->required();
    app.add_option("--orifice-mm", orifice_mm);
    app.add_option("--hz", hz);
    app.add_option("--seconds", seconds);
    app.add_option("--every", every)->check(CLI::PositiveNumber);
    app.add_option("--backend", backend_name)->check(CLI::IsMember({"cpu", "cuda"}));
    CLI11_PARSE(app, argc, argv);

    SimState s = read_checkpoint_state(state_file);
    for (RunParams& rp : s.runs) {
        rp.silo.orifice_radius = 0.5e-3 * orifice_mm;
        rp.silo.bottom_omega = 2.0 * kPi * hz;
    }
    std::string why;
    auto backend = backend_name == "cpu" ? make_cpu_backend(0) : make_cuda_backend(0, why);
    if (!backend) {
        std::fprintf(stderr, "no %s backend: %s\n", backend_name.c_str(), why.c_str());
        return 2;
    }
    backend->upload(s);
    const auto steps = static_cast<long long>(seconds / s.dt);
    long long samples[3] = {0, 0, 0};
    std::set<int> particles[3];
    for (long long done = 0; done < steps; done += every) {
        backend->advance(every);
        backend->download(s);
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
                    ++samples[k];
                    particles[k].insert(i);
                }
        }
        // A running tally on stderr: a long run cut short still says what it saw.
        if ((done / every) % 100 == 99)
            std::fprintf(stderr, "t %.4f s: under_plate %zu, left_under %zu, rim_changed %zu particles\n",
                         (done + every) * s.dt, particles[0].size(), particles[1].size(), particles[2].size());
    }
    long long exits = 0;
    for (int i = 0; i < s.size(); ++i) exits += s.exit_step[i] >= 0;
    std::printf("{\"particles\": %d, \"half_axis\": %.6g, \"orifice_mm\": %g, \"hz\": %g, \"simulated_s\": %.4f, "
                "\"every_steps\": %d, \"exits\": %lld, \"under_plate\": {\"samples\": %lld, \"particles\": %zu}, "
                "\"left_under\": {\"samples\": %lld, \"particles\": %zu}, \"rim_changed\": {\"samples\": %lld, \"particles\": %zu}}\n",
                s.size(), s.runs[0].shape.half_axis, orifice_mm, hz, steps * s.dt, every, exits, samples[0], particles[0].size(),
                samples[1], particles[1].size(), samples[2], particles[2].size());
    return 0;
}
