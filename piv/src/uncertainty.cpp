#include "chutelab/piv/uncertainty.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <type_traits>
#include <vector>

#include "chutelab/core/error.hpp"
#include "window_side.hpp"

namespace chutelab::piv {

namespace {

// out[x] = p[x]·q[(x + cq) mod m] − r[(x + cr) mod m]·t[(x + ct) mod m] for x in [0, m), in
// runs of x where no index wraps, each a plain vector loop (no copies, no modulo per pixel).
template <int M>
void product_difference_row(const float* p, const float* q, int cq, const float* r, int cr,
                            const float* t, int ct, int m_runtime, float* out) {
  const int m = M > 0 ? M : m_runtime;
  int x = 0;
  while (x < m) {
    // The run ends where the first of the three shifted indices wraps.
    const int iq = (x + cq) % m, ir = (x + cr) % m, it = (x + ct) % m;
    const int end = std::min({m, x + (m - iq), x + (m - ir), x + (m - it)});
    const float* qq = q + iq - x;
    const float* rr = r + ir - x;
    const float* tt = t + it - x;
#pragma omp simd
    for (int k = x; k < end; ++k) out[k] = p[k] * qq[k] - rr[k] * tt[k];
    x = end;
  }
}

}  // namespace

namespace {

using detail::with_window_side;

// The fixed sides: the two windows with every row continued periodically to 2M columns, made
// once per window pair, so each shifted row is one contiguous M-wide load and a row of
// products one vector loop (the runs between wraps cost 9 % of a pair).
template <int M>
struct PeriodicWindows {
  float rows[2][M][2 * M];

  PeriodicWindows(std::span<const float> a, std::span<const float> b) {
    for (int y = 0; y < M; ++y) {
      for (int w = 0; w < 2; ++w) {
        const float* src = (w == 0 ? a : b).data() + static_cast<std::size_t>(y) * M;
        std::memcpy(rows[w][y], src, M * sizeof(float));
        std::memcpy(rows[w][y] + M, src, M * sizeof(float));
      }
    }
  }

