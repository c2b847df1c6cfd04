#pragma once
// Points binned by (x, z) cells (a bed is thin in y): the particles near a prediction, for the
// tracker's links and the recovery's covered test. Private to ptv/src.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

namespace chutelab::ptv {

class PointIndex {
 public:
  PointIndex(const std::vector<Eigen::Vector3d>& points, double cell)
      : points_(&points), cell_(cell) {
    keyed_.reserve(points.size());
    for (std::size_t i = 0; i < points.size(); ++i)
      keyed_.push_back(
          {key(cell_of(points[i].x()), cell_of(points[i].z())), static_cast<std::int32_t>(i)});
    std::sort(keyed_.begin(), keyed_.end());
  }
  template <class F>
  void for_each_near(const Eigen::Vector3d& p, double radius, F&& f) const {
    const std::int64_t x0 = cell_of(p.x() - radius), x1 = cell_of(p.x() + radius);
    const std::int64_t z0 = cell_of(p.z() - radius), z1 = cell_of(p.z() + radius);
    // A row of cells has consecutive keys: one search per row, then a walk along it, in the
    // order of the cells and, within a cell, of the points.
    for (std::int64_t cz = z0; cz <= z1; ++cz) {
      const std::int64_t last = key(x1, cz);
      auto it = std::lower_bound(keyed_.begin(), keyed_.end(),
                                 std::pair<std::int64_t, std::int32_t>{key(x0, cz), -1});
      for (; it != keyed_.end() && it->first <= last; ++it) {
        const double d = ((*points_)[it->second] - p).norm();
        if (d <= radius) f(it->second, d);
      }
    }
  }

 private:
  std::int64_t cell_of(double v) const { return static_cast<std::int64_t>(std::floor(v / cell_)); }
  static std::int64_t key(std::int64_t cx, std::int64_t cz) { return cz * 1000003 + cx; }
  const std::vector<Eigen::Vector3d>* points_;
  double cell_;
  std::vector<std::pair<std::int64_t, std::int32_t>> keyed_;
};

}  // namespace chutelab::ptv
