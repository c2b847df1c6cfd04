#include "chutelab/dem/chute.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "chutelab/core/case_file.hpp"
#include "chutelab/core/error.hpp"

namespace chutelab::dem {
namespace {

std::optional<FieldError> positive(const std::string& field, double v) {
  if (v > 0.0 && std::isfinite(v)) return std::nullopt;
  return field_error(field, v, "must be finite and > 0");
}

PlaneWall rectangle(std::string name, Vec3 centre, Vec3 normal, Vec3 axis1, double half1,
                    double half2, bool two_sided = false) {
  PlaneWall w;
  w.name = std::move(name);
  w.point = centre;
  w.normal = normal;
  w.axis1 = axis1;
  w.half_length1 = half1;
  w.half_length2 = half2;
  w.two_sided = two_sided;
  return w;
}

// A seed per slab, so that a restarted run draws the same species (splitmix64).
std::uint64_t slab_seed(std::uint64_t seed, std::uint64_t slab) {
  std::uint64_t z = seed + 0x9e3779b97f4a7c15ULL * (slab + 1);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// The largest radius among the species fed.
double fed_max_radius(const InflowOptions& o, const SystemConfig& config) {
  double r = 0.0;
  for (int s : o.species) r = std::max(r, config.species[static_cast<std::size_t>(s)].radius());
  return r;
}

// Whether a sphere of radius r (plus a clearance) at p is inside the chute's free space: between
// the walls, above the rough beads, clear of the divider.
bool fits_in_chute(const ChuteOptions& c, double rough_d, Vec3 p, double r) {
  const double side_d = c.rough_sides ? rough_d : 0.0;
  const double divider_d = c.rough_divider ? rough_d : 0.0;
  if (c.divider && std::abs(p.x) < r + divider_d) return false;
  if (p.z < r) return false;  // the inlet wall
  if (p.y > c.top() - r) return false;
  if (c.shape == ChuteShape::kRectangular) {
    return p.y >= rough_d + r && std::abs(p.x) <= 0.5 * c.width_m - side_d - r;
  }
  const double R = 0.5 * c.diameter_m;
  if (p.y <= R) return std::hypot(p.x, p.y - R) <= R - rough_d - r;
  return std::abs(p.x) <= R - side_d - r;
}

}  // namespace

std::optional<FieldError> validate(const ChuteOptions& c, double max_diameter_m) {
  if (auto e = positive("chute.length_m", c.length_m)) return e;
  if (auto e = positive("chute.side_height_m", c.side_height_m)) return e;
  const double across = c.shape == ChuteShape::kRectangular ? c.width_m : c.diameter_m;
  const std::string field =
      c.shape == ChuteShape::kRectangular ? "chute.width_m" : "chute.diameter_m";
  if (auto e = positive(field, across)) return e;
  // Room for a few particles across each half: below that the chute is a mistake.
  const double needed = (c.divider ? 8.0 : 4.0) * max_diameter_m;
  if (across < needed) {
    return field_error(field, across,
                       "m is too narrow: at least " + format_number(needed) +
                           " m (four particle diameters across each channel)");
  }
  if (c.length_m < 10.0 * max_diameter_m) {
    return field_error("chute.length_m", c.length_m,
                       "m is too short: at least ten particle diameters");
  }
  return std::nullopt;
}

std::optional<FieldError> validate(const InflowOptions& o) {
  if (auto e = positive("inflow.mass_rate_kg_s", o.mass_rate_kg_s)) return e;
  if (auto e = positive("inflow.sluice_height_m", o.sluice_height_m)) return e;
  if (auto e = positive("inflow.sluice_length_m", o.sluice_length_m)) return e;
  if (o.species.empty()) return FieldError{"inflow.species", "no species to feed"};
  if (o.fractions.size() != o.species.size()) {
    return FieldError{"inflow.fractions", "must hold one fraction per species fed (" +
                                              std::to_string(o.species.size()) + ")"};
  }
  double sum = 0.0;
  for (double f : o.fractions) {
    if (!(f >= 0.0 && f <= 1.0)) return field_error("inflow.fractions", f, "must be in [0, 1]");
    sum += f;
  }
  if (std::abs(sum - 1.0) > 1e-6) {
    return field_error("inflow.fractions", sum, "is their sum; it must be 1");
  }
  if (!(o.lattice_gap >= 0.0 && o.lattice_gap <= 1.0)) {
    return field_error("inflow.lattice_gap", o.lattice_gap, "must be in [0, 1]");
  }
  return std::nullopt;
}

std::optional<std::string> chute_wall_crossed(const ChuteOptions& c, Vec3 p, double radius) {
  const double r = 0.99 * radius;  // 1 % of the radius allowed, as for every wall
  if (p.z < r && p.z > -c.length_m) return "inlet";
  const bool beside_walls = p.y < c.top() && p.y > c.side_wall_base();
  const double hw = c.half_width();
  if ((beside_walls || c.shape == ChuteShape::kRectangular) && std::abs(p.x) > hw - r &&
      p.y < c.top()) {
    return p.x > 0 ? "left" : "right";
  }
  if (c.divider && std::abs(p.x) < r && p.y < c.top()) return "divider";
  return std::nullopt;
}

void add_chute_walls(const ChuteOptions& c, SystemConfig& config) {
  const double L = c.length_m, half_L = 0.5 * L;
  const double y0 = c.side_wall_base(), Hs = c.side_height_m, hw = c.half_width();
  const Vec3 along{0, 0, 1};
  if (c.shape == ChuteShape::kRectangular) {
    config.planes.push_back(rectangle("base", {0, 0, half_L}, {0, 1, 0}, along, half_L, hw));
  } else {
    config.cylinders.push_back({"base", 0.5 * c.diameter_m, 0.0, L});
  }
  // Side walls (axis2 = normal × axis1 is ±y): from the base, or the cylinder's axis, up Hs.
  // They and the inlet are thin plates, two-sided: a particle that went over one stays out.
  const double side_y = y0 + 0.5 * Hs;
  config.planes.push_back(rectangle("left", {hw, side_y, half_L}, {-1, 0, 0}, along, half_L,
                                    0.5 * Hs, /*two_sided=*/true));
  config.planes.push_back(rectangle("right", {-hw, side_y, half_L}, {1, 0, 0}, along, half_L,
                                    0.5 * Hs, /*two_sided=*/true));
  // The inlet wall closes the whole cross-section (axis2 = z × x = y).
  const double top = c.top();
  config.planes.push_back(rectangle("inlet", {0, 0.5 * top, 0}, {0, 0, 1}, {1, 0, 0}, hw, 0.5 * top,
                                    /*two_sided=*/true));
  if (c.divider) {
    config.planes.push_back(rectangle("divider", {0, 0.5 * top, half_L}, {1, 0, 0}, along, half_L,
                                      0.5 * top, /*two_sided=*/true));
  }
}

std::vector<ParticleInit> rough_wall_particles(const ChuteOptions& c, int species, double Db,
                                               std::int64_t first_id) {
  // One cross-section of bead centres (x, y), replicated along z: base beads first, then the
  // side walls' and the divider's, each kept only if it clears those placed before.
  std::vector<std::pair<double, double>> section;
  const auto place = [&](double x, double y) {
    for (const auto& [px, py] : section) {
      if (std::hypot(x - px, y - py) < Db * (1.0 - 1e-9)) return;
    }
    section.emplace_back(x, y);
  };
  const double r = 0.5 * Db, top = c.top();
  double sides_from = 0.0;  // the lowest side-wall bead
  if (c.shape == ChuteShape::kRectangular) {
    const auto n = static_cast<int>(std::floor(c.width_m / Db + 1e-9));
    for (int i = 0; i < n; ++i) place((i - 0.5 * (n - 1)) * Db, r);
    sides_from = r + Db;
  } else {
    // Along the arc at ρ = R − Db/2 from the axis, neighbours a chord of Db apart, symmetric
    // about the lowest line, up to the axis' height.
    const double R = 0.5 * c.diameter_m, rho = R - r;
    const double step = 2.0 * std::asin(std::min(1.0, Db / (2.0 * rho)));
    const auto n = static_cast<int>(std::floor(std::numbers::pi / step + 1e-9)) + 1;
    double highest = 0.0;
    for (int k = 0; k < n; ++k) {
      const double theta = (k - 0.5 * (n - 1)) * step;
      place(rho * std::sin(theta), R - rho * std::cos(theta));
      highest = std::max(highest, R - rho * std::cos(theta));
    }
    sides_from = highest + Db;
  }
  const double hw = c.half_width();
  if (c.rough_sides) {
    for (double y = sides_from; y <= top - r + 1e-12; y += Db) {
      place(hw - r, y);
      place(-hw + r, y);
    }
  }
  if (c.divider && c.rough_divider) {
    for (double y = r + Db; y <= top - r + 1e-12; y += Db) {
      place(r, y);
      place(-r, y);
    }
  }
  std::vector<ParticleInit> beads;
  const auto rows = static_cast<std::int64_t>(std::floor(c.length_m / Db + 1e-9));
  beads.reserve(static_cast<std::size_t>(rows) * section.size());
  std::int64_t id = first_id;
  for (std::int64_t j = 0; j < rows; ++j) {
    const double z = r + static_cast<double>(j) * Db;
    for (const auto& [x, y] : section) beads.push_back({id++, species, {x, y, z}, {}, {}});
  }
  return beads;
}

InflowSlab inflow_slab(const InflowOptions& o, const ChuteOptions& c, const SystemConfig& config) {
  InflowSlab slab;
  const double r = fed_max_radius(o, config);
  const double d = 2.0 * r * (1.0 + o.lattice_gap);
  // bcc: nearest neighbours (cell centre to corner) a·√3/2 apart.
  const double a = slab.spacing_m = 2.0 * d / std::sqrt(3.0);
  const double rough_d = c.rough_species >= 0
                             ? config.species[static_cast<std::size_t>(c.rough_species)].diameter_m
                             : 0.0;
  const double clearance = r * (1.0 + o.lattice_gap);
  const double hw = c.half_width();
  // The slab's frame: e1 across, e2 and e3 (the motion) in the y–z plane.
  Vec3 e2, e3, origin;
  double extent2;
  if (o.direction == SluiceDirection::kAlongBase) {
    e2 = {0, 1, 0};
    e3 = {0, 0, 1};
    origin = {0, 0, clearance};
    extent2 = o.sluice_height_m;
  } else {
    const double phi = config.frame.inclination_rad;
    e3 = {0, -std::cos(phi), std::sin(phi)};  // along gravity
    e2 = {0, std::sin(phi), std::cos(phi)};   // horizontal, downstream
    origin = {0, o.sluice_height_m, clearance};
    extent2 = o.sluice_length_m;
  }
  slab.direction = e3;
  const auto n1 = static_cast<int>(std::ceil(hw / a)) + 1;
  const auto n2 = static_cast<int>(std::ceil(extent2 / a)) + 1;
  for (int sub = 0; sub < 2; ++sub) {  // corners, then cell centres
    const double shift = 0.5 * a * sub;
    for (int j = -1; j <= n2; ++j) {
      for (int i = -n1; i <= n1; ++i) {
        const double s1 = i * a + shift, s2 = j * a + shift;
        if (s2 < 0.0 || s2 > extent2) continue;
        const Vec3 p = origin + s1 * Vec3{1, 0, 0} + s2 * e2 + shift * e3;
        if (o.direction == SluiceDirection::kAlongBase && p.y > o.sluice_height_m - r) continue;
        if (fits_in_chute(c, rough_d, p, clearance)) slab.sites.push_back(p);
      }
    }
  }
  double inverse = 0.0, mean = 0.0;
  for (std::size_t k = 0; k < o.species.size(); ++k) {
    const double m = config.species[static_cast<std::size_t>(o.species[k])].mass();
    mean += o.fractions[k] * m;
    inverse += o.fractions[k] / m;
  }
  slab.mean_mass_kg = o.basis == FractionBasis::kNumber ? mean : 1.0 / inverse;
  const double slab_mass = static_cast<double>(slab.sites.size()) * slab.mean_mass_kg;
  slab.speed_m_s = slab_mass > 0.0 ? o.mass_rate_kg_s * a / slab_mass : 0.0;
  slab.period_s = slab_mass > 0.0 ? slab_mass / o.mass_rate_kg_s : 0.0;
  return slab;
}

Inflow::Inflow(InflowOptions options, const ChuteOptions& chute, const SystemConfig& config)
    : o_(std::move(options)),
      slab_(inflow_slab(o_, chute, config)),
      dt_s_(config.dt_s),
      max_radius_(fed_max_radius(o_, config)) {
  if (slab_.sites.empty()) {
    throw FieldUserError(
        {"inflow.sluice_height_m",
         format_number(o_.sluice_height_m) + " m leaves no room for a particle in the sluice"});
  }
  // Number fractions, cumulative, for the draw of each site's species.
  double total = 0.0;
  for (std::size_t k = 0; k < o_.species.size(); ++k) {
    const double m = config.species[static_cast<std::size_t>(o_.species[k])].mass();
    mass_.push_back(m);
    total += o_.basis == FractionBasis::kNumber ? o_.fractions[k] : o_.fractions[k] / m;
    cumulative_.push_back(total);
  }
  for (double& f : cumulative_) f /= total;
  state_.next_id = o_.first_id;
}

// Slab k enters at t = k·T (the step it falls in): the mass rate holds on average whatever
// the species drawn, and the previous slab has moved one cell on.
std::uint64_t Inflow::next_step(std::uint64_t now) const {
  const double t = static_cast<double>(state_.slabs) * slab_.period_s;
  return std::max(now, static_cast<std::uint64_t>(std::ceil(t / dt_s_ - 1e-9)));
}

void Inflow::apply(System& system) {
  std::mt19937_64 rng(slab_seed(o_.seed, state_.slabs));
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  // Particles that could touch the slab: within the sites' bounding box grown by 2 r_max.
  Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
  for (const Vec3& s : slab_.sites) {
    lo = {std::min(lo.x, s.x), std::min(lo.y, s.y), std::min(lo.z, s.z)};
    hi = {std::max(hi.x, s.x), std::max(hi.y, s.y), std::max(hi.z, s.z)};
  }
  const ParticleData& p = system.particles();
  const SystemConfig& config = system.config();
  double reach = 0.0;
  for (const Species& sp : config.species) reach = std::max(reach, sp.radius());
  reach += max_radius_;
  std::vector<std::size_t> near;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.x[i] > lo.x - reach && p.x[i] < hi.x + reach && p.y[i] > lo.y - reach &&
        p.y[i] < hi.y + reach && p.z[i] > lo.z - reach && p.z[i] < hi.z + reach) {
      near.push_back(i);
    }
  }
  std::vector<ParticleInit> added;
  added.reserve(slab_.sites.size());
  const Vec3 v = slab_.speed_m_s * slab_.direction;
  for (const Vec3& site : slab_.sites) {
    const double u = uniform(rng);
    std::size_t k = 0;
    while (k + 1 < cumulative_.size() && u >= cumulative_[k]) ++k;
    const int s = o_.species[k];
    const Species& sp = config.species[static_cast<std::size_t>(s)];
    // No overlap beyond 1 % of d with what is there.
    bool clear = true;
    for (std::size_t i : near) {
      const Species& other = config.species[static_cast<std::size_t>(p.species[i])];
      const double allowed =
          sp.radius() + other.radius() - 0.01 * std::min(sp.diameter_m, other.diameter_m);
      const double dx = p.x[i] - site.x, dy = p.y[i] - site.y, dz = p.z[i] - site.z;
      if (dx * dx + dy * dy + dz * dz < allowed * allowed) {
        clear = false;
        break;
      }
    }
    if (!clear) {
      ++state_.skipped;
      continue;
    }
    added.push_back({state_.next_id++, s, site, v, {}});
    state_.mass_kg += mass_[k];
  }
  system.add_particles(added);
  state_.inserted += added.size();
  ++state_.slabs;
  history_.emplace_back(system.time(), state_.mass_kg);
}

