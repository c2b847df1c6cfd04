#pragma once
// The DEM system (§3.2) in the frame co-rotating with the chute (DESIGN.md "Chute frame"):
// particles as a structure of arrays with stable ids, walls fixed in the frame, linked cells
// with a Verlet list and a near list inside it, and the step of HOOMD's System::run as a fixed
// sequence of operations: first half kick and drift, lists, forces, second half kick.
//
// Integrator (documented in docs/dem.md): velocity Verlet with the Coriolis terms split off
// and applied as exact rotations (Strang splitting, like the Boris step):
//   v ← v + dt/2·a;  v ← R(−Ω·dt)·v;  x ← x + dt·v;  forces;  v ← R(−Ω·dt)·v;  v ← v + dt/2·a
// where R(θ) turns about e_up: the Coriolis acceleration −2Ω×v over dt/2 is exactly a rotation
// by −Ω·dt, which does no work. The Coriolis torque −I·Ω×ω (eq. 3.16) is the rotation of ω by
// −Ω·dt/2 per half step, which keeps the inertial angular momentum I(ω + Ω) exact.

#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "chutelab/core/field_error.hpp"
#include "chutelab/dem/contact.hpp"
#include "chutelab/dem/contact_batch.hpp"
#include "chutelab/dem/pair_scan.hpp"

namespace chutelab::dem {

struct CellSort;  // system.cpp: a sort by cell, for the Verlet-list build

struct Species {
  std::string name;
  double diameter_m = 0.003;
  double density_kg_m3 = 2550.0;
  bool fixed = false;  // fixed particles form rough bases: walls of infinite mass
  double radius() const { return 0.5 * diameter_m; }
  double mass() const;
  double inertia() const { return 0.4 * mass() * radius() * radius(); }  // solid sphere
};

// A plane wall, one-sided: particles stay on the side its normal points to. With finite half
// extents it is a rectangle centred on `point` spanned by axis1 and normal × axis1.
struct PlaneWall {
  std::string name;
  Vec3 point;
  Vec3 normal{0.0, 1.0, 0.0};
  Vec3 axis1{0.0, 0.0, 1.0};
  double half_length1 = std::numeric_limits<double>::infinity();
  double half_length2 = std::numeric_limits<double>::infinity();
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

// Particle data, structure of arrays. Indices change when the engine re-sorts particles by
// cell; ids never do (index_of maps one to the other).
struct ParticleData {
  std::vector<double> x, y, z, vx, vy, vz, wx, wy, wz;
  std::vector<double> fx, fy, fz, tx, ty, tz;
  std::vector<std::int32_t> species;
  std::vector<std::int64_t> id;
  std::vector<Vec3> wall_spring;  // tangential springs with the walls, [i·W + w]

  std::size_t size() const { return id.size(); }
};

struct ParticleInit {
  std::int64_t id = 0;
  std::int32_t species = 0;
  Vec3 position, velocity, angular_velocity;
};

// Statistics for progress reports and tests.
struct StepCounters {
  std::uint64_t steps = 0;
  std::uint64_t rebuilds = 0;       // of the Verlet list (with a sort by cell)
  std::uint64_t near_rebuilds = 0;  // of the near list alone
  std::uint64_t contacts = 0;       // particle–particle contacts in the last force evaluation
};

class System {
 public:
  // Validates the configuration (UserError naming the setting) and derives every pair
  // type's coefficients from its reduced mass.
  explicit System(SystemConfig config);

  const SystemConfig& config() const { return config_; }
  const ParticleData& particles() const { return p_; }
  double time() const { return time_; }
  std::uint64_t step_count() const { return counters_.steps; }
  const StepCounters& counters() const { return counters_; }
  // The shortest contact time of all pair types (eq. 3.8): dt must stay below tc/20.
  double min_contact_time() const { return min_contact_time_; }
  const PairCoefficients& pp(int a, int b) const { return coeff_pp_[a * species_count() + b]; }
  const PairCoefficients& pw(int s, int w) const { return coeff_pw_[s * wall_count() + w]; }

  // Adding and removing particles (feeds and drains). Ids must be unique; an overlap with
  // existing particles is the caller's business (the case reader checks initial states).
  void add_particles(const std::vector<ParticleInit>& particles);
  void remove_particles(const std::vector<std::int64_t>& ids);
  std::int64_t index_of(std::int64_t id) const;  // −1 if absent

  // Advances n steps of dt.
  void run(std::uint64_t steps);

  // Kinetic energy ½mv² + ½Iω² of the mobile particles, J.
  double kinetic_energy() const;
  // Energy stored in the normal and tangential springs of all contacts, J (after a step).
  double elastic_energy() const;

