#pragma once
// The particle–particle contact law of contact.hpp (eq. 3.3–3.9, 3.12–3.14) evaluated for a batch
// of contacts at once, one contact per vector lane: the force loop collects the touching pairs
// of a stretch of particles, this kernel computes their forces, and the loop applies them.
// LinearSpringDashpot::evaluate stays the scalar reference; tests/dem compares the two.
#include <cstdint>
#include <vector>

#include "chutelab/dem/contact.hpp"

namespace chutelab::dem {

struct ContactBatch {
  static constexpr int kCapacity = 128;
  int size = 0;
  // In: the pair (a = i, b = j), its list entry, d = rb − ra (minimum image), |d|², and the
  // tangential spring seen from a. A candidate need not touch: the kernel tests it against
  // its radii, and one found apart gets no force and a zero spring.
  alignas(64) std::uint32_t i[kCapacity], j[kCapacity], k[kCapacity];
  alignas(64) double dx[kCapacity], dy[kCapacity], dz[kCapacity], d2[kCapacity];
  alignas(64) double sx[kCapacity], sy[kCapacity], sz[kCapacity];  // in and out
  // Out: force on a (b gets its negation), torques on a and b.
  alignas(64) double fx[kCapacity], fy[kCapacity], fz[kCapacity];
  alignas(64) double tax[kCapacity], tay[kCapacity], taz[kCapacity];
  alignas(64) double tbx[kCapacity], tby[kCapacity], tbz[kCapacity];
};

// Species, velocities and angular velocities of all particles (structure of arrays).
struct ParticleMotion {
  const std::int32_t* species;
  const double *vx, *vy, *vz, *wx, *wy, *wz;
};

// PairCoefficients by pair type a·S + b (for a wall batch: by species), one array per field
// (gathers per lane), and the radius of each species.
struct CoefficientTable {
  int species_count;
  const double* radius;
  const double *kn, *kt, *eta_n, *eta_t, *mu, *mu_r;
};

// The storage behind a CoefficientTable: PairCoefficients split into one array per field.
struct CoefficientColumns {
  std::vector<double> kn, kt, eta_n, eta_t, mu, mu_r;

  void push_back(const PairCoefficients& c) {
    kn.push_back(c.kn);
    kt.push_back(c.kt);
    eta_n.push_back(c.eta_n);
    eta_t.push_back(c.eta_t);
    mu.push_back(c.mu);
    mu_r.push_back(c.mu_r);
  }
  // The table of the types from `first` on.
  CoefficientTable table(int species_count, const double* radius, std::size_t first = 0) const {
    return {species_count,        radius,
            kn.data() + first,    kt.data() + first,
            eta_n.data() + first, eta_t.data() + first,
            mu.data() + first,    mu_r.data() + first};
  }
};

// Computes forces, torques and new springs of the batch's candidates; returns how many touch.
int evaluate_contact_batch(ContactBatch& batch, const ParticleMotion& motion,
                           const CoefficientTable& coefficients, double dt);

// Particle–wall contacts of one wall (fixed in the frame, of infinite mass), found touching.
struct WallBatch {
  static constexpr int kCapacity = 128;
  int size = 0;
  // In: the particle, the unit normal from it towards the wall, the overlap, and the spring.
  alignas(64) std::uint32_t i[kCapacity];
  alignas(64) double nx[kCapacity], ny[kCapacity], nz[kCapacity], overlap[kCapacity];
  alignas(64) double sx[kCapacity], sy[kCapacity], sz[kCapacity];  // in and out
  // Out: force and torque on the particle.
  alignas(64) double fx[kCapacity], fy[kCapacity], fz[kCapacity];
  alignas(64) double tx[kCapacity], ty[kCapacity], tz[kCapacity];
};

// The same law for a batch of one wall; `coefficients` holds that wall's pair types by species.
void evaluate_wall_batch(WallBatch& batch, const ParticleMotion& motion,
                         const CoefficientTable& coefficients, double dt);

}  // namespace chutelab::dem
