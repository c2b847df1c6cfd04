#pragma once
// Synthetic PIV image pairs with a known displacement field, for tests and benchmarks.
// Particles are Gaussian spots integrated exactly over each pixel's area (so sub-pixel
// positions are encoded without sampling bias); a particle's mid-position m is uniform, and
// it sits at m − d(m)/2 in frame A and m + d(m)/2 in frame B, so the truth at a node x is d(x)
// (centred in time, as symmetric deformation measures it).

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <random>
#include <vector>

namespace chutelab::testing {

struct ParticleImageOptions {
  int width = 256;
  int height = 256;
  double density_ppp = 0.04;     // particles per pixel
  double diameter_px = 2.8;      // e⁻² diameter, = 4σ
  double peak_intensity = 200;   // peak value of a particle's Gaussian
  double noise_fraction = 0.02;  // standard deviation of additive noise / peak_intensity
  // Fraction of the particles seen in only one frame (out-of-plane motion): each such particle
  // is in frame A only, and an unrelated one takes its place in frame B.
  double out_of_plane_loss = 0.0;
  unsigned seed = 1;
};

using DisplacementFn = std::function<std::array<double, 2>(double x, double y)>;

struct ImagePair {
  std::vector<float> a;
  std::vector<float> b;
};

// Adds one exactly pixel-integrated Gaussian spot centred at (cx, cy).
inline void add_particle(std::vector<float>& image, int width, int height, double cx, double cy,
                         double sigma, double peak) {
  const double r = 4.0 * sigma + 1.0;
  const int x0 = std::max(0, static_cast<int>(std::floor(cx - r)));
  const int x1 = std::min(width - 1, static_cast<int>(std::ceil(cx + r)));
  const int y0 = std::max(0, static_cast<int>(std::floor(cy - r)));
  const int y1 = std::min(height - 1, static_cast<int>(std::ceil(cy + r)));
  if (x0 > x1 || y0 > y1) return;
  const double s = 1.0 / (std::sqrt(2.0) * sigma);
  // ∫ over the pixel [i − ½, i + ½] of exp(−(x − c)²/2σ²), per axis.
  const auto mass = [&](int i, double c) {
    return 0.5 * (std::erf((i + 0.5 - c) * s) - std::erf((i - 0.5 - c) * s));
  };
  const double scale = peak * 2.0 * M_PI * sigma * sigma;
  double mx[64];
  const int nx = std::min(64, x1 - x0 + 1);
  for (int i = 0; i < nx; ++i) mx[i] = mass(x0 + i, cx);
  for (int y = y0; y <= y1; ++y) {
    const double my = mass(y, cy) * scale;
    float* row = image.data() + static_cast<std::size_t>(y) * width;
    for (int i = 0; i < nx; ++i) row[x0 + i] += static_cast<float>(my * mx[i]);
  }
}

inline ImagePair make_particle_pair(const ParticleImageOptions& o, const DisplacementFn& d) {
  std::mt19937_64 rng(o.seed);
  const double margin = 8.0;  // particles entering and leaving across the borders
  std::uniform_real_distribution<double> ux(-margin, o.width + margin);
  std::uniform_real_distribution<double> uy(-margin, o.height + margin);
  std::uniform_real_distribution<double> brightness(0.6, 1.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double area = (o.width + 2 * margin) * (o.height + 2 * margin);
  const auto count = static_cast<std::size_t>(std::lround(o.density_ppp * area));
  const double sigma = o.diameter_px / 4.0;
  ImagePair pair{std::vector<float>(static_cast<std::size_t>(o.width) * o.height, 0.0f),
                 std::vector<float>(static_cast<std::size_t>(o.width) * o.height, 0.0f)};
  for (std::size_t k = 0; k < count; ++k) {
    const double mx = ux(rng), my = uy(rng);
    const double peak = o.peak_intensity * brightness(rng);
    const auto [du, dv] = d(mx, my);
    add_particle(pair.a, o.width, o.height, mx - 0.5 * du, my - 0.5 * dv, sigma, peak);
    if (o.out_of_plane_loss > 0.0 && unit(rng) < o.out_of_plane_loss) {
      add_particle(pair.b, o.width, o.height, ux(rng), uy(rng), sigma, peak);
    } else {
      add_particle(pair.b, o.width, o.height, mx + 0.5 * du, my + 0.5 * dv, sigma, peak);
    }
  }
  std::normal_distribution<double> noise(0.0, o.noise_fraction * o.peak_intensity);
  for (auto* img : {&pair.a, &pair.b}) {
    for (float& v : *img) v += static_cast<float>(noise(rng));
  }
  return pair;
}

// Lamb–Oseen vortex centred at (cx, cy): tangential displacement
// Γ/(2πr)·(1 − exp(−r²/rc²)), counter-clockwise in image coordinates for Γ > 0.
inline DisplacementFn oseen_vortex(double cx, double cy, double gamma, double rc) {
  return [=](double x, double y) -> std::array<double, 2> {
    const double dx = x - cx, dy = y - cy;
    const double r2 = dx * dx + dy * dy;
    if (r2 < 1e-12) return {0.0, 0.0};
    const double factor = gamma / (2.0 * M_PI * r2) * (1.0 - std::exp(-r2 / (rc * rc)));
    return {-dy * factor, dx * factor};
  };
}

}  // namespace chutelab::testing
