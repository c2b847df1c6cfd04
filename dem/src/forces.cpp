#include "chutelab/dem/forces.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>

#include "chutelab/dem/pair_scan.hpp"

namespace chutelab::dem {

ContactForces::ContactForces(const SystemConfig& config)
    : species_(static_cast<int>(config.species.size())),
      walls_(static_cast<int>(config.wall_count())) {
  const int S = species_, W = walls_;
  for (const Species& sp : config.species) {
    radius_.push_back(sp.radius());
    fixed_.push_back(sp.fixed ? 1 : 0);
    max_radius_ = std::max(max_radius_, sp.radius());
  }
  min_contact_time_ = shortest_contact_time(config);
  coeff_pp_.resize(static_cast<std::size_t>(S) * S);
  for (int a = 0; a < S; ++a) {
    for (int b = 0; b < S; ++b) {
      if (fixed_[a] && fixed_[b]) continue;  // fixed particles never interact with each other
      const double m = pair_mass(config.species[a], config.species[b]);
      coeff_pp_[a * S + b] = pair_coefficients(config.pair_pp[a * S + b], m);
    }
  }
  for (const PairCoefficients& c : coeff_pp_) pp_columns_.push_back(c);
  coeff_pw_.resize(static_cast<std::size_t>(S) * W);
  for (int s = 0; s < S; ++s) {
    for (int w = 0; w < W; ++w) {
      coeff_pw_[s * W + w] = pair_coefficients(config.pair_pw[s * W + w], config.species[s].mass());
    }
  }
  for (int w = 0; w < W; ++w) {  // by wall, then species: one wall's batch reads a stretch
    for (int s = 0; s < S; ++s) pw_columns_.push_back(coeff_pw_[s * W + w]);
  }
}

std::uint64_t ContactForces::compute(ParticleData& p, NeighborLists& lists, const Walls& walls,
                                     WorkSplit& split, double dt, bool zeroed) {
  const std::size_t n = p.size();
  split.reset(n);
  const int threads = static_cast<int>(split.threads());
  const std::size_t chunks = split.chunks();
  NearList& near = lists.near();
  foreign_.resize(chunks);
  batches_.resize(static_cast<std::size_t>(threads));
  wall_batches_.resize(static_cast<std::size_t>(threads));
  const ParticleMotion motion{p.species.data(), p.vx.data(), p.vy.data(), p.vz.data(),
                              p.wx.data(),      p.wy.data(), p.wz.data()};
  const CoefficientTable table = pp_columns_.table(species_, radius_.data());
  const PairScan scan{lists.select(p, near.owner.data(), near.partner.data(), 2.0 * max_radius_),
                      near.sx.data(), near.sy.data(), near.sz.data()};
  std::uint64_t contacts = 0;
  // The cell-sorted particles are cut into a fixed number of chunks (force_chunks), shared out
  // between the threads by WorkSplit::balance. A chunk owns its particles and the entries they own.
  // A pair's force goes to both partners; a partner outside the owner's chunk gets it through
  // the chunk's `foreign` list, applied after the loop in chunk order: no races, no atomics, and
  // one order of summation whatever the number of threads. The list is scanned for candidates
  // in batches (pair_scan.hpp), their forces computed together by the vectorised kernel
  // (contact_batch.hpp), then applied in list order.
#pragma omp parallel num_threads(threads) reduction(+ : contacts)
  {
    const auto t = static_cast<std::size_t>(omp_get_thread_num());
    const double start = omp_get_wtime();
    ContactBatch& batch = batches_[t];
    for (std::size_t chunk = split.first[t]; chunk < split.first[t + 1]; ++chunk) {
      const std::size_t lo = n * chunk / chunks, hi = n * (chunk + 1) / chunks;
      std::vector<ForeignForce>& foreign = foreign_[chunk].forces;
      foreign.clear();
      for (std::size_t i = lo; !zeroed && i < hi; ++i) {
        p.fx[i] = p.fy[i] = p.fz[i] = p.tx[i] = p.ty[i] = p.tz[i] = 0.0;
      }
      // This chunk's stretch of the near list: the entries its particles own.
      const std::size_t end = near.begin_of(hi);
      for (std::size_t k = near.begin_of(lo); k < end;) {
        batch.size = 0;
        k = scan_pairs(scan, k, end, batch);
        contacts += static_cast<std::uint64_t>(evaluate_contact_batch(batch, motion, table, dt));
        for (int q = 0; q < batch.size; ++q) {
          const std::uint32_t i = batch.i[q], j = batch.j[q], e = batch.k[q];
          near.sx[e] = batch.sx[q];
          near.sy[e] = batch.sy[q];
          near.sz[e] = batch.sz[q];
          p.fx[i] += batch.fx[q];
          p.fy[i] += batch.fy[q];
          p.fz[i] += batch.fz[q];
          p.tx[i] += batch.tax[q];
          p.ty[i] += batch.tay[q];
          p.tz[i] += batch.taz[q];
          if (j >= lo && j < hi) {
            p.fx[j] -= batch.fx[q];
            p.fy[j] -= batch.fy[q];
            p.fz[j] -= batch.fz[q];
            p.tx[j] += batch.tbx[q];
            p.ty[j] += batch.tby[q];
            p.tz[j] += batch.tbz[q];
          } else {
            foreign.push_back({j, Vec3{-batch.fx[q], -batch.fy[q], -batch.fz[q]},
                               Vec3{batch.tbx[q], batch.tby[q], batch.tbz[q]}});
          }
        }
      }
      add_wall_forces(p, walls, lo, hi, wall_batches_[t], dt);
    }
    split.last[t] = omp_get_wtime() - start;
#pragma omp barrier
    // The forces on partners in other chunks, in chunk order (the summation order is fixed);
    // each thread applies those on its own particles, whose cache lines it holds.
    const std::size_t mine_lo = split.chunk_begin(n, split.first[t]);
    const std::size_t mine_hi = split.chunk_begin(n, split.first[t + 1]);
    for (const ForeignForces& list : foreign_) {
      for (const ForeignForce& ff : list.forces) {
        if (ff.index < mine_lo || ff.index >= mine_hi) continue;
        p.fx[ff.index] += ff.force.x;
        p.fy[ff.index] += ff.force.y;
        p.fz[ff.index] += ff.force.z;
        p.tx[ff.index] += ff.torque.x;
        p.ty[ff.index] += ff.torque.y;
        p.tz[ff.index] += ff.torque.z;
      }
    }
  }
  split.balance();
  return contacts;
}

// Particle–wall contacts of particles [lo, hi): the wall is fixed in the frame and of infinite
// mass (§3.2). One pass per wall finds the touching particles (few touch a wall), whose forces
// the vectorised kernel computes in batches.
void ContactForces::add_wall_forces(ParticleData& p, const Walls& walls, std::size_t lo,
                                    std::size_t hi, WallBatch& batch, double dt) {
  const int S = species_, W = walls_;
  const int planes = static_cast<int>(walls.plane_count());
  const double* x = p.x.data();
  const double* y = p.y.data();
  const double* z = p.z.data();
  const std::int32_t* species = p.species.data();
  const double* radius = radius_.data();
  const std::uint8_t* fixed = fixed_.data();
  Vec3* springs = p.wall_spring.data();
  const ParticleMotion motion{p.species.data(), p.vx.data(), p.vy.data(), p.vz.data(),
                              p.wx.data(),      p.wy.data(), p.wz.data()};
  for (int w = 0; w < W; ++w) {
    const CoefficientTable table = pw_columns_.table(S, radius, static_cast<std::size_t>(w) * S);
    const auto flush = [&] {
      evaluate_wall_batch(batch, motion, table, dt);
      for (int q = 0; q < batch.size; ++q) {
        const std::uint32_t i = batch.i[q];
        springs[i * W + w] = Vec3{batch.sx[q], batch.sy[q], batch.sz[q]};
        p.fx[i] += batch.fx[q];
        p.fy[i] += batch.fy[q];
        p.fz[i] += batch.fz[q];
        p.tx[i] += batch.tx[q];
        p.ty[i] += batch.ty[q];
        p.tz[i] += batch.tz[q];
      }
      batch.size = 0;
    };
    const auto queue = [&](std::size_t i, Vec3 n, double overlap) {
      const int q = batch.size++;
      const Vec3& sp = springs[i * W + w];
      batch.i[q] = static_cast<std::uint32_t>(i);
      batch.nx[q] = n.x;
      batch.ny[q] = n.y;
      batch.nz[q] = n.z;
      batch.overlap[q] = overlap;
      batch.sx[q] = sp.x;
      batch.sy[q] = sp.y;
      batch.sz[q] = sp.z;
      if (batch.size == WallBatch::kCapacity) flush();
    };
    // A contact that has ended takes its history with it (most springs are zero already, and
    // reading them is cheaper than storing).
    const auto release = [&](std::size_t i) {
      Vec3& sp = springs[i * W + w];
      if (sp.x != 0.0 || sp.y != 0.0 || sp.z != 0.0) sp = Vec3{};
    };
    batch.size = 0;
    // The touching particles of this wall among its candidates in [lo, hi), by the geometry
    // function of walls.hpp.
    const std::vector<std::uint32_t>& cand = wall_candidates_[static_cast<std::size_t>(w)];
    const auto first = std::lower_bound(cand.begin(), cand.end(), static_cast<std::uint32_t>(lo));
    const auto last = std::lower_bound(first, cand.end(), static_cast<std::uint32_t>(hi));
    const auto scan = [&](const auto& touches) {
      for (auto it = first; it != last; ++it) {
        const std::size_t i = *it;
        WallContact c;
        if (!fixed[species[i]] && touches(Vec3{x[i], y[i], z[i]}, radius[species[i]], c)) {
          queue(i, c.normal, c.overlap);
        } else {
          release(i);
        }
      }
    };
    // The geometry by value: the stores to springs and batches could alias a reference, and
    // its fields would be reloaded for every particle.
    if (w < planes) {
      const PlaneGeometry g = walls.plane(static_cast<std::size_t>(w));
      scan([g](Vec3 r, double ri, WallContact& c) { return plane_contact(g, r, ri, c); });
    } else {
      const CylinderGeometry g = walls.cylinder(static_cast<std::size_t>(w));
      scan([g](Vec3 r, double ri, WallContact& c) { return cylinder_contact(g, r, ri, c); });
    }
    flush();
  }
}

void ContactForces::find_wall_candidates(const ParticleData& p, const Walls& walls, double skin_m) {
  wall_candidates_.resize(walls.size());
  for (std::size_t w = 0; w < walls.size(); ++w) {
    std::vector<std::uint32_t>& cand = wall_candidates_[w];
    cand.clear();
    for (std::size_t i = 0; i < p.size(); ++i) {
      const int s = p.species[i];
      if (fixed_[s]) continue;
      if (walls.may_touch(w, {p.x[i], p.y[i], p.z[i]}, radius_[s], skin_m)) {
        cand.push_back(static_cast<std::uint32_t>(i));
      }
    }
  }
}

// Each contact's energy as the force pass sees it: the same near list, the same wall geometry.
double ContactForces::elastic_energy(const ParticleData& p, const NeighborLists& lists,
                                     const Walls& walls) const {
  double e = 0.0;
  const int S = species_, W = walls_;
  const std::array<double, 3> period = lists.period();
  const NearList& near = lists.near();
  for (std::size_t k = 0; lists.valid() && k < near.size(); ++k) {
    const std::uint32_t i = near.owner[k], j = near.partner[k];  // each pair once
    const int si = p.species[i], sj = p.species[j];
    const double dx = min_image(period[0], p.x[j] - p.x[i]),
                 dy = min_image(period[1], p.y[j] - p.y[i]),
                 dz = min_image(period[2], p.z[j] - p.z[i]);
    const double overlap = radius_[si] + radius_[sj] - std::sqrt(dx * dx + dy * dy + dz * dz);
    if (overlap <= 0.0) continue;
    const PairCoefficients& c = coeff_pp_[si * S + sj];
    const Vec3 spring = near.spring(k);
    e += 0.5 * c.kn * overlap * overlap + 0.5 * c.kt * dot(spring, spring);
  }
  for (std::size_t i = 0; i < p.size(); ++i) {
    const int si = p.species[i];
    if (fixed_[si]) continue;
    for (int w = 0; w < W; ++w) {
      WallContact contact;
      if (!walls.contact(static_cast<std::size_t>(w), {p.x[i], p.y[i], p.z[i]}, radius_[si],
                         contact)) {
        continue;
      }
      const PairCoefficients& c = coeff_pw_[si * W + w];
      const Vec3& sp = p.wall_spring[i * W + w];
      e += 0.5 * c.kn * contact.overlap * contact.overlap + 0.5 * c.kt * dot(sp, sp);
    }
  }
  return e;
}

}  // namespace chutelab::dem
