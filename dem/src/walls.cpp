#include "chutelab/dem/walls.hpp"

namespace chutelab::dem {

PlaneGeometry plane_geometry(const PlaneWall& w) {
  PlaneGeometry g;
  g.point = w.point;
  g.normal = (1.0 / norm(w.normal)) * w.normal;
  const Vec3 a1 = w.axis1 - dot(w.axis1, g.normal) * g.normal;
  g.axis1 = (1.0 / norm(a1)) * a1;
  g.axis2 = cross(g.normal, g.axis1);
  g.half_length1 = w.half_length1;
  g.half_length2 = w.half_length2;
  g.bounded = std::isfinite(w.half_length1) || std::isfinite(w.half_length2);
  g.two_sided = w.two_sided;
  return g;
}

bool Walls::may_touch(std::size_t w, Vec3 r, double radius, double margin) const {
  if (w < planes_.size()) {
    const PlaneGeometry& g = planes_[w];
    const Vec3 rel = r - g.point;
    if (!(std::abs(dot(rel, g.normal)) < radius + margin)) return false;
    return !g.bounded || (std::abs(dot(rel, g.axis1)) <= g.half_length1 + margin &&
                          std::abs(dot(rel, g.axis2)) <= g.half_length2 + margin);
  }
  const CylinderGeometry& g = cylinder(w);
  if (!(r.z >= g.z_min - margin && r.z <= g.z_max + margin && r.y <= g.radius + margin)) {
    return false;
  }
  const double rho = std::hypot(r.x, r.y - g.radius);
  return rho + radius > g.radius - margin && rho < g.radius + radius + margin;
}

Walls::Walls(const SystemConfig& config) {
  for (const PlaneWall& p : config.planes) planes_.push_back(plane_geometry(p));
  for (const HalfCylinderWall& c : config.cylinders) {
    cylinders_.push_back({c.radius_m, c.z_min, c.z_max});
  }
}

}  // namespace chutelab::dem
