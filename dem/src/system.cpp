#include "chutelab/dem/system.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>

#include "chutelab/core/case_file.hpp"
#include "chutelab/core/error.hpp"
#include "chutelab/dem/pair_scan.hpp"

namespace chutelab::dem {

double Species::mass() const {
  return density_kg_m3 * std::numbers::pi / 6.0 * diameter_m * diameter_m * diameter_m;
}

Vec3 FrameOptions::gravity() const {
  return {0.0, -gravity_m_s2 * std::cos(inclination_rad), gravity_m_s2 * std::sin(inclination_rad)};
}
Vec3 FrameOptions::e_up() const {
  return {0.0, std::cos(inclination_rad), -std::sin(inclination_rad)};
}

namespace {

// Below this many particles a parallel region costs more than it saves (fork and join take
// microseconds); results do not depend on it, since no loop reduces floating point.
constexpr std::size_t kParallelMin = 512;

// The force pass's chunks of particles (System::compute_forces): a number fixed by the particle
// count alone, so that results do not depend on the number of threads, and large enough for
// the threads to share the work evenly when one runs slower (this machine's two vCPUs often
// differ by a third). Pairs across chunks cost a little more (they go through a list).
std::size_t force_chunks(std::size_t n) {
  return std::clamp<std::size_t>(n / 2048, 1, 16);
}

std::uint64_t pair_key(std::int64_t a, std::int64_t b) {
  return (static_cast<std::uint64_t>(a) << 32) ^ static_cast<std::uint64_t>(b);
}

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

// The mass of a pair's relative motion: a fixed partner has infinite mass, so the reduced mass
// is the mobile particle's.
double pair_mass(const Species& a, const Species& b) {
  const double ma = a.mass(), mb = b.mass();
  return a.fixed ? mb : b.fixed ? ma : ma * mb / (ma + mb);
}

// The shortest contact time of all pair types that can collide (eq. 3.8); inf if none can.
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

bool finite(Vec3 v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

}  // namespace

// A cell grid over the particles: periodic axes exactly tile their period, the others span
// the particles' bounding box. Cells are at least the list cutoff wide.
struct CellGrid {
  std::array<int, 3> n{1, 1, 1};
  std::array<double, 3> lo{0, 0, 0};
  std::array<double, 3> size{1, 1, 1};
  std::array<bool, 3> periodic{false, false, false};

