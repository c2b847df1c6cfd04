#include "chutelab/dem/case.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <limits>
#include <numbers>
#include <sstream>

#include "chutelab/core/error.hpp"
#include "chutelab/core/field_error.hpp"
#include "chutelab/dem/walls.hpp"

namespace chutelab::dem {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// The case key of each SystemConfig field, for the engine's own checks.
constexpr FieldInput kCaseKeys[] = {
    {"species", "species"},
    {"species.diameter_m", "species.diameter"},
    {"species.density_kg_m3", "species.density"},
    {"contact", "contact"},
    {"contact.kn", "contact.kn"},
    {"contact.en", "contact.en"},
    {"contact.et", "contact.et"},
    {"contact.mu", "contact.mu"},
    {"contact.mu_r", "contact.mu_r"},
    {"wall_contact", "wall_contact"},
    {"wall_contact.kn", "wall_contact.kn"},
    {"wall_contact.en", "wall_contact.en"},
    {"wall_contact.et", "wall_contact.et"},
    {"wall_contact.mu", "wall_contact.mu"},
    {"wall_contact.mu_r", "wall_contact.mu_r"},
    {"dt_s", "dem.dt"},
    {"skin_m", "dem.skin"},
    {"periodic", "periodic"},
    {"planes.point", "wall.point"},
    {"planes.normal", "wall.normal"},
    {"planes.axis1", "wall.axis1"},
    {"planes.half_lengths", "wall.half_lengths"},
    {"cylinders.radius_m", "wall.radius"},
    {"cylinders.z_range", "wall.z_range"},
    {"frame.inclination_rad", "frame.inclination_deg"},
    {"frame.omega_rad_s", "frame.omega_rpm"},
    {"frame.z_axis_m", "frame.z_axis"},
    {"frame.gravity_m_s2", "frame.gravity"},
    {"chute.length_m", "chute.length"},
    {"chute.width_m", "chute.width"},
    {"chute.diameter_m", "chute.diameter"},
    {"chute.side_height_m", "chute.side_height"},
    {"inflow.mass_rate_kg_s", "inflow.mass_rate"},
    {"inflow.sluice_height_m", "inflow.sluice_height"},
    {"inflow.sluice_length_m", "inflow.sluice_length"},
    {"inflow.species", "inflow.feed"},
    {"inflow.fractions", "inflow.feed.fraction"},
    {"inflow.lattice_gap", "inflow.lattice_gap"},
};

// A library's field error as the case key's one-line error.
[[noreturn]] void throw_case_field_error(const FieldError& error, const std::string& where) {
  const std::string key(input_for_field(error.field, kCaseKeys).value_or(error.field));
  const bool indexed = error.field.find('[') != std::string::npos;
  throw UserError(
      "key '" + key + "'" + (indexed ? " of " + error.field : "") + ": " + error.problem, where);
}

Vec3 vec3(const CaseSection& s, std::string_view key, Vec3 fallback,
          const Range& range = Range::any()) {
  if (!s.has(key)) {
    s.numbers(key, {});
    return fallback;
  }
  const std::vector<double> v = s.numbers(key, {}, range);
  if (v.size() != 3) {
    throw UserError("key '" + s.key_path(key) + "' must be an array of 3 numbers, not " +
                        std::to_string(v.size()),
                    s.location(key));
  }
  return {v[0], v[1], v[2]};
}

int species_index(const std::vector<Species>& species, const std::string& name,
                  const std::string& where) {
  for (std::size_t s = 0; s < species.size(); ++s) {
    if (species[s].name == name) return static_cast<int>(s);
  }
  std::string known;
  for (const auto& s : species) known += (known.empty() ? "" : ", ") + s.name;
  throw UserError("unknown species '" + name + "' (species are: " + known + ")", where);
}

ContactParameters contact_parameters(const CaseSection& s) {
  ContactParameters c;
  c.kn = s.number("kn", Range::positive());
  c.en = s.number("en", Range{0.0, 1.0, false, true});
  c.et = s.number("et", Range{0.0, 1.0, false, true});
  c.mu = s.number("mu", Range::non_negative());
  c.mu_r = s.number("mu_r", 0.0, Range::non_negative());
  return c;
}

void read_species(const CaseSection& root, DemCase& out) {
  for (const CaseSection& s : root.sections("species")) {
    Species sp;
    sp.name = s.string("name");
    sp.diameter_m = s.number("diameter", Range::positive());
    sp.density_kg_m3 = s.number("density", Range::positive());
    sp.fixed = s.boolean("fixed", false);
    for (const Species& other : out.system.species) {
      if (other.name == sp.name)
        throw UserError("species '" + sp.name + "' is defined twice", s.location("name"));
    }
    out.system.species.push_back(sp);
  }
  if (out.system.species.empty()) {
    throw UserError("at least one [[species]] is needed", out.source);
  }
}

// [chute]: the thesis' chutes (chute.hpp), whose walls come before the [[wall]] sections.
void read_chute(const CaseSection& root, DemCase& out) {
  if (!root.has("chute")) return;
  const CaseSection s = root.section("chute");
  ChuteOptions c;
  c.shape = parse_enum<ChuteShape>(s.string("shape", "rectangular"), s.location("shape"));
  const bool rectangular = c.shape == ChuteShape::kRectangular;
  c.length_m = s.number("length", c.length_m, Range::positive());
  if (rectangular) {
    c.width_m = s.number("width", c.width_m, Range::positive());
  } else {
    c.diameter_m = s.number("diameter", c.diameter_m, Range::positive());
  }
  // The semi-cylinder's side walls stand above its axis; the rectangle's on the base.
  c.side_height_m =
      s.number("side_height", rectangular ? 0.045 : 0.5 * c.diameter_m, Range::positive());
  c.divider = s.boolean("divider", false);
  if (s.has("rough_species")) {
    c.rough_species =
        species_index(out.system.species, s.string("rough_species"), s.location("rough_species"));
    if (!out.system.species[static_cast<std::size_t>(c.rough_species)].fixed) {
      throw UserError("key '" + s.key_path("rough_species") +
                          "' must name a species with fixed = true (the beads stay put)",
                      s.location("rough_species"));
    }
  }
  c.rough_sides = s.boolean("rough_sides", false);
  c.rough_divider = s.boolean("rough_divider", false);
  if (c.rough_species < 0 && (c.rough_sides || c.rough_divider)) {
    throw UserError("rough_sides and rough_divider need the beads' species: rough_species",
                    s.location(c.rough_sides ? "rough_sides" : "rough_divider"));
  }
  if (c.rough_divider && !c.divider) {
    throw UserError("rough_divider needs divider = true", s.location("rough_divider"));
  }
  double max_d = 0.0;
  for (const Species& sp : out.system.species) max_d = std::max(max_d, sp.diameter_m);
  if (const auto e = validate(c, max_d)) throw_case_field_error(*e, s.location("length"));
  if (!(out.system.frame.gravity_m_s2 > 0.0)) {
    throw UserError("a chute needs gravity: frame.gravity must be > 0", s.location("shape"));
  }
  add_chute_walls(c, out.system);
  out.chute = c;
}

void read_walls(const CaseSection& root, DemCase& out) {
  std::vector<std::string> names;  // with the chute's
  for (const auto& p : out.system.planes) names.push_back(p.name);
  for (const auto& c : out.system.cylinders) names.push_back(c.name);
  for (const CaseSection& w : root.sections("wall")) {
    const std::string type = w.string("type", {"plane", "half_cylinder"});
    const std::string name = w.string("name");
    for (const auto& n : names) {
      if (n == name) throw UserError("wall '" + name + "' is defined twice", w.location("name"));
    }
    names.push_back(name);
    if (type == "plane") {
      PlaneWall p;
      p.name = name;
      p.point = vec3(w, "point", {0, 0, 0});
      p.normal = vec3(w, "normal", {0, 1, 0});
      p.axis1 = vec3(w, "axis1", {0, 0, 1});
      const std::vector<double> half = w.numbers("half_lengths", {kInf, kInf}, Range::positive());
      if (half.size() != 2)
        throw UserError("key '" + w.key_path("half_lengths") + "' must hold 2 numbers",
                        w.location("half_lengths"));
      p.half_length1 = half[0];
      p.half_length2 = half[1];
      p.two_sided = w.boolean("two_sided", false);
      if (!(norm(p.normal) > 0.0))
        throw UserError("key '" + w.key_path("normal") + "' must not be zero",
                        w.location("normal"));
      out.system.planes.push_back(p);
    } else {
      HalfCylinderWall c;
      c.name = name;
      c.radius_m = w.number("radius", Range::positive());
      const std::vector<double> z = w.numbers("z_range", {-kInf, kInf});
      if (z.size() != 2 || !(z[0] < z[1])) {
        throw UserError(
            "key '" + w.key_path("z_range") + "' must be [z_min, z_max] with z_min < z_max",
            w.location("z_range"));
      }
      c.z_min = z[0];
      c.z_max = z[1];
      out.system.cylinders.push_back(c);
    }
  }
}

// Walls are numbered planes first, then cylinders (SystemConfig::pair_pw).
std::vector<std::string> wall_names(const SystemConfig& c) {
  std::vector<std::string> names;
  for (const auto& p : c.planes) names.push_back(p.name);
  for (const auto& h : c.cylinders) names.push_back(h.name);
  return names;
}

void read_contacts(const CaseSection& root, DemCase& out) {
  SystemConfig& c = out.system;
  const std::size_t S = c.species.size(), W = c.wall_count();
  std::vector<int> have_pp(S * S, 0), have_pw(S * W, 0);
  c.pair_pp.assign(S * S, ContactParameters{});
  c.pair_pw.assign(S * W, ContactParameters{});
  // "*" stands for every species (or wall); a later entry overrides an earlier one.
  const auto indices = [&](const std::string& name, const std::string& where) {
    std::vector<int> out_idx;
    if (name == "*") {
      for (std::size_t s = 0; s < S; ++s) out_idx.push_back(static_cast<int>(s));
    } else {
      out_idx.push_back(species_index(c.species, name, where));
    }
    return out_idx;
  };
  for (const CaseSection& e : root.sections("contact")) {
    const std::string a = e.string("species_a"), b = e.string("species_b");
    const ContactParameters p = contact_parameters(e);
    // 1: named by the entry that set it last; 2: set through "*".
    const int how = a == "*" || b == "*" ? 2 : 1;
    for (int i : indices(a, e.location("species_a"))) {
      for (int j : indices(b, e.location("species_b"))) {
        c.pair_pp[i * S + j] = c.pair_pp[j * S + i] = p;
        have_pp[i * S + j] = have_pp[j * S + i] = how;
      }
    }
  }
  const std::vector<std::string> walls = wall_names(c);
  for (const CaseSection& e : root.sections("wall_contact")) {
    const std::string sp = e.string("species"), wall = e.string("wall");
    const ContactParameters p = contact_parameters(e);
    std::vector<int> ws;
    for (std::size_t w = 0; w < W; ++w) {
      if (wall == "*" || walls[w] == wall) ws.push_back(static_cast<int>(w));
    }
    if (ws.empty()) throw UserError("unknown wall '" + wall + "'", e.location("wall"));
    for (int s : indices(sp, e.location("species"))) {
      for (int w : ws) {
        c.pair_pw[s * W + w] = p;
        have_pw[s * W + w] = 1;
      }
    }
  }
  // A rough chute's beads meet the flowing particles with the particle–particle law and the
  // smooth base's friction (§5.3: "made equal to friction between the smooth base and flowing
  // particles"), unless a [[contact]] names the pair.
  if (out.chute && out.chute->rough_species >= 0) {
    const auto rough = static_cast<std::size_t>(out.chute->rough_species);
    const auto base =
        static_cast<std::size_t>(std::find(walls.begin(), walls.end(), "base") - walls.begin());
    for (std::size_t i = 0; i < S; ++i) {
      if (c.species[i].fixed || have_pp[i * S + rough] == 1 || !have_pp[i * S + i] ||
          !have_pw[i * W + base]) {
        continue;
      }
      ContactParameters p = c.pair_pp[i * S + i];
      p.mu = c.pair_pw[i * W + base].mu;
      c.pair_pp[i * S + rough] = c.pair_pp[rough * S + i] = p;
      have_pp[i * S + rough] = have_pp[rough * S + i] = 1;
    }
  }
  for (std::size_t i = 0; i < S; ++i) {
    for (std::size_t j = i; j < S; ++j) {
      if (!have_pp[i * S + j] && !(c.species[i].fixed && c.species[j].fixed)) {
        throw UserError("no [[contact]] for species " + c.species[i].name + " and " +
                            c.species[j].name + " (species_a, species_b; \"*\" for all)",
                        out.source);
      }
    }
    for (std::size_t w = 0; w < W; ++w) {
      if (!have_pw[i * W + w]) {
        throw UserError("no [[wall_contact]] for species " + c.species[i].name + " and wall " +
                            walls[w] + " (\"*\" for all)",
                        out.source);
      }
    }
  }
}

void read_periodic(const CaseSection& root, DemCase& out) {
  const CaseSection p = root.section("periodic");
  const char* axes[3] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a) {
    if (!p.has(axes[a])) {
      p.numbers(axes[a], {});
      continue;
    }
    const std::vector<double> r = p.numbers(axes[a], {});
    if (r.size() != 2 || !(r[0] < r[1])) {
      throw UserError("key '" + p.key_path(axes[a]) + "' must be [lo, hi] with lo < hi",
                      p.location(axes[a]));
    }
    out.system.periodic[a] = {true, r[0], r[1]};
  }
}

