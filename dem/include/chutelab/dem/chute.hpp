#pragma once
// The thesis' chutes as DEM walls, rough bases, a feed and a drain (§3.2, §4.4, §5.3, §6.2,
// §6.7). The chute frame is DESIGN.md's: z downstream from the inlet (z = 0), y up from the
// base (from the half cylinder's lowest line), x across, 0 on the centreline.
//
// - Walls (add_chute_walls): the base (a plane, or the half cylinder of §5.3 whose normal always
//   points to its axis), the side walls (above the half cylinder for the semi-cylindrical chute,
//   "keeping all particles inside the system", §5.3), an inlet wall at z = 0, and an optional
//   two-sided divider along the centre plane (§6.7). All end at the chute's length, so
//   particles past it fall freely. Names: base, left (+x), right (−x), inlet, divider.
// - A rough base (rough_wall_particles): fixed beads of diameter Db in square close packing
//   against the base, following the half cylinder, optionally on the side walls and both faces
//   of the divider (§5.3, Fig. 5.2; §6.7).
// - Inflow (§3.2 "Simulation settings"): a bcc lattice fills a sluice of a given height at the
//   inlet; one slab of the lattice (one cell deep) enters every T = a/v, where the speed v is
//   the one that carries the set mass rate: v = Q·a / (N_slab·m̄). Sluice parallel to the base
//   (ch. 3) or to gravity (ch. 4). Species assigned at random from the seed, by number or mass
//   fraction. Lattice sites that would overlap a particle by more than 1 % of d stay empty (the
//   run reports how many; none while the chute carries its feed away).
// - Outflow: particles past the chute's end, or fallen out of it over a side wall, are removed
//   and recorded (time, id, species, position, velocity), with where they land on a burden
//   surface H below the axis' crossing of the base (eq. 6.1–6.7).

#include <cstdint>
#include <string>
#include <vector>

#include "chutelab/core/enum_names.hpp"
#include "chutelab/dem/config.hpp"
#include "chutelab/dem/particle_data.hpp"
#include "chutelab/dem/system.hpp"

namespace chutelab::dem {

enum class ChuteShape { kRectangular, kSemiCylindrical };
enum class SluiceDirection { kAlongBase, kAlongGravity };
enum class FractionBasis { kNumber, kMass };

struct ChuteOptions {
  ChuteShape shape = ChuteShape::kRectangular;
  double length_m = 0.9;         // Table 3.1
  double width_m = 0.08;         // rectangular: between the side walls (Table 3.1)
  double side_height_m = 0.045;  // side walls: above the base, or above the half cylinder's axis
  double diameter_m = 0.14;      // semi-cylindrical (Table 5.1)
  bool divider = false;          // a two-sided wall at x = 0, as high as the side walls (§6.7)
  // Rough walls: fixed beads of this species (0: smooth).
  int rough_species = -1;
  bool rough_sides = false;    // beads on the side walls too
  bool rough_divider = false;  // and on both faces of the divider

  // Half the inner width at the top of the base: where the side walls stand.
  double half_width() const {
    return shape == ChuteShape::kRectangular ? 0.5 * width_m : 0.5 * diameter_m;
  }
  // The top of the side walls.
  double top() const { return side_wall_base() + side_height_m; }
  // The lowest y of the side walls (the half cylinder's axis for the semi-cylinder).
  double side_wall_base() const {
    return shape == ChuteShape::kRectangular ? 0.0 : 0.5 * diameter_m;
  }
};

// The first wrong field ("chute.width_m", ...), against the species' largest diameter.
std::optional<FieldError> validate(const ChuteOptions& chute, double max_diameter_m);

// The chute wall a sphere at p reaches into by more than 1 % of its radius, or through (its
// centre on the wrong side of a thin wall), if any: for the starting state, whose walls are
// two-sided and cannot tell inside from outside themselves.
std::optional<std::string> chute_wall_crossed(const ChuteOptions& chute, Vec3 p, double radius);

// Appends the chute's walls to the configuration, named as in the header; the contact
// parameters for them are the caller's (pair_pw is left to the case reader).
void add_chute_walls(const ChuteOptions& chute, SystemConfig& config);

// The fixed beads of a rough chute, diameter `diameter_m`, ids from first_id: rows of square
// close packing against the base (along the arc of the half cylinder), then the side walls and
// the divider's faces when asked, none overlapping another or reaching into a wall.
std::vector<ParticleInit> rough_wall_particles(const ChuteOptions& chute, int species,
                                               double diameter_m, std::int64_t first_id);

struct InflowOptions {
  double mass_rate_kg_s = 1.6;  // §3.2's text (Table 3.1 says 3.2; cases/ say which they use)
  double sluice_height_m = 0.045;
  SluiceDirection direction = SluiceDirection::kAlongBase;
  // Along gravity: the sluice's horizontal extent along the chute, from the inlet wall.
  double sluice_length_m = 0.045;
  std::vector<int> species;       // the species fed
  std::vector<double> fractions;  // one per species, summing to 1
  FractionBasis basis = FractionBasis::kNumber;
  std::uint64_t seed = 1;
  std::int64_t first_id = 0;  // ids from here on
  // Nearest bcc neighbours this fraction of d apart: the lattice settles as it enters, and at
  // 2 % the next slab overlapped the last in the ch. 3 base case (2584 of 9288 sites empty).
  double lattice_gap = 0.2;
};

// The first wrong field ("inflow.mass_rate_kg_s", ...).
std::optional<FieldError> validate(const InflowOptions& inflow);

// The lattice slab the sluice feeds, one bcc cell deep (chute frame; species drawn per slab).
struct InflowSlab {
  std::vector<Vec3> sites;
  Vec3 direction;       // of the slab's motion (unit)
  double spacing_m;     // the bcc cell a
  double mean_mass_kg;  // m̄ over the species fractions
  double speed_m_s;     // v = Q·a / (N·m̄)
  double period_s;      // T = a / v
};
// The slab of the sluice (a pure function of the options, for the operation and its tests).
InflowSlab inflow_slab(const InflowOptions& inflow, const ChuteOptions& chute,
                       const SystemConfig& config);

struct InflowState {
  std::uint64_t slabs = 0;     // inserted so far
  std::uint64_t inserted = 0;  // particles
  std::uint64_t skipped = 0;   // sites left empty
  double mass_kg = 0.0;
  std::int64_t next_id = 0;
};

class Inflow : public Operation {
 public:
  Inflow(InflowOptions options, const ChuteOptions& chute, const SystemConfig& config);
  StepPoint point() const override { return StepPoint::kBeforeStep; }
  std::uint64_t next_step(std::uint64_t now) const override;
  void apply(System& system) override;

