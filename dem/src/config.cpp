#include "chutelab/dem/config.hpp"

#include <cmath>
#include <numbers>

#include "chutelab/core/case_file.hpp"
#include "chutelab/core/error.hpp"

namespace chutelab::dem {

double Species::volume() const {
  return std::numbers::pi / 6.0 * diameter_m * diameter_m * diameter_m;
}

Vec3 FrameOptions::gravity() const {
  return {0.0, -gravity_m_s2 * std::cos(inclination_rad), gravity_m_s2 * std::sin(inclination_rad)};
}
Vec3 FrameOptions::e_up() const {
  return {0.0, std::cos(inclination_rad), -std::sin(inclination_rad)};
}

namespace {

std::optional<FieldError> check_contact_parameters(const ContactParameters& c,
                                                   const std::string& at) {
  if (!(c.kn > 0.0 && std::isfinite(c.kn))) {
    return field_error(at + ".kn", c.kn, "must be finite and > 0");
  }
  if (!(c.en > 0.0 && c.en <= 1.0)) return field_error(at + ".en", c.en, "must be in (0, 1]");
  if (!(c.et > 0.0 && c.et <= 1.0)) return field_error(at + ".et", c.et, "must be in (0, 1]");
  if (!(c.mu >= 0.0 && std::isfinite(c.mu))) {
    return field_error(at + ".mu", c.mu, "must be finite and ≥ 0");
  }
  if (!(c.mu_r >= 0.0 && std::isfinite(c.mu_r))) {
    return field_error(at + ".mu_r", c.mu_r, "must be finite and ≥ 0");
  }
  return std::nullopt;
}

bool finite(Vec3 v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

}  // namespace

double pair_mass(const Species& a, const Species& b) {
  const double ma = a.mass(), mb = b.mass();
  return a.fixed ? mb : b.fixed ? ma : ma * mb / (ma + mb);
}

double shortest_contact_time(const SystemConfig& c) {
  const std::size_t S = c.species.size(), W = c.wall_count();
  double tc = std::numeric_limits<double>::infinity();
  for (std::size_t a = 0; a < S; ++a) {
    for (std::size_t b = 0; b < S; ++b) {
      if (c.species[a].fixed && c.species[b].fixed) continue;
      const double m = pair_mass(c.species[a], c.species[b]);
      tc = std::min(tc, pair_coefficients(c.pair_pp[a * S + b], m).contact_time);
    }
    if (c.species[a].fixed) continue;
    for (std::size_t w = 0; w < W; ++w) {
      tc = std::min(tc, pair_coefficients(c.pair_pw[a * W + w], c.species[a].mass()).contact_time);
    }
  }
  return tc;
}

std::optional<FieldError> SystemConfig::validate() const {
  const std::size_t S = species.size(), W = wall_count();
  if (S == 0) return FieldError{"species", "at least one species is needed"};
  CHUTELAB_ASSERT(pair_pp.size() == S * S && pair_pw.size() == S * W);
  for (const Species& sp : species) {
    const std::string at = "species[" + sp.name + "]";
    if (!(sp.diameter_m > 0.0 && std::isfinite(sp.diameter_m))) {
      return field_error(at + ".diameter_m", sp.diameter_m, "must be finite and > 0");
    }
    if (!(sp.density_kg_m3 > 0.0 && std::isfinite(sp.density_kg_m3))) {
      return field_error(at + ".density_kg_m3", sp.density_kg_m3, "must be finite and > 0");
    }
  }
  double r_max = 0.0;
  for (std::size_t a = 0; a < S; ++a) {
    r_max = std::max(r_max, species[a].radius());
    for (std::size_t b = 0; b < S; ++b) {
      const std::string at = "contact[" + species[a].name + "," + species[b].name + "]";
      if (auto e = check_contact_parameters(pair_pp[a * S + b], at)) return e;
    }
  }
  std::vector<std::string> walls;
  for (const auto& p : planes) walls.push_back(p.name);
  for (const auto& c : cylinders) walls.push_back(c.name);
  for (std::size_t s = 0; s < S; ++s) {
    for (std::size_t w = 0; w < W; ++w) {
      const std::string at = "wall_contact[" + species[s].name + "," + walls[w] + "]";
      if (auto e = check_contact_parameters(pair_pw[s * W + w], at)) return e;
    }
  }
  const double tc = shortest_contact_time(*this);
  if (!(dt_s > 0.0 && std::isfinite(dt_s)))
    return field_error("dt_s", dt_s, "must be finite and > 0");
  // Resolving a collision needs about 20 steps or more (and the restitution the user asked for
  // is only met then).
  if (std::isfinite(tc) && dt_s > tc / 20.0) {
    return field_error("dt_s", dt_s,
                       "s is above tc/20 = " + format_number(tc / 20.0) +
                           " s (contact time, eq. 3.8); the allowed range is (0, " +
                           format_number(tc / 20.0) + "]");
  }
  if (!(skin_m > 0.0 && std::isfinite(skin_m))) {
    return field_error("skin_m", skin_m, "must be finite and > 0");
  }
  for (int a = 0; a < 3; ++a) {
    const PeriodicAxis& pa = periodic[a];
    const std::string at = std::string("periodic[") + "xyz"[a] + "]";
    if (pa.enabled && !(std::isfinite(pa.lo) && std::isfinite(pa.hi) && pa.lo < pa.hi)) {
      return FieldError{at, "must be [lo, hi] with finite lo < hi"};
    }
    if (pa.enabled && !(pa.length() > 2.0 * (2.0 * r_max + skin_m))) {
      return field_error(at, pa.length(),
                         "m is too short: a periodic length must exceed two cells (4 radii plus "
                         "2 skins = " +
                             format_number(2.0 * (2.0 * r_max + skin_m)) + " m)");
    }
  }
  for (const PlaneWall& p : planes) {
    const std::string at = "planes[" + p.name + "]";
    if (!finite(p.point)) return FieldError{at + ".point", "must be finite"};
    if (!finite(p.normal) || !(norm(p.normal) > 0.0)) {
      return FieldError{at + ".normal", "must be finite and not zero"};
    }
    if (!finite(p.axis1) || !(norm(p.axis1 - (dot(p.axis1, p.normal) / dot(p.normal, p.normal)) *
                                                 p.normal) > 1e-12 * norm(p.axis1))) {
      return FieldError{at + ".axis1", "must be finite and not parallel to the normal"};
    }
    if (!(p.half_length1 > 0.0) || !(p.half_length2 > 0.0)) {
      return FieldError{at + ".half_lengths", "must be > 0"};
    }
  }
  for (const HalfCylinderWall& c : cylinders) {
    const std::string at = "cylinders[" + c.name + "]";
    if (!(c.radius_m > 0.0 && std::isfinite(c.radius_m))) {
      return field_error(at + ".radius_m", c.radius_m, "must be finite and > 0");
    }
    if (std::isnan(c.z_min) || std::isnan(c.z_max) || !(c.z_min < c.z_max)) {
      return FieldError{at + ".z_range", "must be [z_min, z_max] with z_min < z_max"};
    }
  }
  const FrameOptions& f = frame;
  for (const auto& [field, value] : {std::pair{"frame.inclination_rad", f.inclination_rad},
                                     {"frame.omega_rad_s", f.omega_rad_s},
                                     {"frame.z_axis_m", f.z_axis_m},
                                     {"frame.gravity_m_s2", f.gravity_m_s2}}) {
    if (!std::isfinite(value)) return field_error(field, value, "must be finite");
  }
  return std::nullopt;
}

std::string describe_physics(const SystemConfig& c) {
  std::string s;
  const auto line = [&s](const std::string& field, double v) {
    s += field + " = " + format_number(v) + "\n";
  };
  const auto vec = [&](const std::string& field, Vec3 v) {
    line(field + ".x", v.x);
    line(field + ".y", v.y);
    line(field + ".z", v.z);
  };
  for (const Species& sp : c.species) {
    const std::string at = "species[" + sp.name + "]";
    line(at + ".diameter_m", sp.diameter_m);
    line(at + ".density_kg_m3", sp.density_kg_m3);
    line(at + ".fixed", sp.fixed ? 1 : 0);
  }
  for (const PlaneWall& p : c.planes) {
    const std::string at = "planes[" + p.name + "]";
    vec(at + ".point", p.point);
    vec(at + ".normal", p.normal);
    vec(at + ".axis1", p.axis1);
    line(at + ".half_length1", p.half_length1);
    line(at + ".half_length2", p.half_length2);
    line(at + ".two_sided", p.two_sided ? 1 : 0);
  }
  for (const HalfCylinderWall& h : c.cylinders) {
    const std::string at = "cylinders[" + h.name + "]";
    line(at + ".radius_m", h.radius_m);
    line(at + ".z_min", h.z_min);
    line(at + ".z_max", h.z_max);
  }
  const auto contact = [&](const std::string& at, const ContactParameters& p) {
    line(at + ".kn", p.kn);
    line(at + ".en", p.en);
    line(at + ".et", p.et);
    line(at + ".mu", p.mu);
    line(at + ".mu_r", p.mu_r);
  };
  const std::size_t S = c.species.size(), W = c.wall_count();
  for (std::size_t a = 0; a < S; ++a) {
    for (std::size_t b = 0; b < S; ++b) {
      contact("contact[" + std::to_string(a) + "," + std::to_string(b) + "]", c.pair_pp[a * S + b]);
    }
    for (std::size_t w = 0; w < W; ++w) {
      contact("wall_contact[" + std::to_string(a) + "," + std::to_string(w) + "]",
              c.pair_pw[a * W + w]);
    }
  }
  for (int a = 0; a < 3; ++a) {
    const std::string at = std::string("periodic[") + "xyz"[a] + "]";
    line(at + ".enabled", c.periodic[a].enabled ? 1 : 0);
    line(at + ".lo", c.periodic[a].lo);
    line(at + ".hi", c.periodic[a].hi);
  }
  line("frame.inclination_rad", c.frame.inclination_rad);
  line("frame.omega_rad_s", c.frame.omega_rad_s);
  line("frame.z_axis_m", c.frame.z_axis_m);
  line("frame.gravity_m_s2", c.frame.gravity_m_s2);
  line("dt_s", c.dt_s);
  line("skin_m", c.skin_m);
  return s;
}

}  // namespace chutelab::dem