void read_particles(const CaseSection& root, DemCase& out, const std::filesystem::path& base) {
  const auto& species = out.system.species;
  std::int64_t next_id = 0;
  const auto add = [&](ParticleInit p) {
    next_id = std::max(next_id, p.id + 1);
    out.particles.push_back(p);
  };
  const CaseSection files = root.section("particles");
  if (files.has("csv")) {
    std::filesystem::path csv = files.string("csv");
    if (csv.is_relative()) csv = base / csv;
    for (const auto& p : read_particle_csv(csv, species)) add(p);
  } else {
    files.string("csv", "");
  }
  for (const CaseSection& s : root.sections("particle")) {
    ParticleInit p;
    p.id = s.integer("id", Range{0, 4294967295.0, true, true});
    p.species = species_index(species, s.string("species"), s.location("species"));
    p.position = vec3(s, "position", {});
    p.velocity = vec3(s, "velocity", {});
    p.angular_velocity = vec3(s, "angular_velocity", {});
    add(p);
  }
  // Simple cubic lattices filling a box: the start of settling runs and benchmarks.
  for (const CaseSection& s : root.sections("lattice")) {
    const int sp = species_index(species, s.string("species"), s.location("species"));
    const std::vector<double> box = s.numbers("box", {});
    if (box.size() != 6 || !(box[0] < box[1] && box[2] < box[3] && box[4] < box[5])) {
      throw UserError(
          "key '" + s.key_path("box") + "' must be [x0, x1, y0, y1, z0, z1] with x0 < x1 …",
          s.location("box"));
    }
    const double a = s.number("spacing", Range::positive());
    if (a < species[sp].diameter_m) {
      throw UserError("key '" + s.key_path("spacing") + "' = " + format_number(a) +
                          " is below the diameter: lattice particles would overlap",
                      s.location("spacing"));
    }
    const Vec3 v = vec3(s, "velocity", {});
    const auto count = [&](double lo, double hi) { return std::floor((hi - lo) / a + 1e-9); };
    // Counted before anything is allocated: a box of 1 m at 1 µm spacing is 10^18 particles.
    const double total = count(box[0], box[1]) * count(box[2], box[3]) * count(box[4], box[5]);
    if (!(total + static_cast<double>(out.particles.size()) <=
          static_cast<double>(kMaxParticles))) {
      throw UserError("this lattice holds " + format_number(total) + " particles; at most " +
                          std::to_string(kMaxParticles) + " in all (about 1 kB of memory each)",
                      s.location("spacing"));
    }
    if (total < 1.0) {
      throw UserError("this lattice holds no particle: the box is smaller than the spacing",
                      s.location("box"));
    }
    const int nx = static_cast<int>(count(box[0], box[1]));
    const int ny = static_cast<int>(count(box[2], box[3]));
    const int nz = static_cast<int>(count(box[4], box[5]));
    for (int k = 0; k < nz; ++k) {
      for (int j = 0; j < ny; ++j) {
        for (int i = 0; i < nx; ++i) {
          add({next_id,
               sp,
               {box[0] + (i + 0.5) * a, box[2] + (j + 0.5) * a, box[4] + (k + 0.5) * a},
               v,
               {}});
        }
      }
    }
  }
}

