#include "chutelab/piv/piv_grid.hpp"

#include <algorithm>

#include "chutelab/core/error.hpp"

namespace chutelab::piv {

int window_step(int window, double overlap) {
  return std::max(1, static_cast<int>(std::lround(window * (1.0 - overlap))));
}

Grid2D make_piv_grid(int width, int height, int window, int step) {
  CHUTELAB_ASSERT(window <= width && window <= height && step >= 1);
  Grid2D g;
  g.nx = (width - window) / step + 1;
  g.ny = (height - window) / step + 1;
  g.dx = g.dy = step;
  // Split the pixels left over by the last window between both margins.
  const int left = (width - ((g.nx - 1) * step + window)) / 2;
  const int top = (height - ((g.ny - 1) * step + window)) / 2;
  g.x0 = left + 0.5 * (window - 1);
  g.y0 = top + 0.5 * (window - 1);
  return g;
}

}  // namespace chutelab::piv