  int coord(int axis, double v) const {
    const int c = static_cast<int>(std::floor((v - lo[axis]) / size[axis]));
    return std::clamp(c, 0, n[axis] - 1);
  }
  std::size_t index(int cx, int cy, int cz) const {
    return (static_cast<std::size_t>(cz) * n[1] + cy) * n[0] + cx;
  }
  std::size_t count() const { return static_cast<std::size_t>(n[0]) * n[1] * n[2]; }
};

// The outcome of a sort by cell, for the Verlet-list build that follows it.
struct CellSort {
  CellGrid grid;
  std::vector<std::size_t> cell;          // each (sorted) particle's cell
  std::vector<std::uint32_t> start;       // cell c holds particles [start[c], start[c + 1])
  std::vector<std::uint32_t> new_of_old;  // the new index of each old one
};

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

System::System(SystemConfig config) : config_(std::move(config)) {
  if (const auto error = config_.validate()) throw FieldUserError(*error);
  const int S = species_count(), W = wall_count();
  for (int s = 0; s < S; ++s) {
    const Species& sp = config_.species[s];
    radius_.push_back(sp.radius());
    fixed_.push_back(sp.fixed ? 1 : 0);
    inv_mass_.push_back(sp.fixed ? 0.0 : 1.0 / sp.mass());
    inv_inertia_.push_back(sp.fixed ? 0.0 : 1.0 / sp.inertia());
    max_radius_ = std::max(max_radius_, sp.radius());
  }
  min_contact_time_ = shortest_contact_time(config_);
  coeff_pp_.resize(static_cast<std::size_t>(S) * S);
  for (int a = 0; a < S; ++a) {
    for (int b = 0; b < S; ++b) {
      if (fixed_[a] && fixed_[b]) continue;  // fixed particles never interact with each other
      const double m = pair_mass(config_.species[a], config_.species[b]);
      coeff_pp_[a * S + b] = pair_coefficients(config_.pair_pp[a * S + b], m);
    }
  }
  for (const PairCoefficients& c : coeff_pp_) pp_columns_.push_back(c);
  coeff_pw_.resize(static_cast<std::size_t>(S) * W);
  for (int s = 0; s < S; ++s) {
    for (int w = 0; w < W; ++w) {
      coeff_pw_[s * W + w] =
          pair_coefficients(config_.pair_pw[s * W + w], config_.species[s].mass());
    }
  }
  for (int w = 0; w < W; ++w) {  // by wall, then species: one wall's batch reads a stretch
    for (int s = 0; s < S; ++s) pw_columns_.push_back(coeff_pw_[s * W + w]);
  }
  // The near list's skin. A quarter of the Verlet skin: on the peer case (bench/) the near list
  // is then half the Verlet list, rebuilt every 70 steps; a third to a sixth run as fast.
  near_skin_ = config_.skin_m / 4.0;
  for (auto& p : config_.planes) {  // normalise the geometry once
    p.normal = (1.0 / norm(p.normal)) * p.normal;
    p.axis1 = p.axis1 - dot(p.axis1, p.normal) * p.normal;
    p.axis1 = (1.0 / norm(p.axis1)) * p.axis1;
  }
}

std::int64_t System::index_of(std::int64_t id) const {
  refresh_index();
  const auto it = index_of_id_.find(id);
  return it == index_of_id_.end() ? -1 : static_cast<std::int64_t>(it->second);
}

// The map from ids to indices is rebuilt when asked for, not at every sort by cell (where it
// took as long as the sort).
void System::refresh_index() const {
  if (!index_stale_) return;
  index_of_id_.clear();
  index_of_id_.reserve(p_.size());
  for (std::size_t i = 0; i < p_.size(); ++i) {
    index_of_id_[p_.id[i]] = static_cast<std::uint32_t>(i);
  }
  index_stale_ = false;
}

void System::reindex() {
  refresh_particle_constants();
  index_stale_ = true;
}

void System::add_particles(const std::vector<ParticleInit>& particles) {
  if (particles.empty()) return;
  hold_springs_by_id();
  refresh_index();  // for the test of unique ids
  const std::size_t W = config_.wall_count();
  for (const ParticleInit& q : particles) {
    if (q.species < 0 || q.species >= species_count()) {
      throw UserError("species index " + std::to_string(q.species) + " does not exist",
                      "particle " + std::to_string(q.id));
    }
    p_.x.push_back(q.position.x);
    p_.y.push_back(q.position.y);
    p_.z.push_back(q.position.z);
    const bool fixed = fixed_[q.species] != 0;
    p_.vx.push_back(fixed ? 0.0 : q.velocity.x);
    p_.vy.push_back(fixed ? 0.0 : q.velocity.y);
    p_.vz.push_back(fixed ? 0.0 : q.velocity.z);
    p_.wx.push_back(fixed ? 0.0 : q.angular_velocity.x);
    p_.wy.push_back(fixed ? 0.0 : q.angular_velocity.y);
    p_.wz.push_back(fixed ? 0.0 : q.angular_velocity.z);
    for (auto* f : {&p_.fx, &p_.fy, &p_.fz, &p_.tx, &p_.ty, &p_.tz}) f->push_back(0.0);
    if (q.id < 0 || q.id > 0xffffffffLL) {  // springs are keyed by two ids in 64 bits
      throw UserError("particle id " + std::to_string(q.id) + " is outside [0, 2^32)", "particles");
    }
    if (index_of_id_.contains(q.id)) {
      throw UserError("particle id " + std::to_string(q.id) + " is used twice", "particles");
    }
    index_of_id_[q.id] = static_cast<std::uint32_t>(p_.size());
    p_.species.push_back(q.species);
    p_.id.push_back(q.id);
    for (std::size_t w = 0; w < W; ++w) p_.wall_spring.push_back({});
  }
  refresh_particle_constants();
  list_valid_ = false;
}

// Before particles are added or removed, the springs of the list go to carried_ by id pair:
// indices are about to change, and the next rebuild puts them back.
void System::hold_springs_by_id() {
  if (!list_valid_) return;  // they are in carried_ already
  carried_.clear();
  for (const PairSpring& s : pair_springs()) {
    carried_[pair_key(s.id_a, s.id_b)] = s.spring;
    carried_[pair_key(s.id_b, s.id_a)] = -s.spring;
  }
  list_valid_ = false;
}

void System::remove_particles(const std::vector<std::int64_t>& ids) {
  if (ids.empty()) return;
  hold_springs_by_id();
  std::vector<std::int64_t> sorted = ids;
  std::sort(sorted.begin(), sorted.end());
  const std::size_t W = config_.wall_count();
  std::size_t out = 0;
  for (std::size_t i = 0; i < p_.size(); ++i) {
    if (std::binary_search(sorted.begin(), sorted.end(), p_.id[i])) continue;
    for (auto* v : {&p_.x, &p_.y, &p_.z, &p_.vx, &p_.vy, &p_.vz, &p_.wx, &p_.wy, &p_.wz, &p_.fx,
                    &p_.fy, &p_.fz, &p_.tx, &p_.ty, &p_.tz}) {
      (*v)[out] = (*v)[i];
    }
    p_.species[out] = p_.species[i];
    p_.id[out] = p_.id[i];
    for (std::size_t w = 0; w < W; ++w) p_.wall_spring[out * W + w] = p_.wall_spring[i * W + w];
    ++out;
  }
  for (auto* v : {&p_.x, &p_.y, &p_.z, &p_.vx, &p_.vy, &p_.vz, &p_.wx, &p_.wy, &p_.wz, &p_.fx,
                  &p_.fy, &p_.fz, &p_.tx, &p_.ty, &p_.tz}) {
    v->resize(out);
  }
  p_.species.resize(out);
  p_.id.resize(out);
  p_.wall_spring.resize(out * W);
  list_valid_ = false;  // springs of survivors are in carried_
  reindex();
}

double System::kinetic_energy() const {
  double e = 0.0;
  for (std::size_t i = 0; i < p_.size(); ++i) {
    const int s = p_.species[i];
    if (fixed_[s]) continue;
    const Species& sp = config_.species[s];
    e += 0.5 * sp.mass() * (p_.vx[i] * p_.vx[i] + p_.vy[i] * p_.vy[i] + p_.vz[i] * p_.vz[i]);
    e += 0.5 * sp.inertia() * (p_.wx[i] * p_.wx[i] + p_.wy[i] * p_.wy[i] + p_.wz[i] * p_.wz[i]);
  }
  return e;
}

namespace {

// The arrays and constants of one integrator pass (System::advance), as plain pointers so
// that the loop vectorises.
struct AdvancePass {
  double *x, *y, *z, *vx, *vy, *vz, *wx, *wy, *wz;
  double *fx, *fy, *fz, *tx, *ty, *tz;            // zeroed once used for the next step's pass
  const double *inv_mass, *inv_inertia, *mobile;  // per particle: 1/m, 1/I, 0 if fixed else 1
  double inv_mass0, inv_inertia0, mobile0;        // the same when all particles are alike
  const double *x0, *y0, *z0;                     // positions at the last list rebuild
  double h, dt, gx, gy, gz;
  double kx, ky, kz, axis_z, omega2;  // e_up, the axis' z and Ω²
  double cv, sv, cw, sw;              // cos, sin of −Ω·dt and −Ω·dt/2
  bool rotating;
  std::array<double, 3> lo, hi, length;  // periodic axes: length 0 if not periodic
};

inline void rotate(double& x, double& y, double& z, double kx, double ky, double kz, double c,
                   double s) {
  // Rodrigues: c·v + s·(k × v) + (1 − c)(k·v)·k
  const double kv = (1.0 - c) * (kx * x + ky * y + kz * z);
  const double rx = c * x + s * (ky * z - kz * y) + kv * kx;
  const double ry = c * y + s * (kz * x - kx * z) + kv * ky;
  const double rz = c * z + s * (kx * y - ky * x) + kv * kz;
  x = rx;
  y = ry;
  z = rz;
}

inline double wrap(double c, double lo, double hi, double length) {
  if (length == 0.0 || (c >= lo && c < hi)) return c;
  return c - length * std::floor((c - lo) / length);
}

// One pass over particles [lo, hi) (memory traffic, not arithmetic, bounds it): the second half
// kick of the previous step (kFinish), the first half kick and drift of the next (kStart), the
// periodic wrap and the Verlet-skin check (kCheck). Fixed particles have 1/m = 1/I = 0 and no
// gravity (mobile = 0), and rest at zero velocity, so they need no branch.
//   second half:  v ← R(−Ω·dt)·v, ω ← R(−Ω·dt/2)·ω, then v += dt/2·a, ω += dt/2·α
//   first half:   v += dt/2·a, ω += dt/2·α, then v ← R(−Ω·dt)·v, ω ← R(−Ω·dt/2)·ω
// with a = F/m + g + Ω²(r − (r·e)e) (eq. 3.15) and α = T/I. Returns the largest squared
// displacement since the last list rebuild (kCheck). With kStart the forces and torques are zeroed
// once read, ready for the next force pass (their cache lines are here now). kUniform: one species
// for all.
template <bool kFinish, bool kStart, bool kCheck, bool kUniform, bool kRotating>
double advance_pass(const AdvancePass& pass, std::size_t lo, std::size_t hi) {
  // A local copy: the stores through its pointers cannot alias it, so GCC keeps its fields in
  // registers and vectorises the loop.
  const AdvancePass c = pass;
  double *x = c.x, *y = c.y, *z = c.z, *vx = c.vx, *vy = c.vy, *vz = c.vz;
  double *wx = c.wx, *wy = c.wy, *wz = c.wz;
  const double h = c.h, dt = c.dt;
  double moved2 = 0.0;
#pragma omp simd reduction(max : moved2)
  for (std::size_t i = lo; i < hi; ++i) {
    const double im = kUniform ? c.inv_mass0 : c.inv_mass[i];
    const double ii = kUniform ? c.inv_inertia0 : c.inv_inertia[i];
    const double mob = kUniform ? c.mobile0 : c.mobile[i];
    double ax = mob * c.gx + c.fx[i] * im, ay = mob * c.gy + c.fy[i] * im,
           az = mob * c.gz + c.fz[i] * im;
    if (kRotating) {  // centrifugal: Ω²(r − (r·e)e), r from the axis
      const double rx = x[i], ry = y[i], rz = z[i] - c.axis_z;
      const double re = rx * c.kx + ry * c.ky + rz * c.kz;
      ax += mob * (c.omega2 * (rx - re * c.kx));
      ay += mob * (c.omega2 * (ry - re * c.ky));
      az += mob * (c.omega2 * (rz - re * c.kz));
    }
    const double alx = c.tx[i] * ii, aly = c.ty[i] * ii, alz = c.tz[i] * ii;
    double ux = vx[i], uy = vy[i], uz = vz[i], ox = wx[i], oy = wy[i], oz = wz[i];
    if (kFinish) {
      if (kRotating) {
        rotate(ux, uy, uz, c.kx, c.ky, c.kz, c.cv, c.sv);
        rotate(ox, oy, oz, c.kx, c.ky, c.kz, c.cw, c.sw);
      }
      ux += h * ax;
      uy += h * ay;
      uz += h * az;
      ox += h * alx;
      oy += h * aly;
      oz += h * alz;
    }
    if (kStart) {
      ux += h * ax;
      uy += h * ay;
      uz += h * az;
      ox += h * alx;
      oy += h * aly;
      oz += h * alz;
      if (kRotating) {
        rotate(ux, uy, uz, c.kx, c.ky, c.kz, c.cv, c.sv);
        rotate(ox, oy, oz, c.kx, c.ky, c.kz, c.cw, c.sw);
      }
      const double px = wrap(x[i] + dt * ux, c.lo[0], c.hi[0], c.length[0]);
      const double py = wrap(y[i] + dt * uy, c.lo[1], c.hi[1], c.length[1]);
      const double pz = wrap(z[i] + dt * uz, c.lo[2], c.hi[2], c.length[2]);
      x[i] = px;
      y[i] = py;
      z[i] = pz;
      if (kCheck) {
        // A periodic wrap moves a particle by a box length without it having travelled.
        const double dx = min_image(c.length[0], px - c.x0[i]);
        const double dy = min_image(c.length[1], py - c.y0[i]);
        const double dz = min_image(c.length[2], pz - c.z0[i]);
        moved2 = std::max(moved2, dx * dx + dy * dy + dz * dz);
      }
    }
    vx[i] = ux;
    vy[i] = uy;
    vz[i] = uz;
    wx[i] = ox;
    wy[i] = oy;
    wz[i] = oz;
    if (kStart) c.fx[i] = c.fy[i] = c.fz[i] = c.tx[i] = c.ty[i] = c.tz[i] = 0.0;
  }
  return moved2;
}

template <bool kFinish, bool kStart, bool kCheck, bool kUniform, bool kRotating>
double advance_parallel(const AdvancePass& c, const std::vector<std::size_t>& bounds) {
  double moved2 = 0.0;
  // Each thread the particles of its chunks in the force pass: their data stay in its caches.
  const int threads = static_cast<int>(bounds.size()) - 1;
#pragma omp parallel num_threads(threads) reduction(max : moved2)
  {
    const auto t = static_cast<std::size_t>(omp_get_thread_num());
    moved2 =
        advance_pass<kFinish, kStart, kCheck, kUniform, kRotating>(c, bounds[t], bounds[t + 1]);
  }
  return moved2;
}

template <bool kFinish, bool kStart, bool kCheck>
double advance_all(const AdvancePass& c, const std::vector<std::size_t>& bounds, bool uniform) {
  if (c.rotating) {
    return uniform ? advance_parallel<kFinish, kStart, kCheck, true, true>(c, bounds)
                   : advance_parallel<kFinish, kStart, kCheck, false, true>(c, bounds);
  }
  return uniform ? advance_parallel<kFinish, kStart, kCheck, true, false>(c, bounds)
                 : advance_parallel<kFinish, kStart, kCheck, false, false>(c, bounds);
}

}  // namespace

void System::refresh_particle_constants() {
  const std::size_t n = p_.size();
  p_inv_mass_.resize(n);
  p_inv_inertia_.resize(n);
  p_mobile_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const int s = p_.species[i];
    p_inv_mass_[i] = inv_mass_[s];
    p_inv_inertia_[i] = inv_inertia_[s];
    p_mobile_[i] = fixed_[s] ? 0.0 : 1.0;
  }
}

// The integrator pass of each step (see advance_pass); returns the largest squared displacement
// since the last list rebuild (0 without start_next).
double System::advance(bool finish_previous, bool start_next) {
  AdvancePass c{};
  c.x = p_.x.data();
  c.y = p_.y.data();
  c.z = p_.z.data();
  c.vx = p_.vx.data();
  c.vy = p_.vy.data();
  c.vz = p_.vz.data();
  c.wx = p_.wx.data();
  c.wy = p_.wy.data();
  c.wz = p_.wz.data();
  c.fx = p_.fx.data();
  c.fy = p_.fy.data();
  c.fz = p_.fz.data();
  c.tx = p_.tx.data();
  c.ty = p_.ty.data();
  c.tz = p_.tz.data();
  c.inv_mass = p_inv_mass_.data();
  c.inv_inertia = p_inv_inertia_.data();
  c.mobile = p_mobile_.data();
  const bool uniform = species_count() == 1;
  c.inv_mass0 = inv_mass_[0];
  c.inv_inertia0 = inv_inertia_[0];
  c.mobile0 = fixed_[0] ? 0.0 : 1.0;
  c.x0 = x0_.data();
  c.y0 = y0_.data();
  c.z0 = z0_.data();
  c.h = 0.5 * config_.dt_s;
  c.dt = config_.dt_s;
  const Vec3 g = config_.frame.gravity(), k = config_.frame.e_up();
  c.gx = g.x;
  c.gy = g.y;
  c.gz = g.z;
  c.kx = k.x;
  c.ky = k.y;
  c.kz = k.z;
  c.axis_z = config_.frame.z_axis_m;
  const double omega = config_.frame.omega_rad_s;
  c.omega2 = omega * omega;
  c.rotating = omega != 0.0;
  c.cv = std::cos(-omega * c.dt);
  c.sv = std::sin(-omega * c.dt);
  c.cw = std::cos(-omega * c.h);
  c.sw = std::sin(-omega * c.h);
  for (int a = 0; a < 3; ++a) {
    const PeriodicAxis& pa = config_.periodic[a];
    c.lo[a] = pa.lo;
    c.hi[a] = pa.hi;
    c.length[a] = pa.enabled ? pa.length() : 0.0;
  }
  reset_split();
  const std::vector<std::size_t>& bounds = thread_bounds();
  CHUTELAB_ASSERT(!start_next || list_valid_);  // run() rebuilds first
  if (!start_next) return advance_all<true, false, false>(c, bounds, uniform);
  return finish_previous ? advance_all<true, true, true>(c, bounds, uniform)
                         : advance_all<false, true, true>(c, bounds, uniform);
}

// The work split between threads: thread t takes the force chunks [first[t], first[t + 1]),
// contiguous so that each thread keeps its particles (and their cache lines) step after step.
void System::reset_split() {
  const int threads = p_.size() > kParallelMin ? omp_get_max_threads() : 1;
  const std::size_t chunks = force_chunks(p_.size());
  if (split_.first.size() == static_cast<std::size_t>(threads) + 1 &&
      split_.first.back() == chunks) {
    return;
  }
  const auto T = static_cast<std::size_t>(std::min<std::size_t>(threads, chunks));
  split_.first.resize(T + 1);
  for (std::size_t t = 0; t <= T; ++t) split_.first[t] = chunks * t / T;
  split_.seconds.assign(T, 0.0);
  split_.last.assign(T, 0.0);
  split_.bounds.resize(T + 1);
}

// Each thread's first particle, and n (kept in split_: no allocation per step).
const std::vector<std::size_t>& System::thread_bounds() {
  const std::size_t chunks = split_.first.back(), n = p_.size();
  for (std::size_t t = 0; t < split_.bounds.size(); ++t) {
    split_.bounds[t] = n * split_.first[t] / chunks;
  }
  return split_.bounds;
}

// After a force pass: a thread that took longer than its neighbour by more than one and a half
// of its chunks gives that neighbour a chunk. The times are smoothed over steps, and the split
// changes no result (forces are summed by chunk), only who computes what. This machine's two
// vCPUs often run a third apart, and an even split left the fast one waiting.
void System::balance_split() {
  const std::vector<double>& seconds = split_.last;
  constexpr double kSmoothing = 0.2;
  for (std::size_t t = 0; t < seconds.size(); ++t) {
    split_.seconds[t] += kSmoothing * (seconds[t] - split_.seconds[t]);
  }
  for (std::size_t t = 0; t + 1 < seconds.size(); ++t) {
    const std::size_t a = split_.first[t + 1] - split_.first[t];
    const std::size_t b = split_.first[t + 2] - split_.first[t + 1];
    const double ta = split_.seconds[t], tb = split_.seconds[t + 1];
    if (a > 1 && ta - tb > 1.5 * ta / static_cast<double>(a)) {
      --split_.first[t + 1];
    } else if (b > 1 && tb - ta > 1.5 * tb / static_cast<double>(b)) {
      ++split_.first[t + 1];
    }
  }
}

std::vector<System::PairSpring> System::pair_springs() const {
  std::vector<PairSpring> out;
  const auto nonzero = [](const Vec3& v) { return v.x != 0.0 || v.y != 0.0 || v.z != 0.0; };
  if (!list_valid_) {
    for (const auto& [key, spring] : carried_) {
      const auto a = static_cast<std::int64_t>(key >> 32);
      const auto b = static_cast<std::int64_t>(key & 0xffffffffu);
      if (a < b && nonzero(spring)) out.push_back({a, b, spring});
    }
  } else {
    // Every spring of a contact is in the near list, each pair once, at its lower index.
    for (std::size_t e = 0; e < near_owner_.size(); ++e) {
      const std::uint32_t i = near_owner_[e], j = near_partner_[e];
      const Vec3 spring = near_spring(e);
      if (!nonzero(spring)) continue;
      if (p_.id[i] < p_.id[j]) {
        out.push_back({p_.id[i], p_.id[j], spring});
      } else {
        out.push_back({p_.id[j], p_.id[i], -spring});
      }
    }
  }
  std::sort(out.begin(), out.end(), [](const PairSpring& a, const PairSpring& b) {
    return a.id_a != b.id_a ? a.id_a < b.id_a : a.id_b < b.id_b;
  });
  return out;
}

double System::elastic_energy() const {
  double e = 0.0;
  const int S = species_count(), W = wall_count();
  const std::array<double, 3> period = pair_select(nullptr, nullptr, 0.0).period;
  for (std::size_t k = 0; list_valid_ && k < near_owner_.size(); ++k) {
    const std::uint32_t i = near_owner_[k], j = near_partner_[k];  // each pair once
    const int si = p_.species[i], sj = p_.species[j];
    const double dx = min_image(period[0], p_.x[j] - p_.x[i]),
                 dy = min_image(period[1], p_.y[j] - p_.y[i]),
                 dz = min_image(period[2], p_.z[j] - p_.z[i]);
    const double overlap = radius_[si] + radius_[sj] - std::sqrt(dx * dx + dy * dy + dz * dz);
    if (overlap <= 0.0) continue;
    const PairCoefficients& c = coeff_pp_[si * S + sj];
    const Vec3 spring = near_spring(k);
    e += 0.5 * c.kn * overlap * overlap + 0.5 * c.kt * dot(spring, spring);
  }
  for (std::size_t i = 0; i < p_.size(); ++i) {
    const int si = p_.species[i];
    if (fixed_[si]) continue;
    const Vec3 r{p_.x[i], p_.y[i], p_.z[i]};
    for (int w = 0; w < W; ++w) {
      double overlap = 0.0;
      if (w < static_cast<int>(config_.planes.size())) {
        const PlaneWall& pw = config_.planes[w];
        const double dn = dot(r - pw.point, pw.normal);
        if (dn < radius_[si] && dn > -radius_[si]) overlap = radius_[si] - dn;
      } else {
        const HalfCylinderWall& cw = config_.cylinders[w - config_.planes.size()];
        const double rho = std::hypot(r.x, r.y - cw.radius_m);
        if (r.y <= cw.radius_m) overlap = std::max(0.0, rho + radius_[si] - cw.radius_m);
      }
      if (overlap <= 0.0) continue;
      const PairCoefficients& c = coeff_pw_[si * W + w];
      const Vec3& sp = p_.wall_spring[i * W + w];
      e += 0.5 * c.kn * overlap * overlap + 0.5 * c.kt * dot(sp, sp);
    }
  }
  return e;
}

void System::prepare_checkpoint() {
  rebuild();
}

void System::restore(ParticleData particles, double time, std::uint64_t steps,
                     const std::vector<PairSpring>& springs) {
  CHUTELAB_ASSERT(particles.wall_spring.size() == particles.size() * config_.wall_count());
  p_ = std::move(particles);
  reindex();
  (void)time;  // time is steps·dt; the stored value is for people reading the file
  time_ = static_cast<double>(steps) * config_.dt_s;
  counters_.steps = steps;
  carried_.clear();
  for (const PairSpring& s : springs) {
    carried_[pair_key(s.id_a, s.id_b)] = s.spring;
    carried_[pair_key(s.id_b, s.id_a)] = -s.spring;  // the exact negation, as in the run
  }
  list_valid_ = false;
  forces_valid_ = true;  // the stored forces are those of the checkpointed step
}

void System::rebuild() {
  // Springs of the old near list by old particle index; after the sort they are put into the
  // new one through the permutation (a hash by ids is only needed when particles were added,
  // removed or restored, see carried_).
  struct OldSpring {
    std::uint32_t i, j;
    Vec3 spring;
  };
  std::vector<OldSpring> old;
  if (list_valid_) {
    for (std::size_t e = 0; e < near_owner_.size(); ++e) {
      const Vec3 s = near_spring(e);
      if (s.x != 0.0 || s.y != 0.0 || s.z != 0.0) {
        old.push_back({near_owner_[e], near_partner_[e], s});
      }
    }
    carried_.clear();
  }
  const CellSort sorted = sort_by_cell();
  const std::vector<std::uint32_t>& new_of_old = sorted.new_of_old;
  build_neighbor_list(sorted);
  build_near_list();
  // The new list holds each pair at its lower new index, either way round from the old one.
  // Each pair is once in the list: the loop writes distinct entries.
#pragma omp parallel for schedule(static) if (old.size() > kParallelMin)
  for (const OldSpring& o : old) {
    std::uint32_t a = new_of_old[o.i], b = new_of_old[o.j];
    Vec3 s = o.spring;
    if (a > b) {
      std::swap(a, b);
      s = -s;
    }
    const std::size_t e = find_near(a, b);
    if (e < near_owner_.size()) set_near_spring(e, s);  // always, for a touching pair
  }
  if (!carried_.empty()) {
    for (std::size_t e = 0; e < near_owner_.size(); ++e) {
      const auto it = carried_.find(pair_key(p_.id[near_owner_[e]], p_.id[near_partner_[e]]));
      if (it != carried_.end()) set_near_spring(e, it->second);
    }
  }
  carried_.clear();
  save_reference_positions();
  outer_travel_ = 0.0;
  list_valid_ = true;
  ++counters_.rebuilds;
}

// A new near list from the (still valid) Verlet list at the current positions. Both lists are
// ordered by (owner, partner), so the springs carry over in one merge; a pair that left the
// near list is apart, and its spring is zero.
void System::rebuild_near(double travelled) {
  // The old list goes to the scratch arrays (their capacity is kept: no allocation per build).
  near_owner_.swap(prev_owner_);
  near_partner_.swap(prev_partner_);
  near_sx_.swap(prev_sx_);
  near_sy_.swap(prev_sy_);
  near_sz_.swap(prev_sz_);
  build_near_list();
  const auto key = [](std::uint32_t owner, std::uint32_t partner) {
    return static_cast<std::uint64_t>(owner) << 32 | partner;
  };
  const std::size_t n = p_.size();
  const int threads = n > kParallelMin ? omp_get_max_threads() : 1;
#pragma omp parallel num_threads(threads)
  {
    // Each thread merges the entries of a range of owners.
    const auto t = static_cast<std::size_t>(omp_get_thread_num());
    const auto lo = static_cast<std::uint32_t>(n * t / threads);
    const auto hi = static_cast<std::uint32_t>(n * (t + 1) / threads);
    const auto first = [](const std::vector<std::uint32_t>& owners, std::uint32_t i) {
      return static_cast<std::size_t>(std::lower_bound(owners.begin(), owners.end(), i) -
                                      owners.begin());
    };
    std::size_t o = first(prev_owner_, lo);
    const std::size_t o_end = first(prev_owner_, hi), e_end = first(near_owner_, hi);
    for (std::size_t e = first(near_owner_, lo); e < e_end; ++e) {
      const std::uint64_t k = key(near_owner_[e], near_partner_[e]);
      while (o < o_end && key(prev_owner_[o], prev_partner_[o]) < k) ++o;
      if (o < o_end && key(prev_owner_[o], prev_partner_[o]) == k) {
        near_sx_[e] = prev_sx_[o];
        near_sy_[e] = prev_sy_[o];
        near_sz_[e] = prev_sz_[o];
      }
    }
  }
  save_reference_positions();
  outer_travel_ += travelled;
  ++counters_.near_rebuilds;
}

// The positions the next displacement check measures from.
void System::save_reference_positions() {
  const std::size_t n = p_.size();
  x0_.resize(n);
  y0_.resize(n);
  z0_.resize(n);
#pragma omp parallel for schedule(static) if (n > kParallelMin)
  for (std::size_t i = 0; i < n; ++i) {
    x0_[i] = p_.x[i];
    y0_[i] = p_.y[i];
    z0_[i] = p_.z[i];
  }
}

std::size_t System::find_near(std::uint32_t a, std::uint32_t b) const {
  const auto first = std::lower_bound(near_owner_.begin(), near_owner_.end(), a);
  for (auto it = first; it != near_owner_.end() && *it == a; ++it) {
    const auto e = static_cast<std::size_t>(it - near_owner_.begin());
    if (near_partner_[e] == b) return e;
  }
  return near_owner_.size();
}

void System::set_near_spring(std::size_t e, Vec3 s) {
  near_sx_[e] = s.x;
  near_sy_[e] = s.y;
  near_sz_[e] = s.z;
}

namespace {

CellGrid make_cell_grid(const ParticleData& p, const std::array<PeriodicAxis, 3>& periodic,
                        double cutoff) {
  CellGrid g;
  const std::vector<double>* coords[3] = {&p.x, &p.y, &p.z};
  for (int a = 0; a < 3; ++a) {
    g.periodic[a] = periodic[a].enabled;
    if (periodic[a].enabled) {
      g.lo[a] = periodic[a].lo;
      g.n[a] = std::max(1, static_cast<int>(std::floor(periodic[a].length() / cutoff)));
      g.size[a] = periodic[a].length() / g.n[a];
    } else if (!coords[a]->empty()) {
      const auto [mn, mx] = std::minmax_element(coords[a]->begin(), coords[a]->end());
      g.lo[a] = *mn;
      // Cap the cell count: a few particles far away must not allocate a huge grid.
      g.n[a] = std::clamp(static_cast<int>(std::floor((*mx - *mn) / cutoff)) + 1, 1, 4096);
      g.size[a] = std::max(cutoff, (*mx - *mn) / g.n[a] * (1.0 + 1e-12));
    }
  }
  // Cap the cells at a few per particle in all: particles spread along three open axes (a bed
  // blown apart) would otherwise ask for 4096³ cells. Wider cells only cost list-build time.
  const double cap = std::max(4096.0, 4.0 * static_cast<double>(p.size()));
  for (int round = 0; round < 8 && static_cast<double>(g.count()) > cap; ++round) {
    for (int a = 0; a < 3; ++a) {
      if (g.periodic[a] || g.n[a] == 1) continue;
      const int n = std::max(1, g.n[a] / 2);
      g.size[a] *= static_cast<double>(g.n[a]) / n;
      g.n[a] = n;
    }
  }
  return g;
}

}  // namespace

CellSort System::sort_by_cell() {
  const std::size_t n = p_.size();
  const double cutoff = 2.0 * max_radius_ + config_.skin_m;
  CellSort sorted;
  const CellGrid& g = sorted.grid = make_cell_grid(p_, config_.periodic, cutoff);
  std::vector<std::size_t> cell(n);
#pragma omp parallel for schedule(static) if (n > kParallelMin)
  for (std::size_t i = 0; i < n; ++i) {
    cell[i] = g.index(g.coord(0, p_.x[i]), g.coord(1, p_.y[i]), g.coord(2, p_.z[i]));
  }
  // Stable counting sort: the order depends only on positions and the previous order.
  std::vector<std::uint32_t>& start = sorted.start;
  start.assign(g.count() + 1, 0);
  for (std::size_t i = 0; i < n; ++i) ++start[cell[i] + 1];
  std::partial_sum(start.begin(), start.end(), start.begin());
  std::vector<std::size_t> order(n);
  {
    std::vector<std::uint32_t> next(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < n; ++i) order[next[cell[i]]++] = i;
  }
  const auto permute = [&](auto& v) {
    auto copy = v;
    for (std::size_t k = 0; k < n; ++k) v[k] = copy[order[k]];
  };
  std::vector<double>* fields[] = {&p_.x,  &p_.y,  &p_.z,  &p_.vx, &p_.vy, &p_.vz, &p_.wx, &p_.wy,
                                   &p_.wz, &p_.fx, &p_.fy, &p_.fz, &p_.tx, &p_.ty, &p_.tz};
  const std::size_t W = config_.wall_count();
  constexpr int kFields = 15;
  // One array per iteration, in parallel: the permutation is most of the sort's time.
#pragma omp parallel for schedule(dynamic) if (n > kParallelMin)
  for (int f = 0; f < kFields + 3; ++f) {
    if (f < kFields) {
      permute(*fields[f]);
    } else if (f == kFields) {
      permute(p_.species);
    } else if (f == kFields + 1) {
      permute(p_.id);
    } else if (W > 0) {
      const auto copy = p_.wall_spring;
      for (std::size_t k = 0; k < n; ++k) {
        for (std::size_t w = 0; w < W; ++w) p_.wall_spring[k * W + w] = copy[order[k] * W + w];
      }
    }
  }
  reindex();
  sorted.cell.resize(n);
  sorted.new_of_old.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    sorted.cell[k] = cell[order[k]];
    sorted.new_of_old[order[k]] = static_cast<std::uint32_t>(k);
  }
  return sorted;
}