// The next free particle id.
std::int64_t next_free_id(const std::vector<ParticleInit>& particles) {
  std::int64_t next = 0;
  for (const ParticleInit& p : particles) next = std::max(next, p.id + 1);
  return next;
}

// A rough chute's fixed beads join the initial particles.
void add_rough_beads(DemCase& out) {
  if (!out.chute || out.chute->rough_species < 0) return;
  const ChuteOptions& c = *out.chute;
  const double db = out.system.species[static_cast<std::size_t>(c.rough_species)].diameter_m;
  const std::vector<ParticleInit> beads =
      rough_wall_particles(c, c.rough_species, db, next_free_id(out.particles));
  if (beads.size() + out.particles.size() > kMaxParticles) {
    throw UserError("the rough chute needs " + std::to_string(beads.size()) + " beads; at most " +
                        std::to_string(kMaxParticles) + " particles in all",
                    out.source);
  }
  out.particles.insert(out.particles.end(), beads.begin(), beads.end());
}

// [inflow] with [[inflow.feed]] entries (species, fraction); one mobile species is fed whole
// without them.
void read_inflow(const CaseSection& root, DemCase& out) {
  if (!root.has("inflow")) return;
  const CaseSection s = root.section("inflow");
  if (!out.chute) throw UserError("[inflow] feeds a [chute]: the case has none", out.source);
  InflowOptions o;
  o.mass_rate_kg_s = s.number("mass_rate", o.mass_rate_kg_s, Range::positive());
  o.sluice_height_m = s.number("sluice_height", o.sluice_height_m, Range::positive());
  o.direction = parse_enum<SluiceDirection>(s.string("direction", "base"), s.location("direction"));
  o.sluice_length_m = s.number("sluice_length", o.sluice_length_m, Range::positive());
  o.basis =
      parse_enum<FractionBasis>(s.string("fractions_by", "number"), s.location("fractions_by"));
  o.seed = static_cast<std::uint64_t>(s.integer("seed", 1, Range::non_negative()));
  o.lattice_gap = s.number("lattice_gap", o.lattice_gap, Range::closed(0.0, 1.0));
  const auto& species = out.system.species;
  for (const CaseSection& f : s.sections("feed")) {
    const int sp = species_index(species, f.string("species"), f.location("species"));
    if (species[static_cast<std::size_t>(sp)].fixed) {
      throw UserError(
          "species '" + species[static_cast<std::size_t>(sp)].name + "' is fixed: it cannot be fed",
          f.location("species"));
    }
    if (std::find(o.species.begin(), o.species.end(), sp) != o.species.end()) {
      throw UserError("species '" + species[static_cast<std::size_t>(sp)].name +
                          "' is fed twice: one [[inflow.feed]] per species",
                      f.location("species"));
    }
    o.species.push_back(sp);
    o.fractions.push_back(f.number("fraction", Range::closed(0.0, 1.0)));
  }
  if (o.species.empty()) {
    for (std::size_t k = 0; k < species.size(); ++k) {
      if (!species[k].fixed) o.species.push_back(static_cast<int>(k));
    }
    if (o.species.size() != 1) {
      throw UserError("[inflow] needs [[inflow.feed]] entries (species, fraction): the case has " +
                          std::to_string(o.species.size()) + " mobile species",
                      out.source);
    }
    o.fractions = {1.0};
  }
  if (o.sluice_height_m > out.chute->top()) {
    throw UserError("key '" + s.key_path("sluice_height") +
                        "' = " + format_number(o.sluice_height_m) + " is above the side walls (" +
                        format_number(out.chute->top()) + " m)",
                    s.location("sluice_height"));
  }
  if (const auto e = validate(o)) throw_case_field_error(*e, s.location("mass_rate"));
  const InflowSlab slab = inflow_slab(o, *out.chute, out.system);
  if (slab.sites.empty()) {
    throw UserError("the sluice leaves no room for a particle (sluice_height, lattice_gap)",
                    s.location("sluice_height"));
  }
  if (slab.period_s < 10.0 * out.system.dt_s) {
    throw UserError("key '" + s.key_path("mass_rate") + "' = " + format_number(o.mass_rate_kg_s) +
                        " kg/s needs a slab every " + format_number(slab.period_s) +
                        " s, under ten steps: the sluice is too small for it (sluice_height)",
                    s.location("mass_rate"));
  }
  o.first_id = next_free_id(out.particles);
  out.inflow = o;
}

