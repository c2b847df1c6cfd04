#pragma once
// The particles of a DEM system as a structure of arrays (HOOMD's ParticleData): one column per
// quantity, and one list of the columns (visit_column) that adding, removing and permuting go
// through, so a new column cannot be forgotten by one of them.

#include <array>
#include <cstdint>
#include <vector>

#include "chutelab/dem/contact.hpp"

namespace chutelab::dem {

struct ParticleInit {
  std::int64_t id = 0;
  std::int32_t species = 0;
  Vec3 position, velocity, angular_velocity;
};

// Indices change when the engine re-sorts particles by cell; ids never do.
struct ParticleData {
  std::vector<double> x, y, z, vx, vy, vz, wx, wy, wz;
  std::vector<double> fx, fy, fz, tx, ty, tz;
  std::vector<std::int32_t> species;
  std::vector<std::int64_t> id;
  std::vector<Vec3> wall_spring;  // tangential springs with the walls, [i·W + w]

  std::size_t size() const { return id.size(); }

  // The columns: 15 of doubles, species, id, and the wall springs (W entries per particle).
  static constexpr int kColumns = 18;
  std::array<std::vector<double>*, 15> real_columns() {
    return {&x, &y, &z, &vx, &vy, &vz, &wx, &wy, &wz, &fx, &fy, &fz, &tx, &ty, &tz};
  }
  // Calls f(column, entries per particle) for column k of kColumns.
  template <class F>
  void visit_column(int k, std::size_t walls, F&& f) {
    if (k < 15) {
      f(*real_columns()[static_cast<std::size_t>(k)], std::size_t{1});
    } else if (k == 15) {
      f(species, std::size_t{1});
    } else if (k == 16) {
      f(id, std::size_t{1});
    } else {
      f(wall_spring, walls);
    }
  }

  // A particle at rest in its forces, with no wall springs; a fixed one also without motion.
  void append(const ParticleInit& q, bool fixed, std::size_t walls);
  // Keeps the particles with keep[i] != 0, in their order.
  void compact(const std::vector<std::uint8_t>& keep, std::size_t walls);
  // Particle k becomes the old particle order[k], one column per thread.
  void permute(const std::vector<std::size_t>& order, std::size_t walls);
};

}  // namespace chutelab::dem