  // a(i)·b(i + s + e) − a(i + e)·b(i + s), as asymmetry_products.
  void products(int sx, int sy, int ex, int ey, std::span<float> out) const {
    const auto wrap = [](int k) { return ((k % M) + M) % M; };
    const int cse = wrap(sx + ex), ce = wrap(ex), cs = wrap(sx);
    for (int y = 0; y < M; ++y) {
      const float* a0 = rows[0][y];
      const float* ae = rows[0][wrap(y + ey)] + ce;
      const float* bs = rows[1][wrap(y + sy)] + cs;
      const float* bse = rows[1][wrap(y + sy + ey)] + cse;
      float* o = out.data() + static_cast<std::size_t>(y) * M;
#pragma omp simd
      for (int x = 0; x < M; ++x) o[x] = a0[x] * bse[x] - ae[x] * bs[x];
    }
  }
};

template <int M>
void asymmetry_products_for(std::span<const float> a, std::span<const float> b, int m_runtime,
                            int sx, int sy, int ex, int ey, std::span<float> out) {
  const int m = M > 0 ? M : m_runtime;
  const auto wrap = [m](int k) { return ((k % m) + m) % m; };
  if constexpr (M > 0) {
    PeriodicWindows<M>(a, b).products(sx, sy, ex, ey, out);
    return;
  }
  for (int y = 0; y < m; ++y) {
    const float* a0 = a.data() + static_cast<std::size_t>(y) * m;
    const float* ae = a.data() + static_cast<std::size_t>(wrap(y + ey)) * m;
    const float* bs = b.data() + static_cast<std::size_t>(wrap(y + sy)) * m;
    const float* bse = b.data() + static_cast<std::size_t>(wrap(y + sy + ey)) * m;
    // a(i)·b(i + s + e) − a(i + e)·b(i + s)
    product_difference_row<M>(a0, bse, wrap(sx + ex), ae, wrap(ex), bs, wrap(sx), m,
                              out.data() + static_cast<std::size_t>(y) * m);
  }
}

}  // namespace

void asymmetry_products(std::span<const float> a, std::span<const float> b, int m, int sx, int sy,
                        int ex, int ey, std::span<float> out) {
  with_window_side(m, [&](auto side) {
    asymmetry_products_for<decltype(side)::value>(a, b, m, sx, sy, ex, ey, out);
  });
}

// The lag windows are separable sums of box sums on the torus, O(m² b) in whole-row vector
// loops, with boxes of side b ≤ m.
namespace {

// sums[k][i] = Σ of x over the (2L + 1)² box centred on (i, k), indices wrapping. Pass 1 sums
// down the columns into rows padded by L on either side (stride m + 2L) for pass 2's shifted
// loads. Pass 1 is written whole before pass 2 reads it: loads of just-stored, differently
// aligned data stall on store forwarding and once cost half the time.
template <int M>
void centred_box_sums(const float* x, int m_runtime, int L, float* cols, float* sums) {
  const int m = M > 0 ? M : m_runtime;
  const int stride = m + 2 * L;
  for (int k = 0; k < m; ++k) {  // pass 1, down the columns
    float* c = cols + static_cast<std::size_t>(k) * stride + L;
    const int top = k - L < 0 ? k - L + m : k - L;
    const float* first = x + static_cast<std::size_t>(top) * m;
    if constexpr (M > 0) {  // a local row the compiler keeps in registers over the box
      float acc[M];
#pragma GCC unroll 64
      for (int i = 0; i < M; ++i) acc[i] = first[i];
      for (int d = 1; d <= 2 * L; ++d) {
        const int r = top + d < m ? top + d : top + d - m;
        const float* row = x + static_cast<std::size_t>(r) * m;
#pragma GCC unroll 64
        for (int i = 0; i < M; ++i) acc[i] += row[i];
      }
#pragma GCC unroll 64
      for (int i = 0; i < M; ++i) c[i] = acc[i];
    } else {
#pragma omp simd
      for (int i = 0; i < m; ++i) c[i] = first[i];
      for (int d = 1; d <= 2 * L; ++d) {
        const int r = top + d < m ? top + d : top + d - m;
        const float* row = x + static_cast<std::size_t>(r) * m;
#pragma omp simd
        for (int i = 0; i < m; ++i) c[i] += row[i];
      }
    }
    for (int j = 0; j < L; ++j) {  // the wrapped columns on either side
      c[-L + j] = c[m - L + j];
      c[m + j] = c[j];
    }
  }
  for (int k = 0; k < m; ++k) {  // pass 2, along the rows from shifted loads
    const float* c = cols + static_cast<std::size_t>(k) * stride;
    float* out = sums + static_cast<std::size_t>(k) * m;
#pragma omp simd
    for (int i = 0; i < m; ++i) out[i] = c[i];
    for (int d = 1; d <= 2 * L; ++d) {
#pragma omp simd
      for (int i = 0; i < m; ++i) out[i] += c[i + d];
    }
  }
}

// Flat weights out to lag L: Σᵢ xᵢ·Cᵢ with Cᵢ the sum over the (2L + 1)² box centred on i. The
// same boxes count the independent contributions: a compact blob of products lies in (2L + 1)²
// of them with the same sum, so the participation ratio (Σ C²)²/Σ C⁴ over (2L + 1)² is the
// number of blobs of equal weight. The sums run flat over the plane (no reduction per row), and
// C is scaled by 1/max|C| before its powers: windows are not normalised, and 16-bit frames give
// C ~ 1e10, whose fourth power overflows a float.
template <int M>
LagWindowEstimate flat_top_for(std::span<const float> x, int m_runtime, int lag,
                               std::span<float> scratch) {
  const int m = M > 0 ? M : m_runtime;
  const int L = std::min(lag, (m - 1) / 2);
  const int m2 = m * m;
  float* const sums = scratch.data();
  centred_box_sums<M>(x.data(), m, L, scratch.data() + m2, sums);
  const float* const xs = x.data();
  float total = 0.0f, largest = 0.0f;
#pragma omp simd reduction(+ : total) reduction(max : largest)
  for (int k = 0; k < m2; ++k) {
    total += xs[k] * sums[k];
    const float size = std::abs(sums[k]);
    largest = size > largest ? size : largest;
  }
  if (!(largest > 0.0f)) return {total, 0.0, 0.0};
  const float scale = 1.0f / largest;
  float square = 0.0f, fourth = 0.0f;
#pragma omp simd reduction(+ : square, fourth)
  for (int k = 0; k < m2; ++k) {
    const float c = sums[k] * scale;
    const float c2 = c * c;
    square += c2;
    fourth += c2 * c2;
  }
  const double box = (2.0 * L + 1.0) * (2.0 * L + 1.0);
  const double unscaled = static_cast<double>(largest) * largest;
  return {total, fourth > 0.0f ? double(square) * square / fourth / box : 0.0,
          square * unscaled / box};
}

}  // namespace

std::size_t lag_window_scratch(int m) {  // the sums, and pass 1's rows padded by L ≤ (m − 1)/2
  return static_cast<std::size_t>(m) * m + static_cast<std::size_t>(m) * (2 * m - 1);
}

LagWindowEstimate flat_top_variance(std::span<const float> x, int m, int lag,
                                    std::span<float> scratch) {
  CHUTELAB_ASSERT(lag >= 0 && x.size() >= static_cast<std::size_t>(m) * m &&
                  scratch.size() >= lag_window_scratch(m));
  return with_window_side(
      m, [&](auto side) { return flat_top_for<decltype(side)::value>(x, m, lag, scratch); });
}

LagWindowEstimate lag_window_variance(std::span<const float> x, int m, int lag,
                                      std::span<float> scratch) {
  LagWindowEstimate out = flat_top_variance(x, m, lag, scratch);
  if (out.variance < 0.25 * out.tapered) out.variance = out.tapered;
  return out;
}

double fitted_dof_correction(double contributions) {
  // Bessel's N/(N − 1), held at 1/0.3 where fewer than 1/0.7 contributions leave little to see
  // (and where there are none: all products zero).
  if (!(contributions > 1.0 / 0.7)) return 1.0 / 0.3;
  return contributions / (contributions - 1.0);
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
                                     int sx, int sy, int lag_x, int lag_y, bool self_aligned) {
  const std::size_t m2 = static_cast<std::size_t>(m) * m;
  thread_local std::vector<float> products, scratch;
  if (products.size() < m2) {
    products.resize(m2);
    scratch.resize(lag_window_scratch(m));
  }
  AsymmetryVariance out;
  with_window_side(m, [&](auto side) {
    constexpr int M = decltype(side)::value;
    const auto variance = [&](int lag) {
      const LagWindowEstimate e = lag_window_variance(products, m, lag, scratch);
      return self_aligned ? e.variance * fitted_dof_correction(e.contributions) : e.variance;
    };
    if constexpr (M > 0) {  // the periodic rows made once for both directions
      const PeriodicWindows<M> periodic(a, b);
      periodic.products(sx, sy, 1, 0, products);
      out.x = variance(lag_x);
      periodic.products(sx, sy, 0, 1, products);
      out.y = variance(lag_y);
    } else {
      asymmetry_products(a, b, m, sx, sy, 1, 0, products);
      out.x = variance(lag_x);
      asymmetry_products(a, b, m, sx, sy, 0, 1, products);
      out.y = variance(lag_y);
    }
  });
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
                                         const CorrelationPeak& peak, double lag_per_width,
                                         bool self_aligned) {
  const FitSensitivity fx = fit_sensitivity(peak.x_samples, lag_per_width);
  const FitSensitivity fy = fit_sensitivity(peak.y_samples, lag_per_width);
  const AsymmetryVariance var =
      asymmetry_variance(a, b, m, peak.sx, peak.sy, fx.lag, fy.lag, self_aligned);
  return {fx.per_asymmetry * std::sqrt(var.x), fy.per_asymmetry * std::sqrt(var.y)};
}

double peak_ratio_uncertainty(double peak_ratio) {
  // No second peak (an infinite ratio) leaves the floor C.
  const double power = std::isfinite(peak_ratio) && peak_ratio > 0.0
                           ? kPeakRatioA * std::pow(peak_ratio, -kPeakRatioB)
                           : 0.0;
  return std::hypot(power, kPeakRatioC);
}

}  // namespace chutelab::piv