void read_outflow(const CaseSection& root, DemCase& out) {
  // A chute drains by default: particles past its end leave the system.
  if (!out.chute) {
    if (root.has("outflow")) {
      throw UserError("[outflow] drains a [chute]: the case has none", out.source);
    }
    return;
  }
  const CaseSection s = root.section("outflow");
  OutflowOptions o;
  o.interval_s = s.number("interval", o.interval_s, Range::positive());
  o.burden_depth_m = s.number("burden_depth", o.burden_depth_m, Range::positive());
  o.margin_m = s.number("margin", o.margin_m, Range::positive());
  if (o.interval_s < out.system.dt_s) {
    throw UserError("key '" + s.key_path("interval") + "' = " + format_number(o.interval_s) +
                        " s is shorter than a step (dem.dt)",
                    s.location("interval"));
  }
  out.outflow = o;
}

}  // namespace

std::vector<ParticleInit> read_particle_csv(const std::filesystem::path& path,
                                            const std::vector<Species>& species) {
  std::ifstream in(path);
  if (!in) throw UserError("cannot read particle file", path.string());
  std::string line;
  if (!std::getline(in, line) || line.rfind("id,species,x,y,z,vx,vy,vz,wx,wy,wz", 0) != 0) {
    throw UserError("first line must be the header id,species,x,y,z,vx,vy,vz,wx,wy,wz",
                    path.string());
  }
  std::vector<ParticleInit> out;
  for (int number = 2; std::getline(in, line); ++number) {
    if (line.empty()) continue;
    std::stringstream ss(line);
    std::string cell;
    std::vector<std::string> cells;
    while (std::getline(ss, cell, ',')) cells.push_back(cell);
    const std::string where = path.string() + ":" + std::to_string(number);
    if (cells.size() != 11)
      throw UserError("expected 11 columns, found " + std::to_string(cells.size()), where);
    double v[9];
    try {
      for (int k = 0; k < 9; ++k) {
        std::size_t used = 0;
        v[k] = std::stod(cells[2 + k], &used);
        if (used != cells[2 + k].size()) throw std::invalid_argument("trailing");
      }
      ParticleInit p;
      std::size_t used = 0;
      p.id = std::stoll(cells[0], &used);
      if (used != cells[0].size() || p.id < 0) throw std::invalid_argument("id");
      p.species = species_index(species, cells[1], where);
      p.position = {v[0], v[1], v[2]};
      p.velocity = {v[3], v[4], v[5]};
      p.angular_velocity = {v[6], v[7], v[8]};
      out.push_back(p);
    } catch (const std::logic_error&) {
      throw UserError("not a number in '" + line + "'", where);
    }
  }
  return out;
}

