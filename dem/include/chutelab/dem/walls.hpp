#pragma once
// The walls of a system, fixed in the chute frame (§3.2), and the one geometry function that
// says whether a sphere touches a wall, along which normal and how deep. The force pass and the
// elastic energy both go through it, so they agree on where a bounded wall ends.

#include <cmath>
#include <vector>

#include "chutelab/dem/config.hpp"

namespace chutelab::dem {

// A plane wall with unit normal and in-plane axes.
struct PlaneGeometry {
  Vec3 point, normal, axis1, axis2;
  double half_length1, half_length2;
  bool bounded;
  bool two_sided;
};
PlaneGeometry plane_geometry(const PlaneWall& wall);

struct CylinderGeometry {
  double radius, z_min, z_max;
};

// A contact: `normal` points from the particle's centre into the wall.
struct WallContact {
  Vec3 normal;
  double overlap;
};

// A one-sided plane touches a sphere whose centre is within a radius of it (either side: a
// particle pushed through by less than its radius is pushed back), inside its extents; a
// two-sided one pushes it away on the side its centre is.
inline bool plane_contact(const PlaneGeometry& g, Vec3 r, double radius, WallContact& c) {
  const Vec3 rel = r - g.point;
  const double dn = dot(rel, g.normal);
  if (!(dn < radius && dn > -radius)) return false;
  if (g.bounded && !(std::abs(dot(rel, g.axis1)) <= g.half_length1 &&
                     std::abs(dot(rel, g.axis2)) <= g.half_length2)) {
    return false;
  }
  if (g.two_sided && dn < 0.0) {
    c = {g.normal, radius + dn};
    return true;
  }
  c = {-1.0 * g.normal, radius - dn};
  return true;
}

// The half cylinder (axis along z through (0, radius)) touches a sphere in its lower half and
// z range that reaches past its radius, but not one wholly outside it (a particle that fell out
// over a side wall must not be drawn back in); the normal is radial, away from the axis.
inline bool cylinder_contact(const CylinderGeometry& g, Vec3 r, double radius, WallContact& c) {
  if (!(r.z >= g.z_min && r.z <= g.z_max && r.y <= g.radius)) return false;
  const Vec3 radial{r.x, r.y - g.radius, 0.0};
  const double rho = norm(radial);
  if (!(rho + radius > g.radius && rho < g.radius + radius && rho > 0.0)) return false;
  c = {(1.0 / rho) * radial, rho + radius - g.radius};
  return true;
}

class Walls {
 public:
  explicit Walls(const SystemConfig& config);
  std::size_t size() const { return planes_.size() + cylinders_.size(); }
  std::size_t plane_count() const { return planes_.size(); }
  const PlaneGeometry& plane(std::size_t w) const { return planes_[w]; }
  const CylinderGeometry& cylinder(std::size_t w) const { return cylinders_[w - planes_.size()]; }
  // Wall w (planes first, then cylinders) and a sphere.
  bool contact(std::size_t w, Vec3 r, double radius, WallContact& c) const {
    return w < planes_.size() ? plane_contact(planes_[w], r, radius, c)
                              : cylinder_contact(cylinder(w), r, radius, c);
  }
  // Whether a sphere that moves at most `margin` could touch wall w: every bound of contact()
  // widened by the margin.
  bool may_touch(std::size_t w, Vec3 r, double radius, double margin) const;

 private:
  std::vector<PlaneGeometry> planes_;
  std::vector<CylinderGeometry> cylinders_;
};

}  // namespace chutelab::dem
