#include "chutelab/piv/uncertainty.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "chutelab/core/error.hpp"

namespace chutelab::piv {

namespace {

// dst[x] = src[(x + shift) mod m]: a row read at a wrapped offset, as two straight copies.
void rotated_row(const float* src, int m, int shift, float* dst) {
  const int s = ((shift % m) + m) % m;
  std::copy(src + s, src + m, dst);
  std::copy(src, src + s, dst + (m - s));
}

}  // namespace

void asymmetry_products(std::span<const float> a, std::span<const float> b, int m, int sx, int sy,
                        int ex, int ey, std::span<float> out) {
  const auto wrap = [m](int k) { return ((k % m) + m) % m; };
  thread_local std::vector<float> rows;
  rows.resize(3 * static_cast<std::size_t>(m));
  float* const ae = rows.data();  // a(i + e)
  float* const bs = ae + m;       // b(i + s)
  float* const bse = bs + m;      // b(i + s + e)
  for (int y = 0; y < m; ++y) {
    const float* a0 = a.data() + static_cast<std::size_t>(y) * m;
    rotated_row(a.data() + static_cast<std::size_t>(wrap(y + ey)) * m, m, ex, ae);
    rotated_row(b.data() + static_cast<std::size_t>(wrap(y + sy)) * m, m, sx, bs);
    rotated_row(b.data() + static_cast<std::size_t>(wrap(y + sy + ey)) * m, m, sx + ex, bse);
    float* row = out.data() + static_cast<std::size_t>(y) * m;
#pragma omp simd
    for (int x = 0; x < m; ++x) row[x] = a0[x] * bse[x] - ae[x] * bs[x];
  }
}

// Bartlett weights make the quadratic form a sum of squared box sums: with boxes of side
// b = lag + 1, Σₖ (Σ_{j ∈ box(k)} xⱼ)² counts each pair (i, j) b − |i − j| times per axis, so
// Σᵢⱼ w(i − j) xᵢ xⱼ = Σₖ Sₖ² / b²: O(m² b) in vector loops.
double lag_window_variance(std::span<const float> x, int m, int lag, std::span<float> scratch) {
  CHUTELAB_ASSERT(lag >= 0 && x.size() >= static_cast<std::size_t>(m) * m &&
                  scratch.size() >= static_cast<std::size_t>(m) * m);
  const int box = std::min(lag, (m - 1) / 2) + 1;  // never count a lag twice around the torus
  thread_local std::vector<float> twice, column;
  twice.resize(2 * static_cast<std::size_t>(m));
  column.resize(static_cast<std::size_t>(m));
  // Box sums along each row (wrapping), from the row read twice over.
  for (int y = 0; y < m; ++y) {
    const float* row = x.data() + static_cast<std::size_t>(y) * m;
    std::copy(row, row + m, twice.data());
    std::copy(row, row + m, twice.data() + m);
    float* sums = scratch.data() + static_cast<std::size_t>(y) * m;
    std::fill(sums, sums + m, 0.0f);
    for (int d = 0; d < box; ++d) {
      const float* from = twice.data() + d;
#pragma omp simd
      for (int k = 0; k < m; ++k) sums[k] += from[k];
    }
  }
  // Box sums of those down the columns, squared and summed.
  double total = 0.0;
  float* const c = column.data();
  for (int k = 0; k < m; ++k) {
    std::fill(c, c + m, 0.0f);
    for (int d = 0; d < box; ++d) {
      const int r = k + d < m ? k + d : k + d - m;
      const float* from = scratch.data() + static_cast<std::size_t>(r) * m;
#pragma omp simd
      for (int i = 0; i < m; ++i) c[i] += from[i];
    }
    float row_total = 0.0f;
#pragma omp simd reduction(+ : row_total)
    for (int i = 0; i < m; ++i) row_total += c[i] * c[i];
    total += row_total;
  }
  return total / (static_cast<double>(box) * box);
}

FitSensitivity fit_sensitivity(const std::array<double, 3>& s, double lag_per_width) {
  FitSensitivity out;
  const double l = s[0], c = s[1], r = s[2];
  // ∂offset/∂δ for R → R + δ/2, L → L − δ/2, from the fit of subpixel_offset.
  if (l > 0.0 && c > 0.0 && r > 0.0) {
    const double ll = std::log(l), lc = std::log(c), lr = std::log(r);
    const double curvature = 2.0 * lc - ll - lr;  // Gaussian peak: 1/σc²
    const double d = -2.0 * curvature, n = ll - lr;
    if (d < 0.0) {
      out.per_asymmetry = 0.5 * std::abs((d + 2.0 * n) / r + (d - 2.0 * n) / l) / (d * d);
      out.lag = std::clamp(static_cast<int>(std::ceil(lag_per_width / std::sqrt(curvature))), 1, 8);
      return out;
    }
  }
  const double d = 2.0 * (l - 2.0 * c + r);  // parabolic fit: offset = (L − R)/D
  out.per_asymmetry = d < 0.0 ? 1.0 / std::abs(d) : 0.0;
  out.lag = std::clamp(static_cast<int>(std::ceil(lag_per_width)), 1, 8);  // σc unknown: ~1 px
  return out;
}

AsymmetryVariance asymmetry_variance(std::span<const float> a, std::span<const float> b, int m,
                                     int sx, int sy, int lag_x, int lag_y) {
  const std::size_t m2 = static_cast<std::size_t>(m) * m;
  thread_local std::vector<float> products, scratch;
  if (products.size() < m2) {
    products.resize(m2);
    scratch.resize(m2);
  }
  AsymmetryVariance out;
  asymmetry_products(a, b, m, sx, sy, 1, 0, products);
  out.x = lag_window_variance(products, m, lag_x, scratch);
  asymmetry_products(a, b, m, sx, sy, 0, 1, products);
  out.y = lag_window_variance(products, m, lag_y, scratch);
  return out;
}

CorrelationPeak samples_at_zero(std::span<const float> plane, int m) {
  CorrelationPeak p;
  const std::size_t mm = static_cast<std::size_t>(m);
  p.x_samples = {plane[mm - 1], plane[0], plane[1]};
  p.y_samples = {plane[(mm - 1) * mm], plane[0], plane[mm]};
  return p;
}

VectorUncertainty correlation_statistics(std::span<const float> a, std::span<const float> b, int m,
                                         const CorrelationPeak& peak, double lag_per_width) {
  const FitSensitivity fx = fit_sensitivity(peak.x_samples, lag_per_width);
  const FitSensitivity fy = fit_sensitivity(peak.y_samples, lag_per_width);
  const AsymmetryVariance var = asymmetry_variance(a, b, m, peak.sx, peak.sy, fx.lag, fy.lag);
  return {fx.per_asymmetry * std::sqrt(var.x), fy.per_asymmetry * std::sqrt(var.y)};
}

}  // namespace chutelab::piv
