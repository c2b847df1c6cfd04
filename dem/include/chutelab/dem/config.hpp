#pragma once
// What a DEM system is made of (§3.2): species, walls fixed in the chute frame, contact
// parameters, periodic axes, the rotating frame and the time step. Plain values; the engine's
// parts (system.hpp) are built from them, and validate() names the first wrong field.

#include <array>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "chutelab/core/field_error.hpp"
#include "chutelab/dem/contact.hpp"

namespace chutelab::dem {

struct Species {
  std::string name;
  double diameter_m = 0.003;
  double density_kg_m3 = 2550.0;
  bool fixed = false;  // fixed particles form rough bases: walls of infinite mass
  double radius() const { return 0.5 * diameter_m; }
  double volume() const;
  double mass() const { return density_kg_m3 * volume(); }
  double inertia() const { return 0.4 * mass() * radius() * radius(); }  // solid sphere
};

// A plane wall, one-sided: particles stay on the side its normal points to; a two-sided one (a
// thin divider) keeps each particle on the side it is on. With finite half extents it is a
// rectangle centred on `point` spanned by axis1 and normal × axis1.
struct PlaneWall {
  std::string name;
  Vec3 point;
  Vec3 normal{0.0, 1.0, 0.0};
  Vec3 axis1{0.0, 0.0, 1.0};
  double half_length1 = std::numeric_limits<double>::infinity();
  double half_length2 = std::numeric_limits<double>::infinity();
  bool two_sided = false;
};

// The inside of a semi-cylindrical chute: axis along z through (0, radius), so its lowest line
// is y = 0 on the centreline (DESIGN.md), from z_min to z_max. Only the lower half (y ≤ radius)
// is wall.
struct HalfCylinderWall {
  std::string name;
  double radius_m = 0.04;
  double z_min = -std::numeric_limits<double>::infinity();
  double z_max = std::numeric_limits<double>::infinity();
};

// Periodic boundaries per axis over [lo, hi).
struct PeriodicAxis {
  bool enabled = false;
  double lo = 0.0;
  double hi = 0.0;
  double length() const { return hi - lo; }
};

struct FrameOptions {
  double inclination_rad = 0.0;  // φ: gravity g·(0, −cos φ, sin φ)
  double omega_rad_s = 0.0;  // Ω about e_up = (0, cos φ, −sin φ), > 0 counter-clockwise from above
  double z_axis_m = 0.0;  // where the rotation axis crosses the base centreline
  double gravity_m_s2 = 9.81;

  Vec3 gravity() const;
  Vec3 e_up() const;
};

struct SystemConfig {
  std::vector<Species> species;
  std::vector<PlaneWall> planes;
  std::vector<HalfCylinderWall> cylinders;
  // Contact parameters: particle–particle [a·S + b] (symmetric), particle–wall [s·W + w] with
  // walls numbered planes first, then cylinders.
  std::vector<ContactParameters> pair_pp;
  std::vector<ContactParameters> pair_pw;
  std::array<PeriodicAxis, 3> periodic;
  FrameOptions frame;
  double dt_s = 2.5e-6;
  double skin_m = 0.0006;  // Verlet skin: rebuild when a particle moved half of it

  std::size_t wall_count() const { return planes.size() + cylinders.size(); }

  // The first field that is wrong, by its own name ("species[glass].density_kg_m3",
  // "contact[glass,glass].kn", "dt_s"), with its value and the rule: finite values, ranges, the
  // time step below tc/20 (eq. 3.8), periodic lengths of at least two cells, wall geometry.
  std::optional<FieldError> validate() const;
};

// Every physical setting of a configuration, one "field = value" line each, in a fixed order:
// recorded in checkpoints, so that a restart with other physics is refused by name.
std::string describe_physics(const SystemConfig& config);

// The mass of a pair's relative motion: a fixed partner has infinite mass, so the reduced mass
// is the mobile particle's.
double pair_mass(const Species& a, const Species& b);

// The shortest contact time of all pair types that can collide (eq. 3.8); inf if none can.
double shortest_contact_time(const SystemConfig& config);

}  // namespace chutelab::dem
