#include "chutelab/piv/mask.hpp"

#include <gtest/gtest.h>

#include "chutelab/piv/piv_grid.hpp"
#include "piv_test_util.hpp"

namespace chutelab::piv {
namespace {

TEST(Mask, MaskedHalfIsFlaggedAndTheOtherHalfUnchanged) {
  constexpr int w = 384, h = 192;
  chutelab::testing::ParticleImageOptions io;
  io.width = w;
  io.height = h;
  io.seed = 31;
  const auto truth = test_vortex(250.0, 96.0);
  const auto pair = chutelab::testing::make_particle_pair(io, truth);
  PivProcessor plain(PivOptions{}, w, h);
  PivProcessor masked(PivOptions{}, w, h);
  PixelMask mask(static_cast<std::size_t>(w) * h, 0);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w / 3; ++x) mask[static_cast<std::size_t>(y) * w + x] = 1;
  }
  masked.set_static_mask(mask);
  const PivField a = plain.process_pair(pair.a, pair.b);
  const PivField b = masked.process_pair(pair.a, pair.b);
  const Grid2D& g = b.field.grid;
  // Influence of the mask reaches at most a few nodes: the 32 px first pass, predictor
  // smoothing (one node) and interpolation (one node). Beyond 96 px nothing may change.
  constexpr double kReachPx = 96.0;
  int flagged = 0, compared = 0;
  for (int j = 0; j < g.ny; ++j) {
    for (int i = 0; i < g.nx; ++i) {
      const std::size_t k = g.index(i, j);
      const double x = g.x(i);
      if (x < w / 3.0 - 8.0) {  // more than half of the 16 px window masked
        EXPECT_EQ(csv_flag(b.field.status[k]), 2) << i << "," << j;
        ++flagged;
      } else if (x > w / 3.0 + kReachPx) {
        EXPECT_EQ(b.field.u[k], a.field.u[k]) << i << "," << j;
        EXPECT_EQ(b.field.v[k], a.field.v[k]) << i << "," << j;
        EXPECT_EQ(b.field.status[k], a.field.status[k]);
        ++compared;
      }
    }
  }
  EXPECT_GT(flagged, 0);
  EXPECT_GT(compared, 0);
  // Next to the mask the vectors are still good: masked pixels are left out of the windows.
  EXPECT_LE(field_errors(b.field, truth).rms, 0.05);
}

TEST(Mask, DryRegionsAreFoundFromTexture) {
  constexpr int w = 128, h = 64;
  chutelab::testing::ParticleImageOptions io;
  io.width = w;
  io.height = h;
  io.noise_fraction = 0.0;
  auto pair = chutelab::testing::make_particle_pair(io, [](double, double) {
    return std::array<double, 2>{1.0, 0.0};
  });
  for (int y = 0; y < h; ++y) {
    for (int x = 64; x < w; ++x) pair.a[static_cast<std::size_t>(y) * w + x] = 3.0f;  // bare base
  }
  const auto texture = local_texture(pair.a, w, h, 16);
  const PixelMask dry = dry_pixels(texture, 255.0, DryMaskOptions{DryMask::pair, 0.05});
  EXPECT_EQ(dry[static_cast<std::size_t>(32) * w + 100], 1);
  EXPECT_EQ(dry[static_cast<std::size_t>(32) * w + 20], 0);
  const Grid2D g = make_piv_grid(w, h, 16, 16);
  const auto nodes = node_mask(dry, w, g, 16);
  EXPECT_EQ(nodes[g.index(0, 1)], 0);
  EXPECT_EQ(nodes[g.index(g.nx - 1, 1)], 1);
}

TEST(Mask, MaskImageNonzeroIsExcluded) {
  Image m(4, 2, 1, PixelType::u8);
  m.at<std::uint8_t>(1, 0) = 255;
  m.at<std::uint8_t>(3, 1) = 1;
  EXPECT_EQ(pixel_mask_from_image(m), (PixelMask{0, 1, 0, 0, 0, 0, 0, 1}));
}

TEST(PivGrid, WindowsFitAndMarginsAreBalanced) {
  const Grid2D g = make_piv_grid(1080, 170, 16, 8);
  EXPECT_EQ(g.nx, 134);
  EXPECT_EQ(g.ny, 20);
  const int left = window_origin(g.x(0), 16);
  const int right = 1080 - (window_origin(g.x(g.nx - 1), 16) + 16);
  EXPECT_GE(left, 0);
  EXPECT_GE(right, 0);
  EXPECT_LE(std::abs(left - right), 1);
  EXPECT_EQ(window_step(32, 0.5), 16);
  EXPECT_EQ(window_step(16, 0.0), 16);
}

}  // namespace
}  // namespace chutelab::piv