  const InflowSlab& slab() const { return slab_; }
  const InflowState& state() const { return state_; }
  // A checkpoint's state at time t: the feed continues, its history from there.
  void restore(const InflowState& state, double t);
  // Fed mass over time: (t, cumulative kg) at each slab.
  const std::vector<std::pair<double, double>>& history() const { return history_; }

 private:
  InflowOptions o_;
  InflowSlab slab_;
  double dt_s_;
  std::vector<double> mass_;        // per species
  std::vector<double> cumulative_;  // number fractions, cumulative
  double max_radius_;
  InflowState state_;
  std::vector<std::pair<double, double>> history_;
};

struct OutflowOptions {
  double interval_s = 2.5e-4;   // between removals (100 steps of 2.5 µs)
  double burden_depth_m = 1.6;  // H of §6.2, below the axis' crossing of the base
  double margin_m = 0.05;       // beyond the side walls or below the base: fallen out
};

// Every setting of a chute's operations, one "field = value" line each, in a fixed order: a
// restart must have the checkpoint's (either may be null).
std::string describe_operations(const InflowOptions* inflow, const OutflowOptions* outflow);

struct ExitRecord {
  double time_s;
  std::int64_t id;
  std::int32_t species;
  Vec3 position, velocity;  // chute frame, when removed
  bool spilled;             // fell over a side wall rather than past the end
};

// Where a particle in free fall crosses the burden surface (§6.2), computed from its state in
// the co-rotating frame. Position relative to the axis' crossing of the base.
struct BurdenLanding {
  double fall_time_s;  // t_cr, eq. 6.6
  double radius_m;     // r_cr, eq. 6.7: distance from the rotation axis
};
BurdenLanding burden_landing(Vec3 position, Vec3 velocity, const FrameOptions& frame,
                             double depth_m);

class Outflow : public PeriodicOperation {
 public:
  Outflow(OutflowOptions options, const ChuteOptions& chute, const SystemConfig& config);
  StepPoint point() const override { return StepPoint::kAfterStep; }
  void apply(System& system) override;

  const std::vector<ExitRecord>& records() const { return records_; }
  double mass_kg() const { return mass_kg_; }
  // A checkpoint's drained mass at time t (the records of the run before it stay in its file).
  void restore(double mass_kg, double t);
  // Drained mass over time: (t, cumulative kg) at each removal.
  const std::vector<std::pair<double, double>>& history() const { return history_; }

 private:
  OutflowOptions o_;
  ChuteOptions chute_;
  std::vector<double> mass_;  // per species
  double mass_kg_ = 0.0;
  std::vector<ExitRecord> records_;
  std::vector<std::pair<double, double>> history_;
  std::vector<std::int64_t> leaving_;  // scratch
};

}  // namespace chutelab::dem

template <>
struct chutelab::EnumNames<chutelab::dem::ChuteShape> {
  static constexpr std::array<std::pair<chutelab::dem::ChuteShape, std::string_view>, 2> table{
      {{chutelab::dem::ChuteShape::kRectangular, "rectangular"},
       {chutelab::dem::ChuteShape::kSemiCylindrical, "semi_cylindrical"}}};
};
template <>
struct chutelab::EnumNames<chutelab::dem::SluiceDirection> {
  static constexpr std::array<std::pair<chutelab::dem::SluiceDirection, std::string_view>, 2> table{
      {{chutelab::dem::SluiceDirection::kAlongBase, "base"},
       {chutelab::dem::SluiceDirection::kAlongGravity, "gravity"}}};
};
template <>
struct chutelab::EnumNames<chutelab::dem::FractionBasis> {
  static constexpr std::array<std::pair<chutelab::dem::FractionBasis, std::string_view>, 2> table{
      {{chutelab::dem::FractionBasis::kNumber, "number"},
       {chutelab::dem::FractionBasis::kMass, "mass"}}};
};
