// The PIV truth is what the camera sees. On a bed two layers deep the beads of the lower layer
// show between the top ones; PIV weighs each bead by the image it makes, so the truth weighs
// each by the sub-pixel rays it owns. An equal weight per visible bead would make the truth
// slower than what any camera records.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "../core/test_dir.hpp"
#include "chutelab/core/hdf5.hpp"
#include "chutelab/core/image_io.hpp"
#include "chutelab/data_synthetic/piv_scene.hpp"
#include "chutelab/piv/multipass.hpp"

namespace chutelab::synth {
namespace {

// Beads at least a diameter apart, by random sequential addition over [x0, x1] × [z0, z1].
std::vector<Eigen::Vector2d> random_layer(double x0, double x1, double z0, double z1, double d,
                                          std::size_t attempts, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> ux(x0, x1), uz(z0, z1);
  std::vector<Eigen::Vector2d> out;
  for (std::size_t k = 0; k < attempts; ++k) {
    const Eigen::Vector2d p(ux(rng), uz(rng));
    bool free = true;
    for (const auto& q : out) free = free && (q - p).squaredNorm() >= d * d;
    if (free) out.push_back(p);
  }
  return out;
}

// A dense layer: a hexagonal packing 5 % looser than touching, each bead jittered by up to 2 %
// of a diameter and one in ten left out, so that it is not a lattice PIV could mistake.
std::vector<Eigen::Vector2d> dense_layer(double x0, double x1, double z0, double z1, double d,
                                         std::mt19937_64& rng) {
  std::uniform_real_distribution<double> jitter(-0.02 * d, 0.02 * d), unit(0.0, 1.0);
  const double a = 1.05 * d, row = a * std::sqrt(3.0) / 2.0;
  std::vector<Eigen::Vector2d> out;
  for (int j = 0; x0 + j * row <= x1; ++j) {
    for (int i = 0; z0 + i * a <= z1; ++i) {
      if (unit(rng) < 0.1) continue;
      out.emplace_back(x0 + j * row + jitter(rng), z0 + (i + 0.5 * (j % 2)) * a + jitter(rng));
    }
  }
  return out;
}

// Uniform-flow PIV bias is ≤ 0.005–0.01 px (README); two populations 0.58 px apart within a
// window add the peak's own asymmetry, a few hundredths. The old definition is off by more.
constexpr double kAgreement_px = 0.03;
constexpr double kDefinitionsApart_px = 0.08;

TEST(PivTruth, OnATwoLayerBedIsWhatPivMeasures) {
  PivSceneOptions o;
  o.render = default_piv_render();
  o.render.read_noise = 0.0;  // the comparison is of the two definitions, not of noise
  o.render.photons_at_full_scale = 0.0;
  o.intrinsics.pixel_pitch_m = 12.152778e-6;  // the rig's 0.69 mm per px (examples/)
  o.intrinsics.width_px = 256;
  o.intrinsics.height_px = 128;
  o.intrinsics.cx_px = 127.5;
  o.intrinsics.cy_px = 63.5;
  o.piv_window = 16;
  const double d = o.bead_diameter_m, r = 0.5 * d;
  const double m_per_px = o.camera_height_m / o.intrinsics.focal_px();
  // The top layer slides at 2 m/s, the lower one at 1.2 m/s: 1.44 and 0.86 px in 0.5 ms, less
  // than half the top layer's bead spacing.
  o.dt_s = 0.5e-3;
  const double v_top = 2.0, v_low = 1.2;
  const double dt = o.dt_s;
  std::mt19937_64 rng(11);
  const double half_x = 0.5 * 128 * m_per_px + 4 * d, half_z = 0.5 * 256 * m_per_px + 4 * d;
  const auto low =
      random_layer(-half_x, half_x, o.camera_z_m - half_z, o.camera_z_m + half_z, d, 6000, rng);
  // Most of the lower layer shows as slivers between the beads above.
  const auto top =
      dense_layer(-half_x, half_x, o.camera_z_m - half_z, o.camera_z_m + half_z, d, rng);
  std::vector<FrameScene> frames(2);
  for (int f = 0; f < 2; ++f) {
    FrameScene& fs = frames[f];
    fs.time = f * dt;
    const auto add = [&](const std::vector<Eigen::Vector2d>& layer, double y, double v) {
      for (const auto& p : layer) {
        fs.id.push_back(static_cast<std::int64_t>(fs.id.size()));
        fs.species.push_back(0);
        fs.spheres.centre.emplace_back(p.x(), y, p.y() + v * fs.time);
        fs.spheres.velocity.emplace_back(0.0, 0.0, v);
        fs.spheres.radius.push_back(r);
        fs.spheres.tracer.push_back(0);
      }
    };
    add(low, r, v_low);
    add(top, r + 0.85 * d, v_top);  // resting in the hollows of the lower layer
  }
  chutelab::testing::TempDir dir;
  render_piv_frames(frames, o, dir.path(), "");

  // What PIV measures, 32 → 16 px with deformation (the defaults), on the rendered frames.
  const auto gray = [&](const char* name) {
    const Image g = to_gray_f32(read_image(dir / name));
    const auto s = g.samples<float>();
    return std::vector<float>(s.begin(), s.end());
  };
  const piv::PivProcessor processor(piv::PivOptions{}, 256, 128);
  const piv::PivField field =
      processor.process_pair(gray("frame_000000.png"), gray("frame_000001.png"));
  const H5Reader truth(dir / "truth.h5");
  const auto u_true = truth.read<double>("piv/u");
  ASSERT_EQ(u_true.size(), field.field.u.size());  // the same grid

  // Interior nodes only: a window at the image border sees beads enter and leave.
  const Grid2D& g = processor.grid();
  double piv_sum = 0.0, truth_sum = 0.0;
  int nodes = 0;
  for (int j = 1; j + 1 < g.ny; ++j) {
    for (int i = 1; i + 1 < g.nx; ++i) {
      const std::size_t k = g.index(i, j);
      if (field.field.status[k] != 0 || std::isnan(u_true[k])) continue;
      piv_sum += field.field.u[k];
      truth_sum += u_true[k];
      ++nodes;
    }
  }
  ASSERT_GT(nodes, 50);
  const double piv_mean = piv_sum / nodes, truth_mean = truth_sum / nodes;

  // The equal-weight mean over the beads seen in both frames: the old definition.
  const auto proj_a = truth.read<double>("frames/000000/projected");
  const auto proj_b = truth.read<double>("frames/000001/projected");
  const auto vis_a = truth.read<std::uint8_t>("frames/000000/visible");
  const auto vis_b = truth.read<std::uint8_t>("frames/000001/visible");
  double equal_sum = 0.0;
  int seen = 0;
  for (std::size_t b = 0; b < vis_a.size(); ++b) {
    const double x = proj_a[2 * b], y = proj_a[2 * b + 1];
    if (!vis_a[b] || !vis_b[b] || x < 24 || x > 232 || y < 16 || y > 112) continue;
    equal_sum += proj_b[2 * b] - proj_a[2 * b];
    ++seen;
  }
  const double equal_mean = equal_sum / seen;
  const double top_px = v_top * dt / m_per_px, low_px = v_low * dt / m_per_px;
  std::printf("two layers: top %.3f px, lower %.3f px; PIV %.3f, truth %.3f, equal weight %.3f\n",
              top_px, low_px, piv_mean, truth_mean, equal_mean);
  // Both layers are seen, the top one most: the measurement lies between them, nearer the top.
  EXPECT_GT(piv_mean, 0.5 * (low_px + top_px));
  EXPECT_LT(piv_mean, top_px);
  // The scene tells the definitions apart: counting the lower beads as whole beads is slower
  // than what the camera records by more than twice PIV's own bias on uniform flows
  // (≤ 0.01 px at these noise-free images, README) plus the margin below.
  EXPECT_LT(equal_mean, piv_mean - kDefinitionsApart_px);
  // The ray-weighted truth agrees with the measurement within that margin.
  EXPECT_NEAR(truth_mean, piv_mean, kAgreement_px);
}

}  // namespace
}  // namespace chutelab::synth