// The Verlet list of the particles just sorted: each cell is a range of indices.
void System::build_neighbor_list(const CellSort& sorted) {
  const std::size_t n = p_.size();
  const double cutoff = 2.0 * max_radius_ + config_.skin_m;
  const CellGrid& g = sorted.grid;
  const std::vector<std::uint32_t>& cell_start = sorted.start;
  const std::vector<std::size_t>& cell = sorted.cell;
  // Neighbouring cells of a cell, wrapped and without duplicates (a periodic axis of two cells
  // reaches the same cell both ways), in ascending index order so that partners come out
  // sorted: each axis' coordinates ascending, combined z-major like the index.
  const auto neighbour_cells = [&](std::size_t c, std::size_t* out) {
    const int at[3] = {static_cast<int>(c % g.n[0]), static_cast<int>((c / g.n[0]) % g.n[1]),
                       static_cast<int>(c / (static_cast<std::size_t>(g.n[0]) * g.n[1]))};
    int coords[3][3], counts[3];
    for (int a = 0; a < 3; ++a) {
      int m = 0;
      for (int d = -1; d <= 1; ++d) {
        int q = at[a] + d;
        if (q < 0 || q >= g.n[a]) {
          if (!g.periodic[a]) continue;
          q = (q + g.n[a]) % g.n[a];
        }
        if (std::find(coords[a], coords[a] + m, q) == coords[a] + m) coords[a][m++] = q;
      }
      for (int u = 1; u < m; ++u) {  // at most three: insertion sort (std::sort trips GCC 12's
        for (int v = u; v > 0 && coords[a][v - 1] > coords[a][v]; --v) {  // -Warray-bounds)
          std::swap(coords[a][v - 1], coords[a][v]);
        }
      }
      counts[a] = m;
    }
    int count = 0;
    for (int iz = 0; iz < counts[2]; ++iz) {
      for (int iy = 0; iy < counts[1]; ++iy) {
        for (int ix = 0; ix < counts[0]; ++ix) {
          out[count++] = g.index(coords[0][ix], coords[1][iy], coords[2][iz]);
        }
      }
    }
    return count;
  };
  // One pass in parallel: each thread collects the partners of a contiguous range of particles,
  // which then go into the list in order.
  const PairSelect select = pair_select(nullptr, nullptr, cutoff);
  const int threads = n > kParallelMin ? omp_get_max_threads() : 1;
  nbr_offset_.assign(n + 1, 0);
#pragma omp parallel num_threads(threads)
  {
    const auto t = static_cast<std::size_t>(omp_get_thread_num());
    const std::size_t lo = n * t / threads, hi = n * (t + 1) / threads;
    // The thread's own vector, not one of a shared array: their headers would share a cache
    // line, written at every resize (that made two threads slower than one).
    std::vector<std::uint32_t> mine;
    mine.reserve((hi - lo) * 8);
    // Particles are sorted by cell: the neighbour cells of the last particle's cell are
    // mostly those of this one.
    std::size_t cells[27];
    std::size_t cells_of = std::numeric_limits<std::size_t>::max();
    int nc = 0;
    for (std::size_t i = lo; i < hi; ++i) {
      const bool fixed_i = fixed_[p_.species[i]] != 0;
      if (cell[i] != cells_of) {
        cells_of = cell[i];
        nc = neighbour_cells(cells_of, cells);
      }
      const std::size_t before = mine.size();
      // Half list: the pair belongs to its lower index, so cells sorted before this particle's
      // are skipped whole.
      std::uint32_t from[27], to[27];
      int ranges = 0;
      std::size_t room = kSelectPadding;
      for (int c = 0; c < nc; ++c) {
        from[ranges] = std::max(cell_start[cells[c]], static_cast<std::uint32_t>(i + 1));
        to[ranges] = cell_start[cells[c] + 1];
        if (from[ranges] >= to[ranges]) continue;
        room += to[ranges] - from[ranges];
        ++ranges;
      }
      mine.resize(before + room);
      std::size_t m =
          select_in_ranges(select, from, to, ranges, p_.x[i], p_.y[i], p_.z[i], &mine[before]);
      if (fixed_i) {  // fixed particles never interact with each other
        const auto first = mine.begin() + static_cast<std::ptrdiff_t>(before);
        m = static_cast<std::size_t>(
            std::remove_if(first, first + static_cast<std::ptrdiff_t>(m),
                           [&](std::uint32_t j) { return fixed_[p_.species[j]] != 0; }) -
            first);
      }
      mine.resize(before + m);
      nbr_offset_[i + 1] = static_cast<std::uint32_t>(mine.size() - before);
    }
#pragma omp barrier
#pragma omp single
    {
      std::partial_sum(nbr_offset_.begin(), nbr_offset_.end(), nbr_offset_.begin());
      nbr_index_.resize(nbr_offset_[n]);
      nbr_owner_.resize(nbr_offset_[n]);
    }
    std::copy(mine.begin(), mine.end(), nbr_index_.begin() + nbr_offset_[lo]);
    for (std::size_t i = lo; i < hi; ++i) {
      std::fill(nbr_owner_.begin() + nbr_offset_[i], nbr_owner_.begin() + nbr_offset_[i + 1],
                static_cast<std::uint32_t>(i));
    }
  }
}

