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
  c.inv_kt = 1.0 / c.kt;
  return c;
}

}  // namespace chutelab::dem
