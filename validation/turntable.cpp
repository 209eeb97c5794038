#include "validation/turntable.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "validation/setup.hpp"

namespace silo::validation {

// Horizontal state: x, v and the slip velocity u of the contact point relative to the wall.
// dv/dt = F/m, d(omega)/dt x (-r e_z) = (r^2 / I) F = 5/2 F/m, so
// du/dt = 7/2 F/m - Omega e_z x v; F = -mu m g u/|u| while slipping. RK4 until u is gone.
TurntableCircle turntable_ode(double R, double Omega, double mu, double g) {
    struct S {
        double x, y, vx, vy, ux, uy;
    };
    auto deriv = [&](const S& s) {
        const double un = std::hypot(s.ux, s.uy);
        const double fx = -mu * g * s.ux / un, fy = -mu * g * s.uy / un;
        return S{s.vx, s.vy, fx, fy, 3.5 * fx + Omega * s.vy, 3.5 * fy - Omega * s.vx};
    };
    auto add = [](const S& a, const S& b, double h) {
        return S{a.x + h * b.x, a.y + h * b.y, a.vx + h * b.vx, a.vy + h * b.vy, a.ux + h * b.ux,
                 a.uy + h * b.uy};
    };
    S s{R, 0.0, 0.0, 0.0, 0.0, -Omega * R};
    const double h = 1e-7;
    double t = 0;
    while (std::hypot(s.ux, s.uy) > 4.0 * 3.5 * mu * g * h) {
        const S k1 = deriv(s);
        const S k2 = deriv(add(s, k1, h / 2));
        const S k3 = deriv(add(s, k2, h / 2));
        const S k4 = deriv(add(s, k3, h));
        s = {s.x + h / 6 * (k1.x + 2 * k2.x + 2 * k3.x + k4.x),
             s.y + h / 6 * (k1.y + 2 * k2.y + 2 * k3.y + k4.y),
             s.vx + h / 6 * (k1.vx + 2 * k2.vx + 2 * k3.vx + k4.vx),
             s.vy + h / 6 * (k1.vy + 2 * k2.vy + 2 * k3.vy + k4.vy),
             s.ux + h / 6 * (k1.ux + 2 * k2.ux + 2 * k3.ux + k4.ux),
             s.uy + h / 6 * (k1.uy + 2 * k2.uy + 2 * k3.uy + k4.uy)};
        t += h;
    }
    // Rolling: v turns at w = 2/7 Omega about the centre c = x + e_z x v / w.
    const double w = 2.0 / 7.0 * Omega;
    return {s.x - s.vy / w, s.y + s.vx / w, std::hypot(s.vx, s.vy) / w, t};
}

Rows sphere_on_turntable(Backend& backend, const Tamper& tamper) {
    const double Omega = 2 * kPi * 0.5;
    const double R = 0.05;
    RunParams nominal = paper_params(ShapeKind::kSphere);
    nominal.silo.silo_radius = 100.0;
    nominal.silo.orifice_radius = 0.0;
    nominal.silo.bottom_omega = Omega;
    nominal.gravity = {0.0, 0.0, -kG};
    const double r = nominal.shape.radius;
    const double overlap = nominal.shape.mass * kG / nominal.contact.kn;
    SimState state = make_state(tampered(nominal, tamper), 1, default_skin(nominal));
    state.x[0] = {R, 0.0, r - overlap};
    refresh_derived(state);
    backend.upload(state);

    const TurntableCircle ode = turntable_ode(R, Omega, kMu, kG);
    const double w = 2.0 / 7.0 * Omega;
    // Skip the slipping phase (ode.t_stick ~ 9 ms) and the settling of the tangential spring.
    const double dt = state.dt;
    const std::int64_t start = 30000, every = 10000, samples = 21;  // 30 ms .. 230 ms
    backend.advance(start);
    std::vector<double> t, ang;
    double prev_raw = 0;
    double max_slip = 0, max_cdev = 0, max_rdev = 0, max_omega_z = 0, speed0 = 0, max_speed_dev = 0;
    for (std::int64_t k = 0; k < samples; ++k) {
        if (k > 0) backend.advance(every);
        backend.download(state);
        const Vec3 x = state.x[0], v = state.v[0], om = state.omega[0];
        // Contact point just below the centre, and the wall's velocity there.
        const Vec3 p{x.x, x.y, 0.0};
        const Vec3 vp = v + cross(om, p - x);
        max_slip = std::max(max_slip, norm(vp - bottom_velocity(Omega, p)));
        const double raw = std::atan2(v.y, v.x);
        t.push_back((start + k * every) * dt);
        ang.push_back(k == 0 ? raw : unwrap(ang.back(), prev_raw, raw));
        prev_raw = raw;
        // Circle of the rolling motion: centre x + e_z x v / w, radius |v| / w.
        const double cx = x.x - v.y / w, cy = x.y + v.x / w;
        max_cdev = std::max(max_cdev, std::hypot(cx - ode.cx, cy - ode.cy));
        max_rdev = std::max(max_rdev, std::fabs(std::hypot(v.x, v.y) / w - ode.radius));
        const double speed = std::hypot(v.x, v.y);
        if (k == 0) speed0 = speed;
        max_speed_dev = std::max(max_speed_dev, std::fabs(speed - speed0) / speed0);
        max_omega_z = std::max(max_omega_z, std::fabs(om.z));
    }
    const std::string what = "sphere on turntable";
    return {
        relative(what + ": v turns at 2/7 Omega (rad/s)", w, slope(t, ang), 0.01),
        below(what + ": |v| varies by (relative)", 0.0, max_speed_dev, 0.01),
        // The contact point moves with the wall.
        below(what + ": contact slip / (Omega R)", 0.0, max_slip / (Omega * R), 1e-3),
        below(what + ": circle centre off the ODE's / R", 0.0, max_cdev / R, 0.01),
        below(what + ": circle radius off the ODE's / R", 0.0, max_rdev / R, 0.01),
        below(what + ": |omega_z| (rad/s)", 0.0, max_omega_z, 1e-9),
        // It really is moving: far from the wall speed Omega R, near (2/7) Omega R.
        relative(what + ": |v| = 2/7 Omega R (m/s)", w * R, speed0, 0.05),
    };
}

}  // namespace silo::validation