namespace {

// Minimum-image difference b − a along one axis (positions are inside the box, checked first).
double separation(double a, double b, const PeriodicAxis& axis) {
  return min_image(axis.enabled ? axis.length() : 0.0, b - a);
}

// Cells of at least the largest diameter in a dense grid (counting sort): along a periodic
// axis they tile the period, along the others the particles' extent, coarsened until there are
// at most a few cells per particle (a few particles far away must not make a huge grid).
struct OverlapGrid {
  std::array<double, 3> lo{}, size{};
  std::array<long long, 3> n{1, 1, 1};
  std::array<bool, 3> periodic{};
  long long coord(int a, double v) const {
    long long c = static_cast<long long>(std::floor((v - lo[a]) / size[a]));
    if (periodic[a]) return ((c % n[a]) + n[a]) % n[a];
    return std::clamp(c, 0LL, n[a] - 1);
  }
  // The distinct neighbour coordinates of c along axis a (a period of one or two cells
  // reaches the same cell from both sides).
  int neighbours(int a, long long c, long long out[3]) const {
    int k = 0;
    for (long long d = -1; d <= 1; ++d) {
      long long m = c + d;
      if (periodic[a]) {
        m = ((m % n[a]) + n[a]) % n[a];
      } else if (m < 0 || m >= n[a]) {
        continue;
      }
      if (std::find(out, out + k, m) == out + k) out[k++] = m;
    }
    return k;
  }
};

OverlapGrid overlap_grid(const std::vector<ParticleInit>& particles, double dmax,
                         const std::array<PeriodicAxis, 3>& periodic) {
  OverlapGrid g;
  for (int a = 0; a < 3; ++a) {
    g.size[a] = dmax;
    g.periodic[a] = periodic[a].enabled;
    if (periodic[a].enabled) {
      g.lo[a] = periodic[a].lo;
      g.n[a] = std::max(1LL, static_cast<long long>(periodic[a].length() / dmax));
      g.size[a] = periodic[a].length() / static_cast<double>(g.n[a]);
      continue;
    }
    double mn = std::numeric_limits<double>::infinity(), mx = -mn;
    for (const auto& p : particles) {
      const double v = a == 0 ? p.position.x : a == 1 ? p.position.y : p.position.z;
      mn = std::min(mn, v);
      mx = std::max(mx, v);
    }
    g.lo[a] = mn;
    g.n[a] = static_cast<long long>(std::min(1e6, std::floor((mx - mn) / dmax) + 1.0));
  }
  const double cap = std::max(1e6, 4.0 * static_cast<double>(particles.size()));
  while (static_cast<double>(g.n[0]) * static_cast<double>(g.n[1]) * static_cast<double>(g.n[2]) >
         cap) {
    bool coarsened = false;
    for (int a = 0; a < 3; ++a) {
      if (g.n[a] == 1) continue;
      // Half as many cells, each at least as wide: a period is still tiled exactly.
      const double extent = g.size[a] * static_cast<double>(g.n[a]);
      g.n[a] = (g.n[a] + 1) / 2;
      g.size[a] = g.periodic[a] ? extent / static_cast<double>(g.n[a]) : 2.0 * g.size[a];
      coarsened = true;
    }
    if (!coarsened) break;
  }
  return g;
}

}  // namespace

