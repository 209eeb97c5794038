#include "validation/collisions.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "validation/setup.hpp"

namespace silo::validation {

CollisionTheory linear_theory(const ContactParams& params, double meff) {
    const double zeta = params.gamma_n / (2 * meff);
    const double wd = std::sqrt(params.kn / meff - zeta * zeta);
    return {std::exp(-zeta * kPi / wd), kPi / wd};
}

// delta(t) = v0/wd e^{-zeta t} sin(wd t) until k delta + gamma delta' = 0, i.e.
// tan(wd t1) = -2 zeta wd / (w0^2 - 2 zeta^2); then the velocity of t1 until the overlap closes.
CollisionTheory clamped_theory(const ContactParams& params, double meff) {
    const double zeta = params.gamma_n / (2 * meff);
    const double w02 = params.kn / meff;
    const double wd = std::sqrt(w02 - zeta * zeta);
    const double t1 = (kPi - std::atan(2 * zeta * wd / (w02 - 2 * zeta * zeta))) / wd;
    // Per unit approach speed v0 = 1.
    const double delta1 = std::exp(-zeta * t1) * std::sin(wd * t1) / wd;
    const double rate1 = std::exp(-zeta * t1) * (std::cos(wd * t1) - zeta / wd * std::sin(wd * t1));
    return {-rate1, t1 + delta1 / -rate1};
}

namespace {

struct PairMeasure {
    double restitution = 0;
    double contact_time = 0;      // from the overlap, interpolated to its zero crossings (NaN: none)
    int contact_steps = 0;        // steps with Diagnostics.pair_contacts > 0
    double momentum_error = 0;    // largest |P(t) - P(0)| / (m (|v0| + |v1|)) over the run
    double max_angular_speed = 0; // rad/s, largest |omega| of either particle
    double max_lateral_speed = 0; // m/s, velocity components off the line of approach
};

// Two particles on the x axis, 0 left, 1 right, approaching along x. `reach` is the centre
// distance at first touch (2 r for spheres and side-on rods, a + 2 r end-on), so the overlap is
// reach - (x1 - x0).
PairMeasure collide(Backend& backend, const RunParams& params, Quat q, double reach, double v0, double v1) {
    const double gap = 0.4e-3;  // initial surface gap (m)
    SimState state = make_state(params, 2, default_skin(params));
    const double z = 1.0;  // far above the bottom
    state.x[0] = {-0.5 * (reach + gap), 0.0, z};
    state.x[1] = {0.5 * (reach + gap), 0.0, z};
    state.q[0] = state.q[1] = q;
    state.v[0] = {v0, 0.0, 0.0};
    state.v[1] = {v1, 0.0, 0.0};
    refresh_derived(state);
    backend.upload(state);

    const double m = params.shape.mass;
    const double p_scale = m * (std::fabs(v0) + std::fabs(v1));
    const double p0 = m * (v0 + v1);
    const double dt = state.dt;
    PairMeasure out;
    double prev_overlap = reach - (state.x[1].x - state.x[0].x);
    double t_in = -1, t_out = -1;
    // Long enough for the slowest approach (0.4 mm at 0.1 m/s) and the contact.
    const std::int64_t max_steps = 20000;
    for (std::int64_t k = 1; k <= max_steps; ++k) {
        backend.advance(1);
        const Diagnostics diagnostics = backend.diagnostics();
        backend.download(state);
        if (diagnostics.pair_contacts > 0) ++out.contact_steps;
        const double overlap = reach - (state.x[1].x - state.x[0].x);
        if (prev_overlap <= 0 && overlap > 0 && t_in < 0)
            t_in = dt * ((k - 1) + prev_overlap / (prev_overlap - overlap));
        if (prev_overlap > 0 && overlap <= 0 && t_out < 0)
            t_out = dt * ((k - 1) + prev_overlap / (prev_overlap - overlap));
        prev_overlap = overlap;
        const double p = m * (state.v[0].x + state.v[1].x);
        out.momentum_error = std::max(out.momentum_error, std::fabs(p - p0) / p_scale);
        for (int i = 0; i < 2; ++i) {
            out.max_angular_speed = std::max(out.max_angular_speed, norm(state.omega[i]));
            out.max_lateral_speed = std::max(out.max_lateral_speed, std::hypot(state.v[i].y, state.v[i].z));
        }
        if (t_out > 0 && overlap < -0.2e-3) break;  // separated by a margin
    }
    out.contact_time = t_in > 0 && t_out > 0 ? t_out - t_in : std::nan("");
    out.restitution = (state.v[1].x - state.v[0].x) / (v0 - v1);
    return out;
}

}  // namespace

Rows pair_collision(Backend& backend, PairGeometry geometry, const Tamper& tamper) {
    const bool spheres = geometry == PairGeometry::kSpheresHeadOn;
    const RunParams nominal = free_space_params(spheres ? ShapeKind::kSphere : ShapeKind::kSpherocylinder);
    const RunParams params = tampered(nominal, tamper);
    std::string what;
    Quat q{1, 0, 0, 0};
    double reach = 2 * nominal.shape.radius, v0 = 0, v1 = 0;
    switch (geometry) {
        case PairGeometry::kSpheresHeadOn:
            what = "sphere-sphere head-on";
            // Unequal speeds, so that total momentum is not trivially zero.
            v0 = 0.7, v1 = -0.3;
            break;
        case PairGeometry::kRodsSideOn:
            what = "rod-rod side-on";
            q = axis_angle({1, 0, 0}, -0.5 * kPi);  // body z to +y
            v0 = 0.6, v1 = -0.4;
            break;
        case PairGeometry::kRodsEndOn:
            what = "rod-rod end-on";
            q = axis_angle({0, 1, 0}, 0.5 * kPi);  // body z to +x
            reach = 2 * nominal.shape.half_axis + 2 * nominal.shape.radius;
            v0 = 0.55, v1 = -0.45;
            break;
    }
    const PairMeasure m = collide(backend, params, q, reach, v0, v1);
    const double meff = 0.5 * nominal.shape.mass;
    const CollisionTheory lin = linear_theory(nominal.contact, meff);
    const CollisionTheory cl = clamped_theory(nominal.contact, meff);
    const double dt = 1e-6;
    return {
        absolute(what + ": e of the derived gamma_n", 0.9, lin.restitution, 1e-12),
        relative(what + ": e (linear theory)", lin.restitution, m.restitution, 0.01),
        relative(what + ": e (clamped theory)", cl.restitution, m.restitution, 2e-3),
        relative(what + ": contact time (s, linear)", lin.contact_time, m.contact_time, 0.02),
        relative(what + ": contact time (s, clamped)", cl.contact_time, m.contact_time, 5e-3),
        absolute(what + ": steps in contact x dt (s)", m.contact_time, m.contact_steps * dt, 1.01 * dt),
        at_most(what + ": momentum error / |p|", 0.0, m.momentum_error, 1e-12),
        below(what + ": largest |omega| (rad/s)", 0.0, m.max_angular_speed, 1e-6),
        below(what + ": largest sideways v (m/s)", 0.0, m.max_lateral_speed, 1e-12),
    };
}

Rows restitution_independent_of_speed(Backend& backend, const Tamper& tamper) {
    const RunParams nominal = free_space_params(ShapeKind::kSphere);
    const RunParams params = tampered(nominal, tamper);
    const CollisionTheory cl = clamped_theory(nominal.contact, 0.5 * nominal.shape.mass);
    Rows rows;
    for (double v : {0.05, 2.0}) {
        const PairMeasure m = collide(backend, params, Quat{1, 0, 0, 0}, 2 * nominal.shape.radius, v, -v);
        char what[64];
        std::snprintf(what, sizeof what, "sphere-sphere at %.1f m/s", 2 * v);
        rows.push_back(relative(std::string(what) + ": e (clamped theory)", cl.restitution, m.restitution, 2e-3));
        rows.push_back(relative(std::string(what) + ": contact time (s, clamped)", cl.contact_time, m.contact_time, 5e-3));
    }
    return rows;
}

Rows wall_bounce(Backend& backend, WallKind wall, const Tamper& tamper) {
    RunParams nominal = paper_params(ShapeKind::kSphere);
    nominal.gravity = {0.0, 0.0, 0.0};
    nominal.silo.silo_radius = 0.095;
    nominal.silo.orifice_radius = 0.0;
    nominal.silo.bottom_omega = 0.0;
    const RunParams params = tampered(nominal, tamper);
    const double r = nominal.shape.radius, m = nominal.shape.mass;
    const double gap = 2e-4, v0 = 0.5;
    Vec3 out, x0;  // unit vector into the wall, start position
    std::string what;
    if (wall == WallKind::kSide) {
        const double phi = -2.3;
        out = {std::cos(phi), std::sin(phi), 0.0};
        const double rho0 = nominal.silo.silo_radius - r - gap;
        x0 = {rho0 * out.x, rho0 * out.y, 0.5};
        what = "sphere-side wall";
    } else {
        out = {0.0, 0.0, -1.0};
        x0 = {0.01, -0.02, r + gap};
        what = "sphere-bottom (from above)";
    }
    SimState state = make_state(params, 1, default_skin(params));
    state.x[0] = x0;
    state.v[0] = v0 * out;
    refresh_derived(state);
    backend.upload(state);
    int steps_in_contact = 0;
    for (int k = 0; k < 5000; ++k) {
        backend.advance(1);
        if (backend.diagnostics().max_overlap > 0) ++steps_in_contact;
    }
    backend.download(state);
    const CollisionTheory lin = linear_theory(nominal.contact, m);
    const double e = -dot(state.v[0], out) / v0;
    const Vec3 tangential = state.v[0] - dot(state.v[0], out) * out;
    return {
        relative(what + ": e (fixed wall, m_eff = m)", lin.restitution, e, 0.01),
        relative(what + ": steps in contact x dt (s)", lin.contact_time, steps_in_contact * state.dt, 0.02),
        below(what + ": tangential v after (m/s)", 0.0, norm(tangential), 1e-12),
    };
}

}  // namespace silo::validation