void Inflow::restore(const InflowState& state, double t) {
  state_ = state;
  history_.assign(1, {t, state.mass_kg});
}

void Outflow::restore(double mass_kg, double t) {
  mass_kg_ = mass_kg;
  history_.assign(1, {t, mass_kg});
}

std::string describe_operations(const InflowOptions* in, const OutflowOptions* out) {
  std::string s;
  const auto line = [&s](const std::string& field, double v) {
    s += field + " = " + format_number(v) + "\n";
  };
  if (in) {
    line("inflow.mass_rate_kg_s", in->mass_rate_kg_s);
    line("inflow.sluice_height_m", in->sluice_height_m);
    line("inflow.direction", static_cast<double>(in->direction));
    line("inflow.sluice_length_m", in->sluice_length_m);
    for (std::size_t k = 0; k < in->species.size(); ++k) {
      line("inflow.feed[" + std::to_string(k) + "].species", in->species[k]);
      line("inflow.feed[" + std::to_string(k) + "].fraction", in->fractions[k]);
    }
    line("inflow.basis", static_cast<double>(in->basis));
    line("inflow.seed", static_cast<double>(in->seed));
    line("inflow.first_id", static_cast<double>(in->first_id));
    line("inflow.lattice_gap", in->lattice_gap);
  }
  if (out) {
    line("outflow.interval_s", out->interval_s);
    line("outflow.burden_depth_m", out->burden_depth_m);
    line("outflow.margin_m", out->margin_m);
  }
  return s;
}

