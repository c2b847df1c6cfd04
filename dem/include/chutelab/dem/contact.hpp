#pragma once
// The soft-sphere contact law of §3.2: linear spring–dashpot normal force (eq. 3.3) on the
// relative contact velocity of eq. 3.4, tangential spring with history (eq. 3.5) limited by
// Coulomb friction (eq. 3.6–3.7), and rolling friction (eq. 3.12–3.14).
//
// Damping and kt follow from en, et and the pair's reduced mass (eq. 3.8–3.9), derived for the
// damped oscillator m·δ'' + η·δ' + k·δ = 0: it rebounds after tc = π/ω_d with
// ω_d = √(k/m − (η/2m)²) and en = exp(−η·tc/2m), so
//   tc = √(m/k)·√(π² + ln²en),   η = −2·ln(en)·√(m·k)/√(π² + ln²en).
// The tangential oscillator of a sphere (I = 2/5·m·R²) has effective mass 2/7·m; requiring the
// same tc in both directions gives eq. 3.9, kt = 2/7·kn·(π² + ln²et)/(π² + ln²en), and
// ηt = −2·ln(et)·√(2/7·m·kt)/√(π² + ln²et).

#include <cmath>

namespace chutelab::dem {

// What a user gives per pair type (particle–particle per species pair, particle–wall per
// species and wall).
struct ContactParameters {
  double kn = 1000.0;  // normal spring stiffness, N/m (Table 3.1)
  double en = 0.96;    // normal restitution, (0, 1]
  double et = 0.33;    // tangential restitution, (0, 1]
  double mu = 0.10;    // Coulomb friction coefficient, ≥ 0
  double mu_r = 0.0;   // rolling friction coefficient, ≥ 0
};

// Coefficients of one pair type with its reduced mass (mass of the particle for walls and
// fixed particles): the restitution a pair was given is what it gets, whatever the masses.
struct PairCoefficients {
  double kn = 0.0, kt = 0.0;        // N/m
  double eta_n = 0.0, eta_t = 0.0;  // N·s/m
  double mu = 0.0, mu_r = 0.0;
  double contact_time = 0.0;  // eq. 3.8, s
  double inv_kt = 0.0;        // 1/kt, for the spring reset when sliding
};

PairCoefficients pair_coefficients(const ContactParameters& p, double reduced_mass);

struct Vec3 {
  double x = 0.0, y = 0.0, z = 0.0;
};
inline Vec3 operator+(Vec3 a, Vec3 b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}
inline Vec3 operator-(Vec3 a, Vec3 b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
inline Vec3 operator-(Vec3 a) {
  return {-a.x, -a.y, -a.z};
}
inline Vec3 operator*(double s, Vec3 a) {
  return {s * a.x, s * a.y, s * a.z};
}
inline double dot(Vec3 a, Vec3 b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
inline Vec3 cross(Vec3 a, Vec3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline double norm(Vec3 a) {
  return std::sqrt(dot(a, a));
}

// One side of a contact, as seen from particle a.
struct ContactGeometry {
  Vec3 n;                 // unit normal from a towards b (or towards the wall)
  double overlap;         // δn = Ra + Rb − |rb − ra| > 0
  Vec3 v_rel;             // eq. 3.4: va − vb + (Ra·ωa + Rb·ωb) × n
  Vec3 w_rel;             // eq. 3.13: ωa − ωb
  double rolling_radius;  // eq. 3.14: Ra·Rb/(Ra + Rb), Ra for walls
};

struct ContactForce {
  Vec3 force;     // on a (b gets −force)
  Vec3 torque_a;  // Ra·n × Ft + rolling torque on a
  Vec3 torque_b;  // Rb·n × Ft − rolling torque (on b; unused for walls)
};

// The linear spring–dashpot evaluator. `spring` is the tangential spring δt of this contact,
// kept in the tangent plane as the contact rotates and updated by dt; reset to the sliding
// length when Coulomb's limit is reached.
// Inline: it is the innermost step of the force loop.
struct LinearSpringDashpot {
  static ContactForce evaluate(const PairCoefficients& c, const ContactGeometry& g, double ra,
                               double rb, double dt, Vec3& spring) {
    const Vec3 n = g.n;
    // eq. 3.3: normal spring and dashpot on the normal relative velocity.
    const double vn = dot(g.v_rel, n);
    const double fn_scalar = -c.kn * g.overlap - c.eta_n * vn;
    const Vec3 vt = g.v_rel - vn * n;
    // Keep the spring in the current tangent plane (the contact turns with the particles),
    // preserving its length so that rotation alone neither stores nor releases energy.
    const double before2 = dot(spring, spring);
    if (before2 > 0.0) {
      spring = spring - dot(spring, n) * n;
      const double after2 = dot(spring, spring);
      if (after2 > 0.0) spring = std::sqrt(before2 / after2) * spring;
    }
    spring = spring + dt * vt;  // δt is the time integral of vt (eq. 3.5)
    Vec3 ft = (-c.kt) * spring - c.eta_t * vt;
    // eq. 3.6–3.7: Coulomb limit. The force keeps the trial direction and the spring is reset
    // to the length that gives it: sliding stores no more elastic energy than the limit allows.
    const double fn_mag = std::abs(fn_scalar);
    const double limit = c.mu * fn_mag;
    const double ft2 = dot(ft, ft);
    if (ft2 > limit * limit) {
      ft = (limit / std::sqrt(ft2)) * ft;
      spring = (-c.inv_kt) * (ft + c.eta_t * vt);
    }
    ContactForce out;
    out.force = fn_scalar * n + ft;
    const Vec3 arm = cross(n, ft);
    out.torque_a = ra * arm;
    out.torque_b = rb * arm;  // Rb·(−n) × (−Ft)
    // eq. 3.12: rolling resistance against the relative rotation, on a; the opposite on b.
    if (c.mu_r > 0.0) {
      const double w = norm(g.w_rel);
      if (w > 0.0) {
        const Vec3 tr = (-c.mu_r * g.rolling_radius * fn_mag / w) * g.w_rel;
        out.torque_a = out.torque_a + tr;
        out.torque_b = out.torque_b - tr;
      }
    }
    return out;
  }
};

}  // namespace chutelab::dem
