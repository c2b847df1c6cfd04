#pragma once
#include <cmath>

#include "chutelab/core/grid.hpp"

namespace chutelab::piv {

// Step between window centres for a window and overlap: round(window·(1 − overlap)), ≥ 1.
int window_step(int window, double overlap);

// Nodes at the centres of all windows that fit the image, the grid centred so that the margins
// left and right (top and bottom) differ by at most one pixel. A window of side N at node
// (x, y) covers pixels x − (N−1)/2 … x + (N−1)/2: its centre is a half-integer for even N.
Grid2D make_piv_grid(int width, int height, int window, int step);

// Left (top) pixel of the window whose centre is c.
inline int window_origin(double c, int window) {
  return static_cast<int>(std::lround(c - 0.5 * (window - 1)));  // integral by construction
}

}  // namespace chutelab::piv