  // Checkpoints. prepare_checkpoint() rebuilds the neighbour list (sorting the particles), so
  // that a run restarted from this state repeats the same rebuilds: restarted runs are
  // bitwise identical to unbroken runs with the same checkpoint interval.
  void prepare_checkpoint();
  // Tangential springs of particle pairs in contact, each pair once (id_a < id_b, the spring
  // seen from a; b's copy is its exact negation).
  struct PairSpring {
    std::int64_t id_a, id_b;
    Vec3 spring;
  };
  std::vector<PairSpring> pair_springs() const;
  // Restores a checkpointed state: particle arrays in their stored order (with forces and
  // wall springs), time, step count and springs.
  void restore(ParticleData particles, double time, std::uint64_t steps,
               const std::vector<PairSpring>& springs);

 private:
  int species_count() const { return static_cast<int>(config_.species.size()); }
  int wall_count() const { return static_cast<int>(config_.wall_count()); }
  double advance(bool finish_previous, bool start_next);  // the largest squared displacement
  void rebuild();                                         // the Verlet list and the near list
  void rebuild_near(double travelled);
  void save_reference_positions();
  void build_near_list();
  // The pair list (owner, partner) over the particles' positions and periods, tested at `cut`.
  PairSelect pair_select(const std::uint32_t* owner, const std::uint32_t* partner,
                         double cut) const;
  std::size_t find_near(std::uint32_t a, std::uint32_t b) const;  // size() if absent
  void set_near_spring(std::size_t e, Vec3 s);
  CellSort sort_by_cell();
  void build_neighbor_list(const CellSort& sorted);
  void reset_split();
  const std::vector<std::size_t>& thread_bounds();
  void balance_split();              // from the times in split_.last
  void compute_forces(bool zeroed);  // zeroed: forces and torques are 0 already
  void add_wall_forces(std::size_t lo, std::size_t hi, WallBatch& batch);
  void reindex();  // after the particle order changed
  void refresh_index() const;
  void hold_springs_by_id();
  void refresh_particle_constants();

  SystemConfig config_;
  ParticleData p_;
  std::vector<PairCoefficients> coeff_pp_, coeff_pw_;
  // coeff_pp_ field by field, for the batched contact kernel's gathers; coeff_pw_ the same
  // way, ordered [w·S + s].
  CoefficientColumns pp_columns_, pw_columns_;
  std::vector<double> inv_mass_, inv_inertia_, radius_;  // per species
  std::vector<std::uint8_t> fixed_;                      // per species
  // The same per particle, in particle order (the integrator's loop reads them contiguously).
  std::vector<double> p_inv_mass_, p_inv_inertia_, p_mobile_;
  double min_contact_time_ = 0.0;
  double max_radius_ = 0.0;
  double time_ = 0.0;
  StepCounters counters_;
  bool list_valid_ = false;
  bool forces_valid_ = false;
  mutable std::unordered_map<std::int64_t, std::uint32_t> index_of_id_;
  mutable bool index_stale_ = false;

  // Two lists. The Verlet list: each pair once, at its lower index, within 2·r_max + skin at
  // its build (CSR over particle indices, partners ascending, with each entry's owner); rebuilt
  // with a sort by cell when a particle may have moved half the skin. The near list: its pairs
  // within 2·r_max + near_skin_, in the same order, with the tangential spring of each pair
  // seen from its lower index; rebuilt from the Verlet list when a particle has moved half the
  // near skin. Only the near list is scanned each step: most Verlet pairs are far apart.
  std::vector<std::uint32_t> nbr_offset_, nbr_index_, nbr_owner_;
  std::vector<std::uint32_t> near_owner_, near_partner_;
  std::vector<double> near_sx_, near_sy_, near_sz_;
  std::vector<std::uint32_t> prev_owner_, prev_partner_;  // the last near list, while merging
  std::vector<double> prev_sx_, prev_sy_, prev_sz_;
  Vec3 near_spring(std::size_t e) const { return {near_sx_[e], near_sy_[e], near_sz_[e]}; }
  double near_skin_ = 0.0;
  double outer_travel_ = 0.0;  // bound on the travel since the Verlet list, before the near list's
  std::vector<double> x0_, y0_, z0_;  // positions at the last rebuild of either list
  // Springs carried across rebuilds and restores, by directed id pair.
  std::unordered_map<std::uint64_t, Vec3> carried_;
  // Forces on partners outside a force chunk's particles, per chunk.
  struct ForeignForce {
    std::uint32_t index;
    Vec3 force, torque;
  };
  struct alignas(64) ForeignForces {   // one cache line per header: chunks of two threads
    std::vector<ForeignForce> forces;  // would otherwise share one
  };
  std::vector<ForeignForces> foreign_;  // per force chunk
  struct ThreadSplit {
    std::vector<std::size_t> first;   // thread t: force chunks [first[t], first[t + 1])
    std::vector<double> seconds;      // its force pass, smoothed over steps
    std::vector<double> last;         // its last force pass
    std::vector<std::size_t> bounds;  // thread_bounds()
  };
  ThreadSplit split_;
  std::vector<ContactBatch> batches_;  // per thread: touching pairs awaiting the kernel
  std::vector<WallBatch> wall_batches_;
};

}  // namespace chutelab::dem