std::optional<Overlap> find_initial_overlap(const std::vector<ParticleInit>& particles,
                                            const std::vector<Species>& species,
                                            const std::array<PeriodicAxis, 3>& periodic) {
  if (particles.empty()) return std::nullopt;
  double dmax = 0.0;
  for (const auto& s : species) dmax = std::max(dmax, s.diameter_m);
  const OverlapGrid g = overlap_grid(particles, dmax, periodic);
  const auto flat = [&](long long x, long long y, long long z) {
    return static_cast<std::size_t>((z * g.n[1] + y) * g.n[0] + x);
  };
  // Particles sorted by cell: start[c] … start[c + 1] in `order`.
  const std::size_t cells = static_cast<std::size_t>(g.n[0] * g.n[1] * g.n[2]);
  std::vector<std::array<long long, 3>> coord(particles.size());
  std::vector<std::size_t> start(cells + 1, 0), order(particles.size());
  for (std::size_t i = 0; i < particles.size(); ++i) {
    const Vec3& p = particles[i].position;
    coord[i] = {g.coord(0, p.x), g.coord(1, p.y), g.coord(2, p.z)};
    ++start[flat(coord[i][0], coord[i][1], coord[i][2]) + 1];
  }
  for (std::size_t c = 0; c < cells; ++c) start[c + 1] += start[c];
  std::vector<std::size_t> fill(start.begin(), start.end() - 1);
  for (std::size_t i = 0; i < particles.size(); ++i) {
    order[fill[flat(coord[i][0], coord[i][1], coord[i][2])]++] = i;
  }
  for (std::size_t i = 0; i < particles.size(); ++i) {
    const double ri = species[particles[i].species].radius();
    long long nx[3], ny[3], nz[3];
    const int cx = g.neighbours(0, coord[i][0], nx), cy = g.neighbours(1, coord[i][1], ny),
              cz = g.neighbours(2, coord[i][2], nz);
    for (int kz = 0; kz < cz; ++kz) {
      for (int ky = 0; ky < cy; ++ky) {
        for (int kx = 0; kx < cx; ++kx) {
          const std::size_t c = flat(nx[kx], ny[ky], nz[kz]);
          for (std::size_t e = start[c]; e < start[c + 1]; ++e) {
            const std::size_t j = order[e];
            if (j <= i) continue;
            const Vec3 &pi = particles[i].position, &pj = particles[j].position;
            const Vec3 d{separation(pi.x, pj.x, periodic[0]), separation(pi.y, pj.y, periodic[1]),
                         separation(pi.z, pj.z, periodic[2])};
            const double rj = species[particles[j].species].radius();
            const double overlap = ri + rj - norm(d);
            if (overlap > 0.01 * std::min(ri, rj)) {
              return Overlap{particles[i].id, particles[j].id, overlap};  // lowest i first
            }
          }
        }
      }
    }
  }
  return std::nullopt;
}

