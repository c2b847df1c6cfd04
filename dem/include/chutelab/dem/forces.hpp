#pragma once
// The force evaluator (HOOMD's ForceCompute): the contact law of contact.hpp over the near
// list's pairs and every wall, with each pair type's coefficients derived once from its reduced
// mass (eq. 3.5–3.8). Sums in a fixed order whatever the number of threads: a chunk owns its
// particles and the list entries they own, and forces on partners in other chunks go through a
// per-chunk list applied after the pass in chunk order.

#include <array>
#include <cstdint>
#include <vector>

#include "chutelab/dem/config.hpp"
#include "chutelab/dem/contact_batch.hpp"
#include "chutelab/dem/neighbor_lists.hpp"
#include "chutelab/dem/particle_data.hpp"
#include "chutelab/dem/walls.hpp"
#include "chutelab/dem/work_split.hpp"

namespace chutelab::dem {

class ContactForces {
 public:
  explicit ContactForces(const SystemConfig& config);

  const PairCoefficients& pp(int a, int b) const { return coeff_pp_[a * species_ + b]; }
  const PairCoefficients& pw(int s, int w) const { return coeff_pw_[s * walls_ + w]; }
  // The shortest contact time of all pair types (eq. 3.8).
  double min_contact_time() const { return min_contact_time_; }
  double max_radius() const { return max_radius_; }
  bool fixed(int species) const { return fixed_[species] != 0; }
  const std::vector<std::uint8_t>& fixed_by_species() const { return fixed_; }

  // Forces and torques on every particle at the current positions, the tangential springs
  // advanced by dt; zeroed: forces and torques are 0 already. Returns the particle–particle
  // contacts.
  std::uint64_t compute(ParticleData& p, NeighborLists& lists, const Walls& walls, WorkSplit& split,
                        double dt, bool zeroed);
  // The particles each wall may touch before the next Verlet rebuild (they move less than half
  // the skin in between): the force pass looks at these alone. After every rebuild.
  void find_wall_candidates(const ParticleData& p, const Walls& walls, double skin_m);
  // Energy stored in the normal and tangential springs of all contacts, J.
  double elastic_energy(const ParticleData& p, const NeighborLists& lists,
                        const Walls& walls) const;

 private:
  void add_wall_forces(ParticleData& p, const Walls& walls, std::size_t lo, std::size_t hi,
                       WallBatch& batch, double dt);

  int species_ = 0, walls_ = 0;
  std::vector<PairCoefficients> coeff_pp_, coeff_pw_;
  // coeff_pp_ field by field, for the batched contact kernel's gathers; coeff_pw_ the same
  // way, ordered [w·S + s].
  CoefficientColumns pp_columns_, pw_columns_;
  std::vector<double> radius_;       // per species
  std::vector<std::uint8_t> fixed_;  // per species
  double min_contact_time_ = 0.0;
  double max_radius_ = 0.0;
  struct ForeignForce {
    std::uint32_t index;
    Vec3 force, torque;
  };
  struct alignas(64) ForeignForces {   // one cache line per header: chunks of two threads
    std::vector<ForeignForce> forces;  // would otherwise share one
  };
  std::vector<ForeignForces> foreign_;  // per force chunk
  std::vector<ContactBatch> batches_;   // per thread: touching pairs awaiting the kernel
  std::vector<WallBatch> wall_batches_;
  // Per wall, ascending particle indices (the chunks take their stretch of it); a particle
  // outside it has no contact with the wall and a zero spring.
  std::vector<std::vector<std::uint32_t>> wall_candidates_;
};

}  // namespace chutelab::dem
