#pragma once
// The particle–particle contact law of contact.hpp (eq. 3.3–3.9, 3.12–3.14) evaluated for a batch
// of contacts at once, one contact per vector lane: the force loop collects the touching pairs
// of a stretch of particles, this kernel computes their forces, and the loop applies them.
// LinearSpringDashpot::evaluate stays the scalar reference; tests/dem compares the two.
#include <cstdint>

#include "chutelab/dem/contact.hpp"

namespace chutelab::dem {

struct ContactBatch {
  static constexpr int kCapacity = 128;
  int size = 0;
  // In: the pair (a = i, b = j), its list entry, its pair type, d = rb − ra (minimum image),
  // |d|², the radii, and the tangential spring seen from a.
  alignas(64) std::uint32_t i[kCapacity], j[kCapacity], k[kCapacity], type[kCapacity];
  alignas(64) double dx[kCapacity], dy[kCapacity], dz[kCapacity], d2[kCapacity];
  alignas(64) double ri[kCapacity], rj[kCapacity];
  alignas(64) double sx[kCapacity], sy[kCapacity], sz[kCapacity];  // in and out
  // Out: force on a (b gets its negation), torques on a and b.
  alignas(64) double fx[kCapacity], fy[kCapacity], fz[kCapacity];
  alignas(64) double tax[kCapacity], tay[kCapacity], taz[kCapacity];
  alignas(64) double tbx[kCapacity], tby[kCapacity], tbz[kCapacity];
};

// Velocities and angular velocities of all particles (structure of arrays).
struct ParticleMotion {
  const double *vx, *vy, *vz, *wx, *wy, *wz;
};

// PairCoefficients by pair type, one array per field (gathers per lane).
struct CoefficientTable {
  const double *kn, *kt, *eta_n, *eta_t, *mu, *mu_r;
};

void evaluate_contact_batch(ContactBatch& batch, const ParticleMotion& motion,
                            const CoefficientTable& coefficients, double dt);

}  // namespace chutelab::dem