std::optional<std::string> initial_state_problem(const std::vector<ParticleInit>& particles,
                                                 const SystemConfig& config) {
  if (particles.size() > kMaxParticles) {
    return std::to_string(particles.size()) + " particles: at most " +
           std::to_string(kMaxParticles) + " (about 1 kB of memory each)";
  }
  const auto id = [](const ParticleInit& p) { return "particle " + std::to_string(p.id) + ": "; };
  const auto finite = [](Vec3 v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
  };
  for (const ParticleInit& p : particles) {
    if (!finite(p.position) || std::abs(p.position.x) > kMaxCoordinate_m ||
        std::abs(p.position.y) > kMaxCoordinate_m || std::abs(p.position.z) > kMaxCoordinate_m) {
      return id(p) + "position must be finite and within " + format_number(kMaxCoordinate_m) +
             " m of the origin";
    }
    if (!finite(p.velocity) || norm(p.velocity) > kMaxSpeed_m_s) {
      return id(p) + "speed must be finite and at most " + format_number(kMaxSpeed_m_s) + " m/s";
    }
    if (!finite(p.angular_velocity) || norm(p.angular_velocity) > kMaxSpin_rad_s) {
      return id(p) + "angular velocity must be finite and at most " +
             format_number(kMaxSpin_rad_s) + " rad/s";
    }
    const double pos[3] = {p.position.x, p.position.y, p.position.z};
    for (int a = 0; a < 3; ++a) {
      const PeriodicAxis& axis = config.periodic[a];
      if (axis.enabled && !(pos[a] >= axis.lo && pos[a] < axis.hi)) {
        return id(p) + std::string(1, "xyz"[a]) + " = " + format_number(pos[a]) +
               " is outside the periodic box [" + format_number(axis.lo) + ", " +
               format_number(axis.hi) + ")";
      }
    }
    const Species& sp = config.species[p.species];
    if (sp.fixed) continue;  // a rough base may sit in its wall
    if (const auto w = wall_penetration(config, p.position, sp.radius())) {
      return id(p) + "is " + format_number(w->depth_m) + " m inside wall '" + w->wall +
             "' (allowed: 1 % of its radius)";
    }
  }
  if (const auto o = find_initial_overlap(particles, config.species, config.periodic)) {
    return "particles " + std::to_string(o->id_a) + " and " + std::to_string(o->id_b) +
           " overlap by " + format_number(o->overlap_m) +
           " m (allowed: 1 % of the smaller radius; periodic images count)";
  }
  return std::nullopt;
}

