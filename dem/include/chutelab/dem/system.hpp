#pragma once
// The DEM system (§3.2) in the frame co-rotating with the chute (DESIGN.md "Chute frame"), made
// of the parts HOOMD-blue and LAMMPS have: the particle data (particle_data.hpp), the walls and
// their geometry (walls.hpp), the neighbour lists with the springs they carry
// (neighbor_lists.hpp), the force evaluator (forces.hpp), the integrator (integrator.hpp) and
// the threads' work split (work_split.hpp). System holds them and runs the step, a fixed
// sequence like HOOMD's System::run:
//   between steps: operations (after the step: remove, sample; before the next: insert);
//   first half kick and drift; lists if a particle moved half a skin; forces; second half kick.
// Chute features (chute.hpp) are operations: adding one never touches the force loop.

#include <cstdint>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "chutelab/dem/config.hpp"
#include "chutelab/dem/forces.hpp"
#include "chutelab/dem/integrator.hpp"
#include "chutelab/dem/neighbor_lists.hpp"
#include "chutelab/dem/particle_data.hpp"
#include "chutelab/dem/walls.hpp"
#include "chutelab/dem/work_split.hpp"

namespace chutelab::dem {

class System;

// Where an operation runs between two steps: after the step that ended (it sees that step's
// finished state) or before the next one starts. After-step operations run first.
enum class StepPoint { kAfterStep, kBeforeStep };

// An updater or analyzer called at a fixed point of the step (HOOMD's Updater and Analyzer),
// between steps k − 1 and k for the step counts k it asks for. Particles an operation adds
// start with zero force (inserted where nothing touches them); one it removes leaves its last
// contact forces on its partners for the half kick that follows, then the lists are rebuilt.
class Operation {
 public:
  virtual ~Operation() = default;
  virtual StepPoint point() const = 0;
  // The first step count ≥ now at which it runs.
  virtual std::uint64_t next_step(std::uint64_t now) const = 0;
  virtual void apply(System& system) = 0;
};

// An operation every `period` steps (≥ 1), at step counts that are multiples of it.
class PeriodicOperation : public Operation {
 public:
  explicit PeriodicOperation(std::uint64_t period) : period_(period) {}
  std::uint64_t next_step(std::uint64_t now) const override {
    return (now + period_ - 1) / period_ * period_;
  }
  std::uint64_t period() const { return period_; }

 private:
  std::uint64_t period_;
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
  const Walls& walls() const { return walls_; }
  double time() const { return time_; }
  std::uint64_t step_count() const { return counters_.steps; }
  const StepCounters& counters() const { return counters_; }
  // The shortest contact time of all pair types (eq. 3.8): dt must stay below tc/20.
  double min_contact_time() const { return forces_.min_contact_time(); }
  const PairCoefficients& pp(int a, int b) const { return forces_.pp(a, b); }
  const PairCoefficients& pw(int s, int w) const { return forces_.pw(s, w); }

  // Adding and removing particles (feeds and drains). Ids must be unique; an overlap with
  // existing particles is the caller's business (the case reader checks initial states).
  void add_particles(const std::vector<ParticleInit>& particles);
  void remove_particles(const std::vector<std::int64_t>& ids);
  std::int64_t index_of(std::int64_t id) const;  // −1 if absent

  // Operations run in the order added within their point of the step.
  void add_operation(std::shared_ptr<Operation> operation);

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
  using PairSpring = dem::PairSpring;
  std::vector<PairSpring> pair_springs() const { return lists_.pair_springs(p_); }
  // Restores a checkpointed state: particle arrays in their stored order (with forces and
  // wall springs), time, step count and springs.
  void restore(ParticleData particles, double time, std::uint64_t steps,
               const std::vector<PairSpring>& springs);

 private:
  std::size_t wall_count() const { return walls_.size(); }
  void rebuild_lists();
  void prepare_forces();                  // lists and forces of the current state
  void start_step(bool finish_previous);  // half kick, drift, lists when due, forces
  void finish_step();                     // the second half kick of the open step
  void apply_operations();                // those due at the current step count
  void after_reorder();                   // the particle order changed
  void refresh_index() const;

  SystemConfig config_;
  Walls walls_;
  ContactForces forces_;
  Integrator integrator_;
  NeighborLists lists_;
  WorkSplit split_;
  ParticleData p_;
  double time_ = 0.0;
  StepCounters counters_;
  bool forces_valid_ = false;
  mutable std::unordered_map<std::int64_t, std::uint32_t> index_of_id_;
  mutable bool index_stale_ = false;
  std::vector<std::shared_ptr<Operation>> operations_;
};

}  // namespace chutelab::dem
