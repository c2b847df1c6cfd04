#include "chutelab/dem/system.hpp"

#include <algorithm>
#include <cmath>

#include "chutelab/core/error.hpp"

namespace chutelab::dem {
namespace {

// The configuration the parts are built from, validated (a UserError naming the field). Walls
// normalise the planes' axes once, for themselves.
SystemConfig validated(SystemConfig config) {
  if (const auto error = config.validate()) throw FieldUserError(*error);
  return config;
}

ListSettings list_settings(const SystemConfig& c, const ContactForces& forces) {
  ListSettings s;
  s.periodic = c.periodic;
  s.max_radius_m = forces.max_radius();
  s.skin_m = c.skin_m;
  // A quarter of the Verlet skin: on the peer case (bench/) the near list is then half the
  // Verlet list, rebuilt every 70 steps; a third to a sixth run as fast.
  s.near_skin_m = c.skin_m / 4.0;
  s.fixed = forces.fixed_by_species();
  return s;
}

}  // namespace

System::System(SystemConfig config)
    : config_(validated(std::move(config))),
      walls_(config_),
      forces_(config_),
      integrator_(config_),
      lists_(list_settings(config_, forces_)) {}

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

void System::after_reorder() {
  integrator_.refresh(p_);
  index_stale_ = true;
}

void System::add_particles(const std::vector<ParticleInit>& particles) {
  if (particles.empty()) return;
  lists_.hold_springs_by_id(p_);  // indices are about to change
  refresh_index();                // for the test of unique ids
  for (const ParticleInit& q : particles) {
    if (q.species < 0 || q.species >= static_cast<int>(config_.species.size())) {
      throw UserError("species index " + std::to_string(q.species) + " does not exist",
                      "particle " + std::to_string(q.id));
    }
    if (q.id < 0 || q.id > 0xffffffffLL) {  // springs are keyed by two ids in 64 bits
      throw UserError("particle id " + std::to_string(q.id) + " is outside [0, 2^32)", "particles");
    }
    if (index_of_id_.contains(q.id)) {
      throw UserError("particle id " + std::to_string(q.id) + " is used twice", "particles");
    }
    index_of_id_[q.id] = static_cast<std::uint32_t>(p_.size());
    p_.append(q, forces_.fixed(q.species), wall_count());
  }
  integrator_.refresh(p_);
}

void System::remove_particles(const std::vector<std::int64_t>& ids) {
  if (ids.empty()) return;
  lists_.hold_springs_by_id(p_);
  std::vector<std::int64_t> sorted = ids;
  std::sort(sorted.begin(), sorted.end());
  std::vector<std::uint8_t> keep(p_.size());
  for (std::size_t i = 0; i < p_.size(); ++i) {
    keep[i] = std::binary_search(sorted.begin(), sorted.end(), p_.id[i]) ? 0 : 1;
  }
  p_.compact(keep, wall_count());
  after_reorder();
}

void System::add_operation(std::shared_ptr<Operation> operation) {
  CHUTELAB_ASSERT(operation);
  operations_.push_back(std::move(operation));
}

double System::kinetic_energy() const {
  double e = 0.0;
  for (std::size_t i = 0; i < p_.size(); ++i) {
    const int s = p_.species[i];
    if (forces_.fixed(s)) continue;
    const Species& sp = config_.species[s];
    e += 0.5 * sp.mass() * (p_.vx[i] * p_.vx[i] + p_.vy[i] * p_.vy[i] + p_.vz[i] * p_.vz[i]);
    e += 0.5 * sp.inertia() * (p_.wx[i] * p_.wx[i] + p_.wy[i] * p_.wy[i] + p_.wz[i] * p_.wz[i]);
  }
  return e;
}

double System::elastic_energy() const {
  return forces_.elastic_energy(p_, lists_, walls_);
}

void System::prepare_checkpoint() {
  rebuild_lists();
}

void System::restore(ParticleData particles, double time, std::uint64_t steps,
                     const std::vector<PairSpring>& springs) {
  CHUTELAB_ASSERT(particles.wall_spring.size() == particles.size() * wall_count());
  p_ = std::move(particles);
  after_reorder();
  (void)time;  // time is steps·dt; the stored value is for people reading the file
  time_ = static_cast<double>(steps) * config_.dt_s;
  counters_.steps = steps;
  lists_.restore_springs(springs);
  forces_valid_ = true;  // the stored forces are those of the checkpointed step
}

void System::rebuild_lists() {
  lists_.rebuild(p_, wall_count());
  after_reorder();
  forces_.find_wall_candidates(p_, walls_, config_.skin_m);
  ++counters_.rebuilds;
}

// A restored state rebuilds here, from the positions it was checkpointed with, as the unbroken
// run did in prepare_checkpoint(): the two continue identically.
void System::prepare_forces() {
  if (!lists_.valid()) rebuild_lists();
  if (!forces_valid_) {
    counters_.contacts = forces_.compute(p_, lists_, walls_, split_, config_.dt_s, false);
    forces_valid_ = true;
  }
}

// The second half kick of the step that is open (fused with the next step's first half kick
// when no operation comes between them).
void System::finish_step() {
  split_.reset(p_.size());
  integrator_.advance(p_, lists_, split_.thread_bounds(p_.size()), true, false);
  ++counters_.steps;
  time_ = static_cast<double>(counters_.steps) * config_.dt_s;  // no drift from summing dt
}

// A step's first half kick and drift (with the open step's second half kick first), the lists
// when needed, and the forces at the new positions.
void System::start_step(bool finish_previous) {
  split_.reset(p_.size());
  const double moved = std::sqrt(
      integrator_.advance(p_, lists_, split_.thread_bounds(p_.size()), finish_previous, true));
  if (finish_previous) {
    ++counters_.steps;
    time_ = static_cast<double>(counters_.steps) * config_.dt_s;
  }
  // No particle has moved more than outer_travel + moved since the Verlet list was built (the
  // largest move of each near-list interval, summed), nor more than `moved` since the near
  // list was.
  if (lists_.outer_travel() + moved > 0.5 * config_.skin_m) {
    rebuild_lists();
  } else if (moved > 0.5 * lists_.settings().near_skin_m) {
    lists_.rebuild_near(p_, moved);
    ++counters_.near_rebuilds;
  }
  counters_.contacts = forces_.compute(p_, lists_, walls_, split_, config_.dt_s, true);  // zeroed
}

void System::apply_operations() {
  for (const StepPoint point : {StepPoint::kAfterStep, StepPoint::kBeforeStep}) {
    for (const auto& op : operations_) {
      if (op->point() == point && op->next_step(counters_.steps) == counters_.steps) {
        op->apply(*this);
      }
    }
  }
}

void System::run(std::uint64_t steps) {
  bool open = false;  // a step awaits its second half kick
  for (std::uint64_t s = 0; s < steps; ++s) {
    const std::uint64_t next = counters_.steps + (open ? 1 : 0);
    const bool due = std::any_of(operations_.begin(), operations_.end(),
                                 [&](const auto& op) { return op->next_step(next) == next; });
    if (due) {
      if (open) finish_step();
      open = false;
      apply_operations();
    }
    if (!open) prepare_forces();
    start_step(open);
    open = true;
  }
  if (open) finish_step();
}

}  // namespace chutelab::dem
