#include "validation/incline.hpp"

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "validation/setup.hpp"

namespace silo::validation {
namespace {

// Walls out of the way, closed static bottom, gravity g (sin t, 0, -cos t): downhill is +x.
RunParams incline_params(ShapeKind shape, double theta) {
    RunParams params = paper_params(shape);
    params.silo.silo_radius = 100.0;
    params.silo.orifice_radius = 0.0;
    params.silo.bottom_omega = 0.0;
    params.gravity = {kG * std::sin(theta), 0.0, -kG * std::cos(theta)};
    return params;
}

struct Sample {
    double t;
    Vec3 x, v, omega, axis;
};

// Runs one particle and samples it at the given times (s).
std::vector<Sample> run(Backend& backend, SimState state, const std::vector<double>& times) {
    backend.upload(state);
    std::vector<Sample> out;
    std::int64_t done = 0;
    for (double t : times) {
        const std::int64_t target = std::llround(t / state.dt);
        backend.advance(target - done);
        done = target;
        backend.download(state);
        out.push_back({t, state.x[0], state.v[0], state.omega[0], state.axis[0]});
    }
    return out;
}

// A flat rod with its axis along x (downhill), resting on both end spheres at the equilibrium
// overlap of the normal springs. `params` is what the engine runs; the placement is nominal.
SimState flat_rod(const RunParams& params, const RunParams& nominal, double theta) {
    SimState state = make_state(params, 1, default_skin(nominal));
    const double overlap = nominal.shape.mass * kG * std::cos(theta) / (2 * nominal.contact.kn);
    state.x[0] = {0.0, 0.0, nominal.shape.radius - overlap};
    state.q[0] = axis_angle({0, 1, 0}, 0.5 * kPi);
    refresh_derived(state);
    return state;
}

SimState resting_sphere(const RunParams& params, const RunParams& nominal, double theta) {
    SimState state = make_state(params, 1, default_skin(nominal));
    const double overlap = nominal.shape.mass * kG * std::cos(theta) / nominal.contact.kn;
    state.x[0] = {0.0, 0.0, nominal.shape.radius - overlap};
    refresh_derived(state);
    return state;
}

std::string at(const char* what, double theta_degrees) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%s at %.1f deg", what, theta_degrees);
    return buf;
}

}  // namespace

// Tilting gravity suddenly is a step load on the tangential springs: the underdamped response
// (zeta = gamma_t / sqrt(2 k_t m) = 0.063 for the rod's two end springs) overshoots to
// 1 + exp(-pi zeta / sqrt(1 - zeta^2)) = 1.82 times the static friction, so a suddenly tilted
// rod stays stuck only for tan(theta) < mu / 1.82 (15.4 degrees); closer to the friction angle
// the springs start preloaded. Even so the end loads are unequal (the friction at the floor
// pitches the rod: F_n2 - F_n1 = 2 r m g sin / a), so near the friction angle the lighter end
// microslips until the heavier one carries the rest (at 26.3 degrees within 2 % of its own cap);
// the displacement is then a few elastic stretches. "Sticks" means: comes to rest, no creep, and
// moves orders of magnitude less than sliding would (1e-4 m in 40 ms at 27 degrees).
Rows rod_sticks(Backend& backend, double theta_degrees, const Tamper& tamper) {
    const bool preload = theta_degrees > 15.0;
    const double theta = degrees(theta_degrees);
    const RunParams nominal = incline_params(ShapeKind::kSpherocylinder, theta);
    // Two tangential springs in parallel carry m g sin(theta).
    const double elastic = nominal.shape.mass * kG * std::sin(theta) / (2 * nominal.contact.kt);
    SimState state = flat_rod(tampered(nominal, tamper), nominal, theta);
    if (preload) {
        // F_t = -k_t delta_t = -(m g sin / 2) e_x on each end: delta_t = +elastic e_x.
        state.wall_history[kBottomEnd0] = {elastic, 0.0, 0.0};
        state.wall_history[kBottomEnd1] = {elastic, 0.0, 0.0};
    }
    const auto smp = run(backend, state, {0.02, 0.04});
    const std::string what = at(preload ? "rod sticks (springs preloaded)" : "rod sticks (sudden tilt)", theta_degrees);
    return {
        below(what + ": displacement / elastic stretch", 1.0, std::fabs(smp[1].x.x) / elastic, 10.0),
        below(what + ": creep over 20 ms / stretch", 0.0, std::fabs(smp[1].x.x - smp[0].x.x) / elastic, 1e-3),
        below(what + ": |v| at 40 ms (m/s)", 0.0, norm(smp[1].v), 1e-6),
        below(what + ": |axis_z| at 40 ms", 0.0, std::fabs(smp[1].axis.z), 1e-6),
    };
}