std::optional<WallPenetration> wall_penetration(const SystemConfig& config, Vec3 p, double r) {
  const double allowed = 0.01 * r;
  for (const PlaneWall& w : config.planes) {
    const PlaneGeometry g = plane_geometry(w);
    const Vec3 rel = p - g.point;
    double dn = dot(rel, g.normal);
    if (g.two_sided) dn = std::abs(dn);
    // A centre behind a one-sided wall counts too: the particle is outside the chute.
    const bool within = std::abs(dot(rel, g.axis1)) <= g.half_length1 &&
                        std::abs(dot(rel, g.axis2)) <= g.half_length2;
    if (within && r - dn > allowed) return WallPenetration{w.name, r - dn};
  }
  for (const HalfCylinderWall& c : config.cylinders) {
    if (p.z < c.z_min || p.z > c.z_max || p.y > c.radius_m) continue;
    const double rho = std::hypot(p.x, p.y - c.radius_m);
    if (rho + r - c.radius_m > allowed) return WallPenetration{c.name, rho + r - c.radius_m};
  }
  return std::nullopt;
}

DemCase parse_dem_case(const std::string& text, const std::string& source_name) {
  const CaseFile file = CaseFile::parse(text, source_name);
  DemCase out;
  out.text = text;
  out.source = source_name;
  const CaseSection root = file.root();
  const CaseSection dem = root.section("dem");
  out.system.dt_s = dem.number("dt", 2.5e-6, Range::positive());
  out.duration_s = dem.number("duration", 1.0, Range::positive());
  out.system.skin_m = dem.number("skin", 0.0006, Range::positive());
  const CaseSection frame = root.section("frame");
  out.system.frame.inclination_rad =
      frame.angle_deg("inclination_deg", 0.0, Range::closed(-90, 90));
  out.system.frame.omega_rad_s = frame.rate_rpm("omega_rpm", 0.0, Range::closed(-600, 600));
  out.system.frame.z_axis_m = frame.number("z_axis", 0.0);
  out.system.frame.gravity_m_s2 = frame.number("gravity", 9.81, Range::non_negative());
  const CaseSection output = root.section("output");
  out.output.snapshot_interval_s = output.number("snapshot_interval", 0.01, Range::positive());
  out.output.double_frame_dt_s =
      output.number("double_frame_dt", 0.0, Range::half_open(0.0, out.output.snapshot_interval_s));
  out.output.checkpoint_interval_s =
      output.number("checkpoint_interval", 0.0, Range::non_negative());
  read_species(root, out);
  read_chute(root, out);
  read_walls(root, out);
  read_contacts(root, out);
  read_periodic(root, out);
  const std::filesystem::path base = std::filesystem::path(source_name).parent_path();
  read_particles(root, out, base);
  add_rough_beads(out);
  read_inflow(root, out);
  read_outflow(root, out);
  file.reject_unknown_keys();
  // The engine's own checks (tc/20, periodic lengths, geometry), reported by the case's keys.
  if (const auto error = out.system.validate()) {
    throw_case_field_error(*error, error->field == "dt_s" ? dem.location("dt") : source_name);
  }
  if (const auto problem = initial_state_problem(out.particles, out.system)) {
    throw UserError("initial state: " + *problem, source_name);
  }
  for (const ParticleInit& p : out.particles) {
    const Species& sp = out.system.species[static_cast<std::size_t>(p.species)];
    if (!out.chute || sp.fixed) continue;
    if (const auto wall = chute_wall_crossed(*out.chute, p.position, sp.radius())) {
      throw UserError("initial state: particle " + std::to_string(p.id) +
                          " reaches into or through the chute's wall '" + *wall +
                          "' (the chute's inside: |x| < half width, z > 0, above the base)",
                      source_name);
    }
  }
  return out;
}

DemCase read_dem_case(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw UserError("no such file", path.string());
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_dem_case(ss.str(), path.string());
}

}  // namespace chutelab::dem
