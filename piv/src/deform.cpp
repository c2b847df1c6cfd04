#include "chutelab/piv/deform.hpp"

#include <algorithm>
#include <cmath>

#include "chutelab/core/error.hpp"

namespace chutelab::piv {
namespace {

int mirror(int k, int n) {
  if (n == 1) return 0;
  const int period = 2 * n - 2;
  k %= period;
  if (k < 0) k += period;
  return k < n ? k : period - k;
}

// Stencil weights for samples floor(x)−1 … floor(x)+2 at fraction t (4-tap kernels).
inline void weights4(Interpolation method, float t, float w[4]) {
  const float t2 = t * t, t3 = t2 * t;
  if (method == Interpolation::bspline3) {
    const float s = 1.0f - t;
    w[0] = s * s * s / 6.0f;
    w[1] = (3.0f * t3 - 6.0f * t2 + 4.0f) / 6.0f;
    w[2] = (-3.0f * t3 + 3.0f * t2 + 3.0f * t + 1.0f) / 6.0f;
    w[3] = t3 / 6.0f;
  } else {  // Keys (1981), a = −0.5
    w[0] = -0.5f * t3 + t2 - 0.5f * t;
    w[1] = 1.5f * t3 - 2.5f * t2 + 1.0f;
    w[2] = -1.5f * t3 + 2.0f * t2 + 0.5f * t;
    w[3] = 0.5f * t3 - 0.5f * t2;
  }
}

// Quintic B-spline weights for samples floor(x)−2 … floor(x)+3: β⁵(t + 2 − k), expanded from
// β⁵(x) = (1/120) Σₖ (−1)ᵏ C(6,k) (x + 3 − k)₊⁵ on [0, 1).
inline void weights6(float t, float w[6]) {
  const float t2 = t * t, t3 = t2 * t, t4 = t3 * t, t5 = t4 * t;
  const float s = 1.0f - t, s2 = s * s;
  constexpr float k = 1.0f / 120.0f;
  w[0] = k * s2 * s2 * s;
  w[1] = k * (26.0f - 50.0f * t + 20.0f * t2 + 20.0f * t3 - 20.0f * t4 + 5.0f * t5);
  w[2] = k * (66.0f - 60.0f * t2 + 30.0f * t4 - 10.0f * t5);
  w[3] = k * (26.0f + 50.0f * t + 20.0f * t2 - 20.0f * t3 - 20.0f * t4 + 10.0f * t5);
  w[4] = k * (1.0f + 5.0f * t + 10.0f * t2 + 10.0f * t3 + 5.0f * t4 - 5.0f * t5);
  w[5] = k * t5;
}

// One causal + anti-causal pass of the recursive filter 1/((1 − z q)(1 − z/q)) with mirror
// boundaries (Unser 1999); the gain is applied by the caller.
void apply_pole(std::span<double> c, double z) {
  const std::size_t n = c.size();
  const std::size_t horizon =
      static_cast<std::size_t>(std::ceil(std::log(1e-12) / std::log(std::abs(z))));
  double sum = 0.0;
  if (horizon < n) {  // z^k has decayed below 1e-12: the truncated sum is exact enough
    double zk = 1.0;
    for (std::size_t k = 0; k < horizon; ++k) {
      sum += zk * c[k];
      zk *= z;
    }
  } else {
    // Exact start for the mirror extension (period P = 2n − 2):
    // c⁺[0] = [s₀ + z^{n−1} s_{n−1} + Σ_{m=1}^{n−2} (z^m + z^{P−m}) s_m] / (1 − z^P).
    const double p = static_cast<double>(2 * n - 2);
    sum = c[0] + std::pow(z, static_cast<double>(n - 1)) * c[n - 1];
    for (std::size_t m = 1; m + 1 < n; ++m) {
      sum += (std::pow(z, static_cast<double>(m)) + std::pow(z, p - static_cast<double>(m))) * c[m];
    }
    sum /= 1.0 - std::pow(z, p);
  }
  c[0] = sum;
  for (std::size_t k = 1; k < n; ++k) c[k] += z * c[k - 1];
  c[n - 1] = (z / (z * z - 1.0)) * (z * c[n - 2] + c[n - 1]);
  for (std::size_t k = n - 1; k-- > 0;) c[k] = z * (c[k + 1] - c[k]);
}

}  // namespace

void bspline_prefilter_line(std::span<double> c, int degree) {
  CHUTELAB_ASSERT(degree == 3 || degree == 5);
  if (c.size() < 2) return;
  // Poles: z² + 4z + 1 = 0 (cubic); z⁴ + 26z³ + 66z² + 26z + 1 = 0 (quintic), which with
  // s = z + 1/z is s² + 26s + 64 = 0, s = −13 ± √105.
  double poles[2];
  int count = 0;
  if (degree == 3) {
    poles[count++] = std::sqrt(3.0) - 2.0;
  } else {
    for (double s : {-13.0 + std::sqrt(105.0), -13.0 - std::sqrt(105.0)}) {
      poles[count++] = 0.5 * (s + std::sqrt(s * s - 4.0));
    }
  }
  double gain = 1.0;
  for (int p = 0; p < count; ++p) gain *= (1.0 - poles[p]) * (1.0 - 1.0 / poles[p]);
  for (double& v : c) v *= gain;
  for (int p = 0; p < count; ++p) apply_pole(c, poles[p]);
}

void prepare_resampling(std::span<const float> image, int width, int height, Interpolation method,
                        ResamplingImage& out) {
  CHUTELAB_ASSERT(image.size() == static_cast<std::size_t>(width) * height);
  constexpr int P = ResamplingImage::kPad;
  out.width = width;
  out.height = height;
  out.method = method;
  const int stride = width + 2 * P;
  out.data.resize(static_cast<std::size_t>(stride) * (height + 2 * P));
  std::vector<double> core(static_cast<std::size_t>(width) * height);
  for (std::size_t k = 0; k < core.size(); ++k) core[k] = image[k];
  if (method != Interpolation::bicubic) {
    const int degree = method == Interpolation::bspline5 ? 5 : 3;
    for (int y = 0; y < height; ++y) {
      bspline_prefilter_line(
          {core.data() + static_cast<std::size_t>(y) * width, static_cast<std::size_t>(width)},
          degree);
    }
    std::vector<double> column(static_cast<std::size_t>(height));
    for (int x = 0; x < width; ++x) {
      for (int y = 0; y < height; ++y) column[y] = core[static_cast<std::size_t>(y) * width + x];
      bspline_prefilter_line(column, degree);
      for (int y = 0; y < height; ++y) core[static_cast<std::size_t>(y) * width + x] = column[y];
    }
  }
  for (int y = -P; y < height + P; ++y) {
    const int sy = mirror(y, height);
    float* row = out.data.data() + static_cast<std::size_t>(y + P) * stride;
    for (int x = -P; x < width + P; ++x) {
      row[x + P] =
          static_cast<float>(core[static_cast<std::size_t>(sy) * width + mirror(x, width)]);
    }
  }
}

float ResamplingImage::sample(double x, double y) const {
  x = std::clamp(x, -1.0, static_cast<double>(width));
  y = std::clamp(y, -1.0, static_cast<double>(height));
  const double fx = std::floor(x), fy = std::floor(y);
  const int ix = static_cast<int>(fx), iy = static_cast<int>(fy);
  const float tx = static_cast<float>(x - fx), ty = static_cast<float>(y - fy);
  const int s = stride();
  if (method == Interpolation::bspline5) {
    float wx[6], wy[6];
    weights6(tx, wx);
    weights6(ty, wy);
    const float* base = data.data() + static_cast<std::size_t>(iy - 2 + kPad) * s + (ix - 2 + kPad);
    float value = 0.0f;
    for (int j = 0; j < 6; ++j) {
      const float* row = base + static_cast<std::size_t>(j) * s;
      float r = 0.0f;
      for (int i = 0; i < 6; ++i) r += wx[i] * row[i];
      value += wy[j] * r;
    }
    return value;
  }
  float wx[4], wy[4];
  weights4(method, tx, wx);
  weights4(method, ty, wy);
  const float* base = data.data() + static_cast<std::size_t>(iy - 1 + kPad) * s + (ix - 1 + kPad);
  float value = 0.0f;
  for (int j = 0; j < 4; ++j) {
    const float* row = base + static_cast<std::size_t>(j) * s;
    value += wy[j] * (wx[0] * row[0] + wx[1] * row[1] + wx[2] * row[2] + wx[3] * row[3]);
  }
  return value;
}

void PredictorField::at(double x, double y, double& u, double& v) const {
  const Grid2D& g = field_->grid;
  const auto locate = [](double p, double p0, double dp, int n, int& i, double& t) {
    if (n == 1) {
      i = 0;
      t = 0.0;
      return;
    }
    const double f = std::clamp((p - p0) / dp, 0.0, static_cast<double>(n - 1));
    i = std::min(static_cast<int>(f), n - 2);
    t = f - i;
  };
  int i = 0, j = 0;
  double tx = 0.0, ty = 0.0;
  locate(x, g.x0, g.dx, g.nx, i, tx);
  locate(y, g.y0, g.dy, g.ny, j, ty);
  const int i1 = g.nx == 1 ? 0 : i + 1;
  const int j1 = g.ny == 1 ? 0 : j + 1;
  const std::size_t k00 = g.index(i, j), k10 = g.index(i1, j), k01 = g.index(i, j1),
                    k11 = g.index(i1, j1);
  const auto lerp2 = [&](const std::vector<double>& f) {
    return (1 - ty) * ((1 - tx) * f[k00] + tx * f[k10]) + ty * ((1 - tx) * f[k01] + tx * f[k11]);
  };
  u = lerp2(field_->u);
  v = lerp2(field_->v);
}

void deform_symmetric(const ResamplingImage& a, const ResamplingImage& b,
                      const PredictorField& predictor, std::span<float> out_a,
                      std::span<float> out_b) {
  const int w = a.width, h = a.height;
  CHUTELAB_ASSERT(b.width == w && b.height == h);
  CHUTELAB_ASSERT(out_a.size() == static_cast<std::size_t>(w) * h && out_b.size() == out_a.size());
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      double u = 0.0, v = 0.0;
      predictor.at(x, y, u, v);
      const std::size_t k = static_cast<std::size_t>(y) * w + x;
      out_a[k] = a.sample(x - 0.5 * u, y - 0.5 * v);
      out_b[k] = b.sample(x + 0.5 * u, y + 0.5 * v);
    }
  }
}

}  // namespace chutelab::piv