PairSelect System::pair_select(const std::uint32_t* owner, const std::uint32_t* partner,
                               double cut) const {
  PairSelect s;
  s.x = p_.x.data();
  s.y = p_.y.data();
  s.z = p_.z.data();
  s.count = p_.size();
  s.owner = owner;
  s.partner = partner;
  for (int a = 0; a < 3; ++a) {
    s.period[a] = config_.periodic[a].enabled ? config_.periodic[a].length() : 0.0;
  }
  s.cut2 = cut * cut;
  return s;
}

// The near list: the Verlet list's pairs within 2·r_max + near skin now, in list order, with
// zero springs. Built in parallel over the threads' ranges of owners, each a vector select.
void System::build_near_list() {
  const std::size_t n = p_.size();
  const int threads = n > kParallelMin ? omp_get_max_threads() : 1;
  const PairSelect select =
      pair_select(nbr_owner_.data(), nbr_index_.data(), 2.0 * max_radius_ + near_skin_);
  std::vector<std::vector<std::uint32_t>> found(static_cast<std::size_t>(threads));
  std::vector<std::size_t> start(static_cast<std::size_t>(threads) + 1, 0);
#pragma omp parallel num_threads(threads)
  {
    const auto t = static_cast<std::size_t>(omp_get_thread_num());
    const std::size_t k0 = nbr_offset_[n * t / threads], k1 = nbr_offset_[n * (t + 1) / threads];
    std::vector<std::uint32_t>& mine = found[t];
    mine.resize(k1 - k0 + kSelectPadding);
    mine.resize(select_pairs(select, k0, k1, mine.data()));
    start[t + 1] = mine.size();
#pragma omp barrier
#pragma omp single
    {
      std::partial_sum(start.begin(), start.end(), start.begin());
      for (auto* v : {&near_owner_, &near_partner_}) v->resize(start.back());
      for (auto* v : {&near_sx_, &near_sy_, &near_sz_}) v->resize(start.back());
    }
    for (std::size_t q = 0; q < mine.size(); ++q) {
      const std::size_t e = start[t] + q;
      near_owner_[e] = nbr_owner_[mine[q]];
      near_partner_[e] = nbr_index_[mine[q]];
      near_sx_[e] = near_sy_[e] = near_sz_[e] = 0.0;
    }
  }
}

