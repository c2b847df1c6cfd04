#pragma once
// Small systems for the DEM tests: one or two species of 3 mm glass (Table 3.1) and walls.
#include "chutelab/dem/system.hpp"

namespace chutelab::dem {

inline SystemConfig glass_config(int species = 1, double density_ratio = 1.0) {
  SystemConfig c;
  for (int s = 0; s < species; ++s) {
    c.species.push_back(
        {"glass" + std::to_string(s), 0.003, 2550.0 * (s == 0 ? 1.0 : density_ratio), false});
  }
  c.pair_pp.assign(static_cast<std::size_t>(species) * species, ContactParameters{});
  c.frame.gravity_m_s2 = 0.0;
  return c;
}

// Adds a plane wall with the same contact parameters for every species.
inline void add_plane(SystemConfig& c, PlaneWall wall, const ContactParameters& p) {
  const std::size_t s_count = c.species.size(), w_old = c.wall_count();
  std::vector<ContactParameters> pw;
  for (std::size_t s = 0; s < s_count; ++s) {
    for (std::size_t w = 0; w < w_old; ++w) pw.push_back(c.pair_pw[s * w_old + w]);
    pw.push_back(p);
  }
  c.planes.push_back(std::move(wall));
  c.pair_pw = std::move(pw);
}

inline ParticleInit particle(std::int64_t id, Vec3 pos, Vec3 vel = {}, Vec3 spin = {},
                             int species = 0) {
  return {id, species, pos, vel, spin};
}

inline Vec3 position(const System& s, std::int64_t id) {
  const auto i = static_cast<std::size_t>(s.index_of(id));
  return {s.particles().x[i], s.particles().y[i], s.particles().z[i]};
}
inline Vec3 velocity(const System& s, std::int64_t id) {
  const auto i = static_cast<std::size_t>(s.index_of(id));
  return {s.particles().vx[i], s.particles().vy[i], s.particles().vz[i]};
}
inline Vec3 spin(const System& s, std::int64_t id) {
  const auto i = static_cast<std::size_t>(s.index_of(id));
  return {s.particles().wx[i], s.particles().wy[i], s.particles().wz[i]};
}

}  // namespace chutelab::dem
