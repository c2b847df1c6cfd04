#pragma once
// The integrator (HOOMD's IntegrationMethod), in the frame co-rotating with the chute
// (DESIGN.md "Chute frame"; documented in docs/dem.md): velocity Verlet with the Coriolis terms
// split off and applied as exact rotations (Strang splitting, like the Boris step):
//   v ← v + dt/2·a;  v ← R(−Ω·dt)·v;  x ← x + dt·v;  forces;  v ← R(−Ω·dt)·v;  v ← v + dt/2·a
// where R(θ) turns about e_up: the Coriolis acceleration −2Ω×v over dt/2 is exactly a rotation
// by −Ω·dt, which does no work. The Coriolis torque −I·Ω×ω (eq. 3.16) is the rotation of ω by
// −Ω·dt/2 per half step, which keeps the inertial angular momentum I(ω + Ω) exact.
// a = F/m + g + Ω²(r − (r·e)e) (eq. 3.15), α = T/I.

#include <cstdint>
#include <vector>

#include "chutelab/dem/config.hpp"
#include "chutelab/dem/neighbor_lists.hpp"
#include "chutelab/dem/particle_data.hpp"

namespace chutelab::dem {

class Integrator {
 public:
  explicit Integrator(const SystemConfig& config);

  // The per-particle constants (1/m, 1/I, mobile), after the particles or their order changed.
  void refresh(const ParticleData& p);
  // One pass over the particles, each thread its range of `bounds`: the second half kick of
  // the previous step (finish_previous), then the first half kick, drift and periodic wrap of
  // the next (start_next), which also zeroes the forces once read. Returns the largest squared
  // displacement since the lists' reference positions (0 without start_next).
  double advance(ParticleData& p, const NeighborLists& lists,
                 const std::vector<std::size_t>& bounds, bool finish_previous, bool start_next);

 private:
  FrameOptions frame_;
  std::array<PeriodicAxis, 3> periodic_;
  double dt_ = 0.0;
  std::vector<double> inv_mass_, inv_inertia_;  // per species
  std::vector<std::uint8_t> fixed_;             // per species
  // The same per particle, in particle order (the loop reads them contiguously).
  std::vector<double> p_inv_mass_, p_inv_inertia_, p_mobile_;
};

}  // namespace chutelab::dem
