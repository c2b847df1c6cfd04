#pragma once
// Grids and the fields on them: 2D node grids (PIV vectors, binned surface velocities) and 3D
// cell grids (DEM averages, PTV binning, validation). Plain aggregates; storage is row-major with
// x fastest, as index() says.

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

namespace chutelab {

// Nodes at (x0 + i*dx, y0 + j*dy), i < nx, j < ny. Units are the user's (px or m).
struct Grid2D {
  int nx = 0;
  int ny = 0;
  double x0 = 0.0;
  double y0 = 0.0;
  double dx = 1.0;
  double dy = 1.0;

  std::size_t size() const { return static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny); }
  double x(int i) const { return x0 + i * dx; }
  double y(int j) const { return y0 + j * dy; }
  std::size_t index(int i, int j) const {
    return static_cast<std::size_t>(j) * static_cast<std::size_t>(nx) + static_cast<std::size_t>(i);
  }
  friend bool operator==(const Grid2D&, const Grid2D&) = default;
};

// A vector (u, v) and a status word per node. What the status bits mean belongs to the method
// that fills the field (PIV keeps its rejection reasons there); 0 always means "valid".
struct VectorField2D {
  Grid2D grid;
  std::vector<double> u;
  std::vector<double> v;
  std::vector<std::uint32_t> status;

  static VectorField2D zeros(const Grid2D& grid);
  std::size_t size() const { return grid.size(); }
};

struct ScalarField2D {
  Grid2D grid;
  std::vector<double> value;
  static ScalarField2D zeros(const Grid2D& grid);
};

// Cells [origin + k*spacing, origin + (k+1)*spacing) along each axis; n cells per axis.
struct CellGrid3D {
  std::array<int, 3> n{0, 0, 0};
  std::array<double, 3> origin{0.0, 0.0, 0.0};
  std::array<double, 3> spacing{1.0, 1.0, 1.0};

  std::size_t size() const {
    return static_cast<std::size_t>(n[0]) * static_cast<std::size_t>(n[1]) *
           static_cast<std::size_t>(n[2]);
  }
  std::size_t index(int i, int j, int k) const {
    return (static_cast<std::size_t>(k) * static_cast<std::size_t>(n[1]) +
            static_cast<std::size_t>(j)) *
               static_cast<std::size_t>(n[0]) +
           static_cast<std::size_t>(i);
  }
  std::array<double, 3> center(int i, int j, int k) const {
    return {origin[0] + (i + 0.5) * spacing[0], origin[1] + (j + 0.5) * spacing[1],
            origin[2] + (k + 0.5) * spacing[2]};
  }
  // The cell holding point p, or nothing if p lies outside the grid (upper faces excluded).
  std::optional<std::array<int, 3>> cell_of(const std::array<double, 3>& p) const;
  friend bool operator==(const CellGrid3D&, const CellGrid3D&) = default;
};

struct ScalarField3D {
  CellGrid3D grid;
  std::vector<double> value;
  static ScalarField3D zeros(const CellGrid3D& grid);
};

// Components stored as separate arrays (structure of arrays).
struct VectorField3D {
  CellGrid3D grid;
  std::vector<double> x;
  std::vector<double> y;
  std::vector<double> z;
  static VectorField3D zeros(const CellGrid3D& grid);
};

}  // namespace chutelab
