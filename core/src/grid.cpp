#include "chutelab/core/grid.hpp"

#include <cmath>

namespace chutelab {

VectorField2D VectorField2D::zeros(const Grid2D& grid) {
  return {grid, std::vector<double>(grid.size(), 0.0), std::vector<double>(grid.size(), 0.0),
          std::vector<std::uint32_t>(grid.size(), 0u)};
}

ScalarField2D ScalarField2D::zeros(const Grid2D& grid) {
  return {grid, std::vector<double>(grid.size(), 0.0)};
}

std::optional<std::array<int, 3>> CellGrid3D::cell_of(const std::array<double, 3>& p) const {
  std::array<int, 3> c{};
  for (int a = 0; a < 3; ++a) {
    const double f = std::floor((p[a] - origin[a]) / spacing[a]);
    if (!(f >= 0.0) || f >= n[a]) return std::nullopt;  // also rejects NaN
    c[a] = static_cast<int>(f);
  }
  return c;
}

ScalarField3D ScalarField3D::zeros(const CellGrid3D& grid) {
  return {grid, std::vector<double>(grid.size(), 0.0)};
}

VectorField3D VectorField3D::zeros(const CellGrid3D& grid) {
  return {grid, std::vector<double>(grid.size(), 0.0), std::vector<double>(grid.size(), 0.0),
          std::vector<double>(grid.size(), 0.0)};
}

}  // namespace chutelab
