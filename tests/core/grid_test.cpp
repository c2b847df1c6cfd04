#include "chutelab/core/grid.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace chutelab {
namespace {

TEST(Grid2D, NodesAndIndexAreRowMajorXFastest) {
  const Grid2D g{4, 3, 8.0, 8.0, 16.0, 16.0};
  EXPECT_EQ(g.size(), 12u);
  EXPECT_EQ(g.index(3, 0), 3u);
  EXPECT_EQ(g.index(0, 1), 4u);
  EXPECT_DOUBLE_EQ(g.x(2), 40.0);
  EXPECT_DOUBLE_EQ(g.y(2), 40.0);
  const VectorField2D f = VectorField2D::zeros(g);
  EXPECT_EQ(f.u.size(), 12u);
  EXPECT_EQ(f.status.size(), 12u);
}

TEST(CellGrid3D, EveryCellCentreMapsBackToItsCell) {
  const CellGrid3D g{{3, 4, 5}, {-0.04, 0.0, 0.1}, {0.01, 0.003, 0.02}};
  std::size_t expected_index = 0;
  for (int k = 0; k < 5; ++k) {
    for (int j = 0; j < 4; ++j) {
      for (int i = 0; i < 3; ++i) {
        EXPECT_EQ(g.index(i, j, k), expected_index++);
        const auto c = g.cell_of(g.center(i, j, k));
        ASSERT_TRUE(c.has_value());
        EXPECT_EQ(*c, (std::array<int, 3>{i, j, k}));
      }
    }
  }
  EXPECT_EQ(expected_index, g.size());
}

TEST(CellGrid3D, PointsOutsideOrOnTheUpperFaceHaveNoCell) {
  const CellGrid3D g{{2, 2, 2}, {0, 0, 0}, {1, 1, 1}};
  EXPECT_TRUE(g.cell_of({0.0, 0.0, 0.0}).has_value());  // lower faces belong to the grid
  EXPECT_FALSE(g.cell_of({2.0, 0.5, 0.5}).has_value());
  EXPECT_FALSE(g.cell_of({-1e-12, 0.5, 0.5}).has_value());
  EXPECT_FALSE(g.cell_of({std::nan(""), 0.5, 0.5}).has_value());
  EXPECT_EQ(VectorField3D::zeros(g).z.size(), 8u);
}

}  // namespace
}  // namespace chutelab