BurdenLanding burden_landing(Vec3 r, Vec3 v, const FrameOptions& frame, double H) {
  // Eq. 6.1–6.7, with the position relative to where the axis crosses the base. The extracted
  // eq. 6.4 is garbled; this is its derivation: v_r = v·r_h/|r_h| with r_h the horizontal part of
  // r (the frame's velocity Ω×r is azimuthal and adds only to v_θ, eq. 6.5).
  const double c = std::cos(frame.inclination_rad), s = std::sin(frame.inclination_rad);
  const double x = r.x, y = r.y, z = r.z - frame.z_axis_m;
  const double zeta = H + y * c - z * s;  // (6.1)
  const double h = zeta - H;
  const double r_ex = std::sqrt(std::max(0.0, x * x + y * y + z * z - h * h));  // (6.2)
  const double v_zeta = v.y * c - v.z * s;                                      // (6.3)
  double v_r, v_theta;
  if (r_ex > 1e-12) {
    v_r =
        (v.x * x + v.y * (z * s * c + y * s * s) + v.z * (z * c * c + y * s * c)) / r_ex;  // (6.4)
    v_theta = (v.x * (z * c + y * s) - x * (v.z * c + v.y * s)) / r_ex +
              frame.omega_rad_s * r_ex;  // (6.5)
  } else {                               // on the axis: every horizontal direction is radial
    const double vh2 = v.x * v.x + v.y * v.y + v.z * v.z - v_zeta * v_zeta;
    v_r = std::sqrt(std::max(0.0, vh2));
    v_theta = 0.0;
  }
  const double g = frame.gravity_m_s2;
  const double t = v_zeta / g + std::sqrt(v_zeta * v_zeta / (g * g) + 2.0 * zeta / g);  // (6.6)
  const double radial = r_ex + v_r * t, azimuthal = v_theta * t;
  return {t, std::sqrt(radial * radial + azimuthal * azimuthal)};  // (6.7)
}