void System::compute_forces(bool zeroed) {
  const std::size_t n = p_.size();
  const double dt = config_.dt_s;
  reset_split();
  const int threads = static_cast<int>(split_.first.size()) - 1;
  const std::size_t chunks = split_.first.back();
  foreign_.resize(chunks);
  batches_.resize(static_cast<std::size_t>(threads));
  wall_batches_.resize(static_cast<std::size_t>(threads));
  const ParticleMotion motion{p_.species.data(), p_.vx.data(), p_.vy.data(), p_.vz.data(),
                              p_.wx.data(),      p_.wy.data(), p_.wz.data()};
  const CoefficientTable table = pp_columns_.table(species_count(), radius_.data());
  const PairScan scan{pair_select(near_owner_.data(), near_partner_.data(), 2.0 * max_radius_),
                      near_sx_.data(), near_sy_.data(), near_sz_.data()};
  std::uint64_t contacts = 0;
  // The cell-sorted particles are cut into a fixed number of chunks (force_chunks), shared out
  // between the threads by balance_split. A chunk owns its particles and the entries they own.
  // A pair's force goes to both partners; a partner outside the owner's chunk gets it through
  // the chunk's `foreign` list, applied after the loop in chunk order: no races, no atomics, and
  // one order of summation whatever the number of threads. The list is scanned for candidates
  // in batches (pair_scan.hpp), their forces computed together by the vectorised kernel
  // (contact_batch.hpp), then applied in list order.
#pragma omp parallel num_threads(threads) reduction(+ : contacts)
  {
    const auto t = static_cast<std::size_t>(omp_get_thread_num());
    const double start = omp_get_wtime();
    ContactBatch& batch = batches_[t];
    for (std::size_t chunk = split_.first[t]; chunk < split_.first[t + 1]; ++chunk) {
      const std::size_t lo = n * chunk / chunks, hi = n * (chunk + 1) / chunks;
      std::vector<ForeignForce>& foreign = foreign_[chunk].forces;
      foreign.clear();
      for (std::size_t i = lo; !zeroed && i < hi; ++i) {
        p_.fx[i] = p_.fy[i] = p_.fz[i] = p_.tx[i] = p_.ty[i] = p_.tz[i] = 0.0;
      }
      // This chunk's stretch of the near list: the entries its particles own.
      const auto begin_of = [&](std::size_t i) {
        return static_cast<std::size_t>(std::lower_bound(near_owner_.begin(), near_owner_.end(),
                                                         static_cast<std::uint32_t>(i)) -
                                        near_owner_.begin());
      };
      const std::size_t end = begin_of(hi);
      for (std::size_t k = begin_of(lo); k < end;) {
        batch.size = 0;
        k = scan_pairs(scan, k, end, batch);
        contacts += static_cast<std::uint64_t>(evaluate_contact_batch(batch, motion, table, dt));
        for (int q = 0; q < batch.size; ++q) {
          const std::uint32_t i = batch.i[q], j = batch.j[q], e = batch.k[q];
          near_sx_[e] = batch.sx[q];
          near_sy_[e] = batch.sy[q];
          near_sz_[e] = batch.sz[q];
          p_.fx[i] += batch.fx[q];
          p_.fy[i] += batch.fy[q];
          p_.fz[i] += batch.fz[q];
          p_.tx[i] += batch.tax[q];
          p_.ty[i] += batch.tay[q];
          p_.tz[i] += batch.taz[q];
          if (j >= lo && j < hi) {
            p_.fx[j] -= batch.fx[q];
            p_.fy[j] -= batch.fy[q];
            p_.fz[j] -= batch.fz[q];
            p_.tx[j] += batch.tbx[q];
            p_.ty[j] += batch.tby[q];
            p_.tz[j] += batch.tbz[q];
          } else {
            foreign.push_back({j, Vec3{-batch.fx[q], -batch.fy[q], -batch.fz[q]},
                               Vec3{batch.tbx[q], batch.tby[q], batch.tbz[q]}});
          }
        }
      }
      add_wall_forces(lo, hi, wall_batches_[t]);
    }
    split_.last[t] = omp_get_wtime() - start;
#pragma omp barrier
    // The forces on partners in other chunks, in chunk order (the summation order is fixed);
    // each thread applies those on its own particles, whose cache lines it holds.
    const std::size_t mine_lo = n * split_.first[t] / chunks;
    const std::size_t mine_hi = n * split_.first[t + 1] / chunks;
    for (const ForeignForces& list : foreign_) {
      for (const ForeignForce& ff : list.forces) {
        if (ff.index < mine_lo || ff.index >= mine_hi) continue;
        p_.fx[ff.index] += ff.force.x;
        p_.fy[ff.index] += ff.force.y;
        p_.fz[ff.index] += ff.force.z;
        p_.tx[ff.index] += ff.torque.x;
        p_.ty[ff.index] += ff.torque.y;
        p_.tz[ff.index] += ff.torque.z;
      }
    }
  }
  balance_split();
  counters_.contacts = contacts;
}

