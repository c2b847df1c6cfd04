#include "chutelab/dem/contact.hpp"

#include <numbers>

namespace chutelab::dem {

PairCoefficients pair_coefficients(const ContactParameters& p, double m) {
  constexpr double pi2 = std::numbers::pi * std::numbers::pi;
  const double ln_en = std::log(p.en), ln_et = std::log(p.et);
  PairCoefficients c;
  c.kn = p.kn;
  c.kt = 2.0 / 7.0 * p.kn * (pi2 + ln_et * ln_et) / (pi2 + ln_en * ln_en);  // eq. 3.9
  c.eta_n = -2.0 * ln_en * std::sqrt(m * p.kn) / std::sqrt(pi2 + ln_en * ln_en);
  c.eta_t = -2.0 * ln_et * std::sqrt(2.0 / 7.0 * m * c.kt) / std::sqrt(pi2 + ln_et * ln_et);
  c.mu = p.mu;
  c.mu_r = p.mu_r;
  c.contact_time = std::sqrt(m / p.kn) * std::sqrt(pi2 + ln_en * ln_en);  // eq. 3.8
  return c;
}

ContactForce LinearSpringDashpot::evaluate(const PairCoefficients& c, const ContactGeometry& g,
                                           double ra, double rb, double dt, Vec3& spring) {
  const Vec3 n = g.n;
  // eq. 3.3: normal spring and dashpot on the normal relative velocity.
  const double vn = dot(g.v_rel, n);
  const Vec3 fn = (-c.kn * g.overlap - c.eta_n * vn) * n;
  const Vec3 vt = g.v_rel - vn * n;
  // Keep the spring in the current tangent plane (the contact turns with the particles),
  // preserving its length so that rotation alone neither stores nor releases energy.
  const double before = norm(spring);
  spring = spring - dot(spring, n) * n;
  const double after = norm(spring);
  if (after > 0.0) spring = (before / after) * spring;
  spring = spring + dt * vt;  // δt is the time integral of vt (eq. 3.5)
  Vec3 ft = (-c.kt) * spring - c.eta_t * vt;
  // eq. 3.6–3.7: Coulomb limit. The force keeps the trial direction and the spring is reset to
  // the length that gives it: sliding stores no more elastic energy than the limit allows.
  const double fn_mag = norm(fn);
  const double ft_mag = norm(ft);
  if (ft_mag > c.mu * fn_mag) {
    if (ft_mag > 0.0) {
      ft = (c.mu * fn_mag / ft_mag) * ft;
      spring = (-1.0 / c.kt) * (ft + c.eta_t * vt);
    }
  }
  ContactForce out;
  out.force = fn + ft;
  const Vec3 arm = cross(n, ft);
  out.torque_a = ra * arm;
  out.torque_b = rb * arm;  // Rb·(−n) × (−Ft)
  // eq. 3.12: rolling resistance against the relative rotation, on a; the opposite on b.
  const double w = norm(g.w_rel);
  if (c.mu_r > 0.0 && w > 0.0) {
    const Vec3 tr = (-c.mu_r * g.rolling_radius * fn_mag / w) * g.w_rel;
    out.torque_a = out.torque_a + tr;
    out.torque_b = out.torque_b - tr;
  }
  return out;
}

}  // namespace chutelab::dem