Outflow::Outflow(OutflowOptions options, const ChuteOptions& chute, const SystemConfig& config)
    : PeriodicOperation(std::max<std::uint64_t>(
          1, static_cast<std::uint64_t>(std::llround(options.interval_s / config.dt_s)))),
      o_(options),
      chute_(chute) {
  for (const Species& sp : config.species) mass_.push_back(sp.mass());
}

void Outflow::apply(System& system) {
  const ParticleData& p = system.particles();
  const double end = chute_.length_m, side = chute_.half_width() + o_.margin_m;
  leaving_.clear();
  for (std::size_t i = 0; i < p.size(); ++i) {
    const bool past_end = p.z[i] > end;
    const bool spilled = !past_end && (p.y[i] < -o_.margin_m || std::abs(p.x[i]) > side);
    if (!past_end && !spilled) continue;
    leaving_.push_back(p.id[i]);
    records_.push_back({system.time(),
                        p.id[i],
                        p.species[i],
                        {p.x[i], p.y[i], p.z[i]},
                        {p.vx[i], p.vy[i], p.vz[i]},
                        spilled});
    mass_kg_ += mass_[static_cast<std::size_t>(p.species[i])];
  }
  system.remove_particles(leaving_);
  history_.emplace_back(system.time(), mass_kg_);
}

}  // namespace chutelab::dem