// Particle–wall contacts of particles [lo, hi): the wall is fixed in the frame and of infinite
// mass (§3.2). One pass per wall finds the touching particles (few touch a wall), whose forces
// the vectorised kernel computes in batches.
void System::add_wall_forces(std::size_t lo, std::size_t hi, WallBatch& batch) {
  const double dt = config_.dt_s;
  const int S = species_count(), W = wall_count();
  const int planes = static_cast<int>(config_.planes.size());
  const double* x = p_.x.data();
  const double* y = p_.y.data();
  const double* z = p_.z.data();
  const std::int32_t* species = p_.species.data();
  const double* radius = radius_.data();
  const std::uint8_t* fixed = fixed_.data();
  Vec3* springs = p_.wall_spring.data();
  const ParticleMotion motion{p_.species.data(), p_.vx.data(), p_.vy.data(), p_.vz.data(),
                              p_.wx.data(),      p_.wy.data(), p_.wz.data()};
  for (int w = 0; w < W; ++w) {
    const CoefficientTable table = pw_columns_.table(S, radius, static_cast<std::size_t>(w) * S);
    const auto flush = [&] {
      evaluate_wall_batch(batch, motion, table, dt);
      for (int q = 0; q < batch.size; ++q) {
        const std::uint32_t i = batch.i[q];
        springs[i * W + w] = Vec3{batch.sx[q], batch.sy[q], batch.sz[q]};
        p_.fx[i] += batch.fx[q];
        p_.fy[i] += batch.fy[q];
        p_.fz[i] += batch.fz[q];
        p_.tx[i] += batch.tx[q];
        p_.ty[i] += batch.ty[q];
        p_.tz[i] += batch.tz[q];
      }
      batch.size = 0;
    };
    const auto queue = [&](std::size_t i, Vec3 n, double overlap) {
      const int q = batch.size++;
      const Vec3& sp = springs[i * W + w];
      batch.i[q] = static_cast<std::uint32_t>(i);
      batch.nx[q] = n.x;
      batch.ny[q] = n.y;
      batch.nz[q] = n.z;
      batch.overlap[q] = overlap;
      batch.sx[q] = sp.x;
      batch.sy[q] = sp.y;
      batch.sz[q] = sp.z;
      if (batch.size == WallBatch::kCapacity) flush();
    };
    // A contact that has ended takes its history with it (most springs are zero already, and
    // reading them is cheaper than storing).
    const auto release = [&](std::size_t i) {
      Vec3& sp = springs[i * W + w];
      if (sp.x != 0.0 || sp.y != 0.0 || sp.z != 0.0) sp = Vec3{};
    };
    batch.size = 0;
    if (w < planes) {
      const PlaneWall& pw = config_.planes[w];
      const Vec3 pt = pw.point, nrm = pw.normal, a1 = pw.axis1, a2 = cross(pw.normal, pw.axis1);
      const double h1 = pw.half_length1, h2 = pw.half_length2;
      const bool bounded = std::isfinite(h1) || std::isfinite(h2);
      for (std::size_t i = lo; i < hi; ++i) {
        const double ri = radius[species[i]];
        const Vec3 rel{x[i] - pt.x, y[i] - pt.y, z[i] - pt.z};
        const double dn = dot(rel, nrm);
        bool touching = dn < ri && dn > -ri && !fixed[species[i]];
        if (touching && bounded) {
          touching = std::abs(dot(rel, a1)) <= h1 && std::abs(dot(rel, a2)) <= h2;
        }
        if (touching) {
          queue(i, -nrm, ri - dn);
        } else {
          release(i);
        }
      }
    } else {
      const HalfCylinderWall& cw = config_.cylinders[w - planes];
      for (std::size_t i = lo; i < hi; ++i) {
        const double ri = radius[species[i]];
        const Vec3 radial{x[i], y[i] - cw.radius_m, 0.0};
        const double rho = norm(radial);
        if (z[i] >= cw.z_min && z[i] <= cw.z_max && y[i] <= cw.radius_m && rho + ri > cw.radius_m &&
            rho > 0.0 && !fixed[species[i]]) {
          queue(i, (1.0 / rho) * radial, rho + ri - cw.radius_m);
        } else {
          release(i);
        }
      }
    }
    flush();
  }
}

