#include "chutelab/piv/uncertainty.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "chutelab/core/error.hpp"

namespace chutelab::piv {

void asymmetry_products(std::span<const float> a, std::span<const float> b, int m, int sx, int sy,
                        int ex, int ey, std::span<float> out) {
  const auto wrap = [m](int k) { return ((k % m) + m) % m; };
  for (int y = 0; y < m; ++y) {
    const float* a0 = a.data() + static_cast<std::size_t>(y) * m;
    const float* ae = a.data() + static_cast<std::size_t>(wrap(y + ey)) * m;
    const float* bs = b.data() + static_cast<std::size_t>(wrap(y + sy)) * m;
    const float* bse = b.data() + static_cast<std::size_t>(wrap(y + sy + ey)) * m;
    float* row = out.data() + static_cast<std::size_t>(y) * m;
    for (int x = 0; x < m; ++x) {
      row[x] = a0[x] * bse[wrap(x + sx + ex)] - ae[wrap(x + ex)] * bs[wrap(x + sx)];
    }
  }
}

double lag_window_variance(std::span<const float> x, int m, int lag, std::span<float> scratch) {
  CHUTELAB_ASSERT(lag >= 0 && x.size() >= static_cast<std::size_t>(m) * m &&
                  scratch.size() >= static_cast<std::size_t>(m) * m);
  const int l = std::min(lag, (m - 1) / 2);  // never count a lag twice around the torus
  float weight[16];
  for (int d = 0; d <= l; ++d) weight[d] = 1.0f - static_cast<float>(d) / static_cast<float>(l + 1);
  // Along x into scratch, then along y summed straight into the quadratic form.
  for (int y = 0; y < m; ++y) {
    const float* row = x.data() + static_cast<std::size_t>(y) * m;
    float* out = scratch.data() + static_cast<std::size_t>(y) * m;
    for (int i = 0; i < m; ++i) {
      float s = row[i];
      for (int d = 1; d <= l; ++d) s += weight[d] * (row[(i + d) % m] + row[(i - d + m) % m]);
      out[i] = s;
    }
  }
  double total = 0.0;
  for (int y = 0; y < m; ++y) {
    const float* centre = x.data() + static_cast<std::size_t>(y) * m;
    const float* own = scratch.data() + static_cast<std::size_t>(y) * m;
    float row_sum = 0.0f;
    for (int i = 0; i < m; ++i) {
      float s = own[i];
      for (int d = 1; d <= l; ++d) {
        s += weight[d] * (scratch[static_cast<std::size_t>((y + d) % m) * m + i] +
                          scratch[static_cast<std::size_t>((y - d + m) % m) * m + i]);
      }
      row_sum += centre[i] * s;
    }
    total += row_sum;
  }
  return std::max(total, 0.0);
}

double offset_uncertainty(const std::array<double, 3>& s, double sigma) {
  const double h = 0.5 * sigma;
  return 0.5 * std::abs(subpixel_offset(s[0] - h, s[1], s[2] + h) -
                        subpixel_offset(s[0] + h, s[1], s[2] - h));
}

int statistics_lag(const std::array<double, 3>& s, double lag_per_width) {
  // Gaussian peak: ln L + ln R − 2 ln C = −1/σc². Without a usable curvature, one particle
  // image of the common 2–3 px.
  double width = 1.0;
  if (s[0] > 0.0 && s[1] > 0.0 && s[2] > 0.0) {
    const double curvature = 2.0 * std::log(s[1]) - std::log(s[0]) - std::log(s[2]);
    if (curvature > 1e-6) width = 1.0 / std::sqrt(curvature);
  }
  return std::clamp(static_cast<int>(std::ceil(lag_per_width * width)), 1, 8);
}

AsymmetryVariance asymmetry_variance(std::span<const float> a, std::span<const float> b, int m,
                                     const CorrelationPeak& peak, double lag_per_width) {
  const std::size_t m2 = static_cast<std::size_t>(m) * m;
  thread_local std::vector<float> products, scratch;
  if (products.size() < m2) {
    products.resize(m2);
    scratch.resize(m2);
  }
  AsymmetryVariance out;
  asymmetry_products(a, b, m, peak.sx, peak.sy, 1, 0, products);
  out.x = lag_window_variance(products, m, statistics_lag(peak.x_samples, lag_per_width), scratch);
  asymmetry_products(a, b, m, peak.sx, peak.sy, 0, 1, products);
  out.y = lag_window_variance(products, m, statistics_lag(peak.y_samples, lag_per_width), scratch);
  return out;
}

CorrelationPeak samples_at_zero(std::span<const float> plane, int m) {
  CorrelationPeak p;
  const std::size_t mm = static_cast<std::size_t>(m);
  p.x_samples = {plane[mm - 1], plane[0], plane[1]};
  p.y_samples = {plane[(mm - 1) * mm], plane[0], plane[mm]};
  return p;
}

VectorUncertainty correlation_statistics(std::span<const float> a, std::span<const float> b,
                                         int m, const CorrelationPeak& peak,
                                         double lag_per_width) {
  const AsymmetryVariance var = asymmetry_variance(a, b, m, peak, lag_per_width);
  return {offset_uncertainty(peak.x_samples, std::sqrt(var.x)),
          offset_uncertainty(peak.y_samples, std::sqrt(var.y))};
}

}  // namespace chutelab::piv
