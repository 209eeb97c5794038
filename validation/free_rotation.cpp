#include "validation/free_rotation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "validation/setup.hpp"

namespace silo::validation {
namespace {

struct Series {
    std::vector<double> t, body_angle, space_angle, w3, cone_cos, energy, lmag;
    std::vector<Vec3> L;
    double max_axis_rate_error = 0.0;  // |de/dt - omega x e| / |omega| (central difference)
};

const Vec3 kBodyOmega{30.0, -20.0, 50.0};

Series spin(Backend& backend, const RunParams& params, const RunParams& nominal, double dt, std::int64_t steps,
            std::int64_t every) {
    const double I1 = nominal.shape.inertia_perpendicular, I3 = nominal.shape.inertia_parallel;
    SimState state = make_state(params, 1, default_skin(nominal), dt);
    state.x[0] = {0.0, 0.0, 1.0};
    // A generic orientation.
    state.q[0] = normalized(Quat{0.9, 0.2, -0.3, 0.25});
    const Vec3 L_body{I1 * kBodyOmega.x, I1 * kBodyOmega.y, I3 * kBodyOmega.z};
    state.L[0] = rotate(state.q[0], L_body);
    refresh_derived(state);
    backend.upload(state);

    // Space frame around L: u1, u2 perpendicular to L.
    const Vec3 L0 = state.L[0];
    const Vec3 lhat = (1.0 / norm(L0)) * L0;
    Vec3 u1 = cross(lhat, Vec3{1, 0, 0});
    u1 = (1.0 / norm(u1)) * u1;
    const Vec3 u2 = cross(lhat, u1);

    Series out;
    double prev_body_raw = 0, prev_space_raw = 0;
    for (std::int64_t k = 0; k <= steps; k += every) {
        if (k > 0) {
            // Stop one step short to get the axis rate over the sample's last step.
            backend.advance(every - 1);
            backend.download(state);
            const Vec3 e_a = state.axis[0], w_a = state.omega[0];
            backend.advance(1);
            backend.download(state);
            const Vec3 e_b = state.axis[0], w_b = state.omega[0];
            const Vec3 rate = (1.0 / dt) * (e_b - e_a);
            const Vec3 mid = cross(0.5 * (w_a + w_b), 0.5 * (e_a + e_b));
            out.max_axis_rate_error = std::max(out.max_axis_rate_error, norm(rate - mid) / norm(w_b));
        }
        const Vec3 e = state.axis[0];
        const Vec3 w_b = rotate_inverse(state.q[0], state.omega[0]);
        const double body_raw = std::atan2(w_b.y, w_b.x);
        const Vec3 ep = e - dot(e, lhat) * lhat;
        const double space_raw = std::atan2(dot(ep, u2), dot(ep, u1));
        out.t.push_back(k * dt);
        out.body_angle.push_back(k == 0 ? body_raw : unwrap(out.body_angle.back(), prev_body_raw, body_raw));
        out.space_angle.push_back(k == 0 ? space_raw : unwrap(out.space_angle.back(), prev_space_raw, space_raw));
        prev_body_raw = body_raw;
        prev_space_raw = space_raw;
        out.w3.push_back(w_b.z);
        out.cone_cos.push_back(dot(e, lhat));
        out.energy.push_back(0.5 * dot(state.omega[0], state.L[0]));
        out.lmag.push_back(norm(state.L[0]));
        out.L.push_back(state.L[0]);
    }
    return out;
}

double max_rel_dev(const std::vector<double>& y) {
    double worst = 0;
    for (double v : y) worst = std::max(worst, std::fabs(v - y.front()) / std::fabs(y.front()));
    return worst;
}

}  // namespace

Rows symmetric_top(Backend& backend, double dt, std::int64_t steps, const Tamper& tamper) {
    const RunParams nominal = free_space_params(ShapeKind::kSpherocylinder, 3.3);
    const double I1 = nominal.shape.inertia_perpendicular, I3 = nominal.shape.inertia_parallel;
    const Series sr = spin(backend, tampered(nominal, tamper), nominal, dt, steps, steps / 100);
    // Euler's rates from the initial body spin and |L| (nominal inertia).
    const double omega_b = kBodyOmega.z * (I3 - I1) / I1;
    const double omega_s = norm(Vec3{I1 * kBodyOmega.x, I1 * kBodyOmega.y, I3 * kBodyOmega.z}) / I1;
    double l_drift = 0;
    for (const Vec3& L : sr.L) l_drift = std::max(l_drift, norm(L - sr.L.front()) / sr.lmag.front());
    // L changes only by torques: none. The orientation is rounded once per step (one quaternion
    // product and normalisation), so quantities that depend on it (L . e, hence w3, the cone
    // angle and the energy) may drift by up to ~ steps * eps.
    const double rounding = static_cast<double>(steps) * std::numeric_limits<double>::epsilon();
    // Central difference over one step: error O((|omega| dt)^2).
    const double wdt = norm(kBodyOmega) * dt;
    char buf[64];
    std::snprintf(buf, sizeof buf, "symmetric top, dt %.0e s", dt);
    const std::string what = buf;
    return {
        below(what + ": Euler body rate (theory) < 0", omega_b, omega_b, 0.0),
        relative(what + ": body precession (rad/s)", omega_b, slope(sr.t, sr.body_angle), 1e-9),
        relative(what + ": space precession |L|/I1 (rad/s)", omega_s, slope(sr.t, sr.space_angle), 1e-9),
        at_most(what + ": drift of L / |L|", 0.0, l_drift, 1e-12),
        at_most(what + ": drift of energy (relative)", 0.0, max_rel_dev(sr.energy), rounding),
        at_most(what + ": drift of w3 (relative)", 0.0, max_rel_dev(sr.w3), rounding),
        at_most(what + ": drift of cone angle cos", 0.0, max_rel_dev(sr.cone_cos), rounding),
        below(what + ": axis rate vs omega x e", 0.0, sr.max_axis_rate_error, 1.0 * wdt * wdt + 1e-8),
        // The angles covered must be substantial for the rates to mean something.
        above(what + ": body angle covered (rad)", std::nan(""), std::fabs(sr.body_angle.back() - sr.body_angle.front()), 1.0),
        above(what + ": space angle covered (rad)", std::nan(""), std::fabs(sr.space_angle.back() - sr.space_angle.front()), 1.0),
    };
}

Rows free_sphere(Backend& backend, const Tamper& tamper) {
    RunParams nominal = paper_params(ShapeKind::kSphere);
    nominal.gravity = {0.0, 0.0, 0.0};
    nominal.silo.silo_radius = 100.0;
    SimState state = make_state(tampered(nominal, tamper), 1, default_skin(nominal));
    state.x[0] = {0.0, 0.0, 1.0};
    const double I = nominal.shape.inertia_parallel;
    const Vec3 w{3.0, 4.0, 12.0};  // |w| = 13 rad/s
    state.L[0] = I * w;
    refresh_derived(state);
    backend.upload(state);
    backend.advance(100000);
    backend.download(state);
    const std::string what = "free sphere, 0.1 s";
    return {
        at_most(what + ": |omega - omega0| (rad/s)", 0.0, norm(state.omega[0] - w), 1e-12 * 13.0),
        at_most(what + ": |L - L0| / (I |omega0|)", 0.0, norm(state.L[0] - I * w) / (I * 13.0), 1e-15),
        at_most(what + ": |x - x0| (m)", 0.0, norm(state.x[0] - Vec3{0.0, 0.0, 1.0}), 1e-15),
    };
}

}  // namespace silo::validation