void System::run(std::uint64_t steps) {
  if (steps == 0) return;
  // A restored state rebuilds here, from the positions it was checkpointed with, as the
  // unbroken run did in prepare_checkpoint(): the two continue identically.
  if (!list_valid_) rebuild();
  if (!forces_valid_) {
    compute_forces(/*zeroed=*/false);
    forces_valid_ = true;
  }
  const double half_skin = 0.5 * config_.skin_m, half_near = 0.5 * near_skin_;
  for (std::uint64_t s = 0; s < steps; ++s) {
    const double moved = std::sqrt(advance(/*finish_previous=*/s > 0, /*start_next=*/true));
    if (s > 0) {
      ++counters_.steps;
      time_ = static_cast<double>(counters_.steps) * config_.dt_s;  // no drift from summing dt
    }
    // No particle has moved more than outer_travel_ + moved since the Verlet list was built
    // (the largest move of each near-list interval, summed), nor more than `moved` since the
    // near list was.
    if (outer_travel_ + moved > half_skin) {
      rebuild();
    } else if (moved > half_near) {
      rebuild_near(moved);
    }
    compute_forces(/*zeroed=*/true);  // by advance
  }
  advance(/*finish_previous=*/true, /*start_next=*/false);
  ++counters_.steps;
  time_ = static_cast<double>(counters_.steps) * config_.dt_s;
}

}  // namespace chutelab::dem