Rows rod_slides(Backend& backend, double theta_degrees, const Tamper& tamper) {
    const double theta = degrees(theta_degrees);
    const RunParams nominal = incline_params(ShapeKind::kSpherocylinder, theta);
    const auto smp = run(backend, flat_rod(tampered(nominal, tamper), nominal, theta), {0.01, 0.04});
    const double a = (smp[1].v.x - smp[0].v.x) / (smp[1].t - smp[0].t);
    const double expect = kG * (std::sin(theta) - kMu * std::cos(theta));
    const std::string what = at("rod slides", theta_degrees);
    // Still flat on both ends, no sideways motion, no spin about the vertical.
    return {
        relative(what + ": a = g (sin - mu cos) (m/s^2)", expect, a, 0.02),
        below(what + ": |axis_z| at 40 ms", 0.0, std::fabs(smp[1].axis.z), 1e-5),
        below(what + ": |v_y| at 40 ms (m/s)", 0.0, std::fabs(smp[1].v.y), 1e-9),
        below(what + ": |omega_z| at 40 ms (rad/s)", 0.0, std::fabs(smp[1].omega.z), 1e-9),
    };
}

Rows sphere_rolls(Backend& backend, double theta_degrees, const Tamper& tamper) {
    const double theta = degrees(theta_degrees);
    const RunParams nominal = incline_params(ShapeKind::kSphere, theta);
    const auto smp = run(backend, resting_sphere(tampered(nominal, tamper), nominal, theta), {0.01, 0.04});
    const double a = (smp[1].v.x - smp[0].v.x) / (smp[1].t - smp[0].t);
    const double expect = 5.0 / 7.0 * kG * std::sin(theta);
    // Rolling: the contact point (at -r e_z from the centre) is at rest: v_x = omega_y r.
    const double slip = smp[1].v.x - smp[1].omega.y * nominal.shape.radius;
    const std::string what = at("sphere rolls", theta_degrees);
    return {
        relative(what + ": a = 5/7 g sin (m/s^2)", expect, a, 0.02),
        below(what + ": slip velocity / v", 0.0, std::fabs(slip) / smp[1].v.x, 1e-3),
    };
}

Rows sphere_slips(Backend& backend, double theta_degrees, const Tamper& tamper) {
    const double theta = degrees(theta_degrees);
    const RunParams nominal = incline_params(ShapeKind::kSphere, theta);
    const auto smp = run(backend, resting_sphere(tampered(nominal, tamper), nominal, theta), {0.01, 0.04});
    const double dt = smp[1].t - smp[0].t;
    const double a = (smp[1].v.x - smp[0].v.x) / dt;
    const double alpha = (smp[1].omega.y - smp[0].omega.y) / dt;
    const double r = nominal.shape.radius;
    const std::string what = at("sphere slips", theta_degrees);
    return {
        relative(what + ": a = g (sin - mu cos) (m/s^2)", kG * (std::sin(theta) - kMu * std::cos(theta)), a, 0.02),
        relative(what + ": alpha = 5 mu g cos / 2r (1/s^2)", 5.0 * kMu * kG * std::cos(theta) / (2.0 * r), alpha, 0.02),
    };
}

}  // namespace silo::validation
