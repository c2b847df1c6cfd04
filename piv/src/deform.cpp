#include "chutelab/piv/deform.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>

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

// Stencil weights for samples floor(x)−1 … floor(x)+2 at fraction t (4-tap kernels), written
// to w[k·stride] (a stride lets a vector loop store them straight into per-tap rows).
inline void weights4(Interpolation method, float t, float* w, std::size_t stride = 1) {
  const float t2 = t * t, t3 = t2 * t;
  if (method == Interpolation::bspline3) {
    const float s = 1.0f - t;
    w[0] = s * s * s / 6.0f;
    w[stride] = (3.0f * t3 - 6.0f * t2 + 4.0f) / 6.0f;
    w[2 * stride] = (-3.0f * t3 + 3.0f * t2 + 3.0f * t + 1.0f) / 6.0f;
    w[3 * stride] = t3 / 6.0f;
  } else {  // Keys (1981), a = −0.5
    w[0] = -0.5f * t3 + t2 - 0.5f * t;
    w[stride] = 1.5f * t3 - 2.5f * t2 + 1.0f;
    w[2 * stride] = -1.5f * t3 + 2.0f * t2 + 0.5f * t;
    w[3 * stride] = 0.5f * t3 - 0.5f * t2;
  }
}

// Quintic B-spline weights for samples floor(x)−2 … floor(x)+3: β⁵(t + 2 − k), expanded from
// β⁵(x) = (1/120) Σₖ (−1)ᵏ C(6,k) (x + 3 − k)₊⁵ on [0, 1).
inline void weights6(float t, float* w, std::size_t stride = 1) {
  const float t2 = t * t, t3 = t2 * t, t4 = t3 * t, t5 = t4 * t;
  const float s = 1.0f - t, s2 = s * s;
  constexpr float k = 1.0f / 120.0f;
  w[0] = k * s2 * s2 * s;
  w[stride] = k * (26.0f - 50.0f * t + 20.0f * t2 + 20.0f * t3 - 20.0f * t4 + 5.0f * t5);
  w[2 * stride] = k * (66.0f - 60.0f * t2 + 30.0f * t4 - 10.0f * t5);
  w[3 * stride] = k * (26.0f + 50.0f * t + 20.0f * t2 - 20.0f * t3 - 20.0f * t4 + 10.0f * t5);
  w[4 * stride] = k * (1.0f + 5.0f * t + 10.0f * t2 + 10.0f * t3 + 5.0f * t4 - 5.0f * t5);
  w[5 * stride] = k * t5;
}

// The weights w[m] of the causal start c⁺[0] = Σ w[m]·c[m] of the recursion with pole z on a
// line of n samples under mirror boundaries (Unser 1999): z^m, truncated where it decays below
// 1e-12 within the line; else exact for the mirror extension of period P = 2n − 2,
// (z^m + z^{P−m}) / (1 − z^P), with the single term z^m at m = 0 and m = n − 1.
void causal_start_weights(std::size_t n, double z, std::vector<double>& w) {
  const std::size_t horizon =
      static_cast<std::size_t>(std::ceil(std::log(1e-12) / std::log(std::abs(z))));
  w.clear();
  if (horizon < n) {
    double zk = 1.0;
    for (std::size_t k = 0; k < horizon; ++k, zk *= z) w.push_back(zk);
    return;
  }
  const double period = static_cast<double>(2 * n - 2);
  const double norm = 1.0 / (1.0 - std::pow(z, period));
  for (std::size_t m = 0; m < n; ++m) {
    double c = std::pow(z, static_cast<double>(m));
    if (m > 0 && m + 1 < n) c += std::pow(z, period - static_cast<double>(m));
    w.push_back(c * norm);
  }
}

template <class T>
double causal_start(const T* c, const std::vector<double>& w) {
  double sum = 0.0;
  for (std::size_t m = 0; m < w.size(); ++m) sum += w[m] * c[m];
  return sum;
}

// The recursion's steps, shared by the line, column and row filters: causal
// c⁺[k] = c[k] + z·c⁺[k−1]; the anti-causal start c⁻[n−1] = z/(z² − 1)·(c⁺[n−1] + z·c⁺[n−2])
// (end_gain = z/(z² − 1)); and c⁻[k] = z·(c⁻[k+1] − c⁺[k]).
template <class T>
inline T causal_step(T c, T z, T previous) {
  return c + z * previous;
}
template <class T>
inline T anticausal_start(T end_gain, T z, T before_last, T last) {
  return end_gain * (z * before_last + last);
}
template <class T>
inline T anticausal_step(T z, T next, T c) {
  return z * (next - c);
}

double end_gain(double z) {
  return z / (z * z - 1.0);
}

// One causal + anti-causal pass of the recursive filter 1/((1 − z q)(1 − z/q)) with mirror
// boundaries (Unser 1999); the gain is applied by the caller.
template <class T>
void apply_pole(std::span<T> c, double z) {
  const std::size_t n = c.size();
  std::vector<double> w;
  causal_start_weights(n, z, w);
  // The recursion runs in double whatever T is: float storage, no error build-up.
  double prev = causal_start(c.data(), w);
  c[0] = static_cast<T>(prev);
  for (std::size_t k = 1; k < n; ++k) {
    prev = causal_step<double>(c[k], z, prev);
    c[k] = static_cast<T>(prev);
  }
  double next = anticausal_start<double>(end_gain(z), z, c[n - 2], prev);
  c[n - 1] = static_cast<T>(next);
  for (std::size_t k = n - 1; k-- > 0;) {
    next = anticausal_step<double>(z, next, c[k]);
    c[k] = static_cast<T>(next);
  }
}

// Poles and gain of the B-spline prefilter: z² + 4z + 1 = 0 (cubic);
// z⁴ + 26z³ + 66z² + 26z + 1 = 0 (quintic), i.e. with s = z + 1/z, s² + 26s + 64 = 0.
int bspline_poles(int degree, double poles[2], double& gain) {
  int count = 0;
  if (degree == 3) {
    poles[count++] = std::sqrt(3.0) - 2.0;
  } else {
    for (double s : {-13.0 + std::sqrt(105.0), -13.0 - std::sqrt(105.0)}) {
      poles[count++] = 0.5 * (s + std::sqrt(s * s - 4.0));
    }
  }
  gain = 1.0;
  for (int p = 0; p < count; ++p) gain *= (1.0 - poles[p]) * (1.0 - 1.0 / poles[p]);
  return count;
}

template <class T>
void prefilter_line(std::span<T> c, int degree) {
  if (c.size() < 2) return;
  double poles[2], gain = 1.0;
  const int count = bspline_poles(degree, poles, gain);
  for (T& v : c) v = static_cast<T>(v * gain);
  for (int p = 0; p < count; ++p) apply_pole(c, poles[p]);
}

// The recursion of prefilter_line along every column at once: each step updates a whole row,
// so the loops run along x and vectorise (the per-line recursion is a serial dependency).
void prefilter_columns(float* data, int width, int height, int stride, int degree) {
  if (height < 2) return;
  double poles[2], gain = 1.0;
  const int count = bspline_poles(degree, poles, gain);
  const auto row = [&](int y) { return data + static_cast<std::size_t>(y) * stride; };
  const float g = static_cast<float>(gain);
  for (int y = 0; y < height; ++y) {
    float* r = row(y);
    for (int x = 0; x < width; ++x) r[x] *= g;
  }
  std::vector<double> start(static_cast<std::size_t>(width)), w;
  for (int p = 0; p < count; ++p) {
    const double z = poles[p];
    const float zf = static_cast<float>(z);
    // Causal start: apply_pole's weighted sum, for every column at once.
    causal_start_weights(static_cast<std::size_t>(height), z, w);
    std::fill(start.begin(), start.end(), 0.0);
    for (std::size_t m = 0; m < w.size(); ++m) {
      const float* r = row(static_cast<int>(m));
      for (int x = 0; x < width; ++x) start[x] += w[m] * r[x];
    }
    float* r0 = row(0);
    for (int x = 0; x < width; ++x) r0[x] = static_cast<float>(start[x]);
    for (int y = 1; y < height; ++y) {
      float* r = row(y);
      const float* prev = row(y - 1);
      for (int x = 0; x < width; ++x) r[x] = causal_step(r[x], zf, prev[x]);
    }
    const float gain_end = static_cast<float>(end_gain(z));
    float* last = row(height - 1);
    const float* before = row(height - 2);
    for (int x = 0; x < width; ++x) last[x] = anticausal_start(gain_end, zf, before[x], last[x]);
    for (int y = height - 2; y >= 0; --y) {
      float* r = row(y);
      const float* next = row(y + 1);
      for (int x = 0; x < width; ++x) r[x] = anticausal_step(zf, next[x], r[x]);
    }
  }
}

// The same recursion along rows, kRows rows at a time in place: the rows' independent
// recursions interleave (their latencies overlap) with each row's running value in a
// register, and every row is read and written in order. Transposing blocks of rows into
// columns and back cost more than the filtering.
void prefilter_rows(float* data, int width, int height, int stride, int degree) {
  if (width < 2) return;
  double poles[2], gain = 1.0;
  const int count = bspline_poles(degree, poles, gain);
  const float g = static_cast<float>(gain);
  constexpr int kRows = 8;
  std::vector<double> w[2];
  for (int p = 0; p < count; ++p)
    causal_start_weights(static_cast<std::size_t>(width), poles[p], w[p]);
  for (int y0 = 0; y0 < height; y0 += kRows) {
    const int rows = std::min(kRows, height - y0);
    float* r[kRows];
    for (int k = 0; k < kRows; ++k) {  // a short last block repeats its last row (no writes)
      r[k] = data + static_cast<std::size_t>(y0 + std::min(k, rows - 1)) * stride;
    }
    for (int k = 0; k < rows; ++k) {
#pragma omp simd
      for (int x = 0; x < width; ++x) r[k][x] *= g;
    }
    for (int p = 0; p < count; ++p) {
      const float zf = static_cast<float>(poles[p]);
      float carry[kRows];
      for (int k = 0; k < kRows; ++k) carry[k] = static_cast<float>(causal_start(r[k], w[p]));
      for (int k = 0; k < rows; ++k) r[k][0] = carry[k];
      for (int x = 1; x < width; ++x) {
#pragma GCC unroll 8
        for (int k = 0; k < kRows; ++k) carry[k] = causal_step(r[k][x], zf, carry[k]);
#pragma GCC unroll 8
        for (int k = 0; k < rows; ++k) r[k][x] = carry[k];
      }
      const float gain_end = static_cast<float>(end_gain(poles[p]));
      for (int k = 0; k < kRows; ++k) {
        carry[k] = anticausal_start(gain_end, zf, r[k][width - 2], carry[k]);
      }
      for (int k = 0; k < rows; ++k) r[k][width - 1] = carry[k];
      for (int x = width - 2; x >= 0; --x) {
#pragma GCC unroll 8
        for (int k = 0; k < kRows; ++k) carry[k] = anticausal_step(zf, carry[k], r[k][x]);
#pragma GCC unroll 8
        for (int k = 0; k < rows; ++k) r[k][x] = carry[k];
      }
    }
  }
}

}  // namespace

void bspline_prefilter_line(std::span<double> c, int degree) {
  CHUTELAB_ASSERT(degree == 3 || degree == 5);
  prefilter_line(c, degree);
}

void prepare_resampling(std::span<const float> image, int width, int height, Interpolation method,
                        ResamplingImage& out) {
  CHUTELAB_ASSERT(image.size() == static_cast<std::size_t>(width) * height);
  constexpr int P = ResamplingImage::kPad;
  out.width = width;
  out.height = height;
  out.method = method;
  const int stride = width + 2 * P;
  out.data.resize(static_cast<std::size_t>(stride) * (height + 2 * P));  // reused across pairs
  const auto at = [&](int x, int y) -> float& {
    return out.data[static_cast<std::size_t>(y + P) * stride + (x + P)];
  };
  double sum = 0.0;
  for (int y = 0; y < height; ++y) {
    const float* src = image.data() + static_cast<std::size_t>(y) * width;
    std::copy_n(src, width, &at(0, y));
    float row_sum = 0.0f;
#pragma omp simd reduction(+ : row_sum)
    for (int x = 0; x < width; ++x) row_sum += src[x];
    sum += row_sum;
  }
  out.mean = static_cast<float>(sum / (static_cast<double>(width) * height));
  if (method != Interpolation::bicubic) {
    const int degree = method == Interpolation::bspline5 ? 5 : 3;
    prefilter_rows(&at(0, 0), width, height, stride, degree);
    prefilter_columns(&at(0, 0), width, height, stride, degree);
  }
  // Mirrored border (coefficients of a mirror-symmetric signal are mirror-symmetric too).
  for (int y = 0; y < height; ++y) {
    for (int x = -P; x < 0; ++x) at(x, y) = at(mirror(x, width), y);
    for (int x = width; x < width + P; ++x) at(x, y) = at(mirror(x, width), y);
  }
  for (int y = -P; y < 0; ++y) {
    std::copy_n(&at(-P, mirror(y, height)), stride, &at(-P, y));
  }
  for (int y = height; y < height + P; ++y) {
    std::copy_n(&at(-P, mirror(y, height)), stride, &at(-P, y));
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

namespace {

// Predictor values along one image row, from per-column interpolation tables.
struct PredictorRows {
  const VectorField2D* field;
  std::vector<int> i0;    // left node column of each pixel column
  std::vector<float> tx;  // weight of the right node
  int nx_step;            // 1, or 0 for a single column of nodes

  PredictorRows(const VectorField2D& f, int width) : field(&f), i0(width), tx(width) {
    const Grid2D& g = f.grid;
    nx_step = g.nx > 1 ? 1 : 0;
    for (int x = 0; x < width; ++x) {
      if (g.nx == 1) continue;
      const double fx = std::clamp((x - g.x0) / g.dx, 0.0, static_cast<double>(g.nx - 1));
      i0[x] = std::min(static_cast<int>(fx), g.nx - 2);
      tx[x] = static_cast<float>(fx - i0[x]);
    }
  }

  // u(x), v(x) of row y, halved and signed: A is sampled at −d/2, B at +d/2. The same bilinear
  // interpolation as PredictorField: first down the columns at the nodes of the row (nu, nv:
  // nx values each), then along the row in runs of pixels between the same two nodes, with no
  // gathers (per-pixel gathers over doubles were a fifth of the deformation).
  void half_row(int y, int width, float* hu, float* hv, float* nu, float* nv) const {
    const Grid2D& g = field->grid;
    int j0 = 0;
    double ty = 0.0;
    if (g.ny > 1) {
      const double fy = std::clamp((y - g.y0) / g.dy, 0.0, static_cast<double>(g.ny - 1));
      j0 = std::min(static_cast<int>(fy), g.ny - 2);
      ty = fy - j0;
    }
    const int j1 = g.ny > 1 ? j0 + 1 : j0;
    const double* u0 = field->u.data() + g.index(0, j0);
    const double* u1 = field->u.data() + g.index(0, j1);
    const double* v0 = field->v.data() + g.index(0, j0);
    const double* v1 = field->v.data() + g.index(0, j1);
    for (int i = 0; i < g.nx; ++i) {
      nu[i] = static_cast<float>(0.5 * ((1 - ty) * u0[i] + ty * u1[i]));
      nv[i] = static_cast<float>(0.5 * ((1 - ty) * v0[i] + ty * v1[i]));
    }
    for (int x = 0; x < width;) {
      const int a = i0[x], b = a + nx_step;
      int end = x + 1;
      while (end < width && i0[end] == a) ++end;
      const float ua = nu[a], ub = nu[b], va = nv[a], vb = nv[b];
      const float* t = tx.data();
#pragma omp simd
      for (int k = x; k < end; ++k) {
        hu[k] = (1 - t[k]) * ua + t[k] * ub;
        hv[k] = (1 - t[k]) * va + t[k] * vb;
      }
      x = end;
    }
  }
};

struct RowScratch {
  std::vector<int> base_x, base_y;    // frame B's first stencil tap, relative to x / absolute
  std::vector<int> base_xa, base_ya;  // frame A's
  std::vector<std::int64_t> key;      // equal for neighbours that share all four offsets
  std::vector<float> wx, wy;          // K weights per pixel (frame B's), K rows of width
  explicit RowScratch(int width, int k)
      : base_x(width),
        base_y(width),
        base_xa(width),
        base_ya(width),
        key(width),
        wx(static_cast<std::size_t>(k) * width),
        wy(static_cast<std::size_t>(k) * width) {}
};

// One run of n pixels whose stencils share their offsets: base is the first tap of the first
// pixel, weight row i of pixel q is at w[i·width + q], taken in reverse order for frame A.
template <int K, bool kReversed>
void resample_run(const float* base, int stride, const float* wx, const float* wy,
                  std::size_t width, int n, float* out) {
  // All K×K taps of a pixel in registers, pixels across the vector lanes: each tap is one
  // contiguous load, with no partial sums going through memory.
#pragma omp simd
  for (int q = 0; q < n; ++q) {
    float sum = 0.0f;
#pragma GCC unroll 6
    for (int j = 0; j < K; ++j) {
      const float* row = base + static_cast<std::size_t>(j) * stride + q;
      float part = 0.0f;
#pragma GCC unroll 6
      for (int i = 0; i < K; ++i) {
        const int wi = kReversed ? K - 1 - i : i;
        part += wx[static_cast<std::size_t>(wi) * width + q] * row[i];
      }
      const int wj = kReversed ? K - 1 - j : j;
      sum += wy[static_cast<std::size_t>(wj) * width + q] * part;
    }
    out[q] = sum;
  }
}

// Resamples row y of both frames, A at (x − hu[x], y − hv[x]) and B at (x + hu[x], y + hv[x]).
// The kernels are symmetric, so A's stencil is B's mirrored about the pixel: its taps start at
// 2x − b − (K − 1) for B's first tap b, with B's weights in reverse order, and one set of
// weights serves both frames (computing them was a third of the resampling). The stencil
// offsets are constant over long runs of pixels (the predictor is smooth), A's with B's, and
// within a run every tap reads contiguous memory, so the inner loops vectorise. Where B's
// position is clamped to [−1, width] × [−1, height], or A's mirrored stencil to the padded
// image, the pixel lies outside that frame and fill_outside_row overwrites it. Same arithmetic
// as sample() up to the float rounding of positions.
template <int K>
void resample_pair_row(const ResamplingImage& a, const ResamplingImage& b, int y, const float* hu,
                       const float* hv, float* out_a, float* out_b, RowScratch& s) {
  const int w = b.width;
  const float xmax = static_cast<float>(b.width), ymax = static_cast<float>(b.height);
  constexpr int h = K / 2 - 1;  // taps left of (and above) the sample
  constexpr int P = ResamplingImage::kPad;
  // A stencil's first tap lies in [−P, size + P − K] inside the padded image.
  const int max_x = b.width + P - K, max_y = b.height + P - K;
  const int rows = b.height + 2 * P;
  // Plain pointers: the vectoriser does not hoist loads of the vectors' own pointers.
  int* const bx = s.base_x.data();
  int* const by = s.base_y.data();
  int* const ax = s.base_xa.data();
  int* const ay = s.base_ya.data();
  std::int64_t* const key = s.key.data();
  float* const wxs = s.wx.data();
  float* const wys = s.wy.data();
#pragma omp simd
  for (int x = 0; x < w; ++x) {
    // By value, not std::clamp: its reference result blocks vectorisation.
    const float ux = static_cast<float>(x) + hu[x], uy = static_cast<float>(y) + hv[x];
    const float px = ux < -1.0f ? -1.0f : (ux > xmax ? xmax : ux);
    const float py = uy < -1.0f ? -1.0f : (uy > ymax ? ymax : uy);
    // floor as truncation of a positive number (p ≥ −1): floorf itself does not vectorise.
    const int ix = static_cast<int>(px + 2.0f) - 2, iy = static_cast<int>(py + 2.0f) - 2;
    const float fx = static_cast<float>(ix), fy = static_cast<float>(iy);
    const int tap_x = ix - h, tap_y = iy - h;
    const int mirror_x = 2 * x - tap_x - (K - 1), mirror_y = 2 * y - tap_y - (K - 1);
    const int tap_xa = mirror_x < -P ? -P : (mirror_x > max_x ? max_x : mirror_x);
    const int tap_ya = mirror_y < -P ? -P : (mirror_y > max_y ? max_y : mirror_y);
    bx[x] = tap_x - x;
    by[x] = tap_y;
    ax[x] = tap_xa - x;
    ay[x] = tap_ya;
    // Along a run A's offset is −(B's) − (K − 1), constant too, unless clamped: a clamped
    // pixel is a run of its own.
    const bool clamped = (tap_xa != mirror_x) | (tap_ya != mirror_y);
    // 64 bits: (3w)·(h + 2P) overflows an int from about 27 000 × 27 000 px.
    key[x] = clamped ? std::int64_t{-1} - x
                     : static_cast<std::int64_t>(tap_x - x + 2 * w) * rows + (tap_y + P);
    const auto row = static_cast<std::size_t>(w);
    if constexpr (K == 6) {
      weights6(px - fx, wxs + x, row);
      weights6(py - fy, wys + x, row);
    } else {
      weights4(b.method, px - fx, wxs + x, row);
      weights4(b.method, py - fy, wys + x, row);
    }
  }
  const int stride = b.stride();
  const auto first_tap = [stride](const ResamplingImage& img, int tap_x, int tap_y) {
    return img.data.data() + static_cast<std::size_t>(tap_y + P) * stride + (tap_x + P);
  };
  const auto width = static_cast<std::size_t>(w);
  for (int x = 0; x < w;) {
    int end = x + 1;
    while (end < w && key[end] == key[x]) ++end;
    const int n = end - x;
    resample_run<K, false>(first_tap(b, x + bx[x], by[x]), stride, wxs + x, wys + x, width, n,
                           out_b + x);
    resample_run<K, true>(first_tap(a, x + ax[x], ay[x]), stride, wxs + x, wys + x, width, n,
                          out_a + x);
    x = end;
  }
}

// Where either frame's sample falls outside its frame, both pixels get their frame's mean and
// are marked. A mirrored sample shows particle images that have no partner in the other frame
// (they move the other way in the mirror), which at border windows acts like out-of-plane loss
// on a strip |d|/2 wide: at a 2.3 px shift it made the outermost vectors 3.5× less accurate
// than the rest, and their uncertainty 0.7× their error.
bool sample_outside(float x, float hu, float xmax) {
  return (x - hu < -0.5f) | (x + hu < -0.5f) | (x - hu > xmax + 0.5f) | (x + hu > xmax + 0.5f);
}

// Band widths of the outside pixels of some rows (OutsidePixels).
struct OutsideBands {
  int left = 0, right = 0, top = 0, bottom = 0;
  void merge(const OutsideBands& o) {
    left = std::max(left, o.left);
    right = std::max(right, o.right);
    top = std::max(top, o.top);
    bottom = std::max(bottom, o.bottom);
  }
};

// Pixels [x0, x1) of row y.
void fill_outside_pixels(const ResamplingImage& a, const ResamplingImage& b, int y, int x0, int x1,
                         const float* hu, const float* hv, float* out_a, float* out_b,
                         std::uint8_t* mask, OutsideBands& bands) {
  const int w = a.width, h = a.height;
  const float xmax = static_cast<float>(w - 1), ymax = static_cast<float>(h - 1);
  const float fy = static_cast<float>(y);
  int left = 0, right = 0, rows = 0;
#pragma omp simd reduction(max : left, right, rows)
  for (int x = x0; x < x1; ++x) {
    const bool in_x = sample_outside(static_cast<float>(x), hu[x], xmax);
    const bool in_y = sample_outside(fy, hv[x], ymax);
    const bool outside = in_x | in_y;
    out_a[x] = outside ? a.mean : out_a[x];
    out_b[x] = outside ? b.mean : out_b[x];
    mask[x] = outside ? 1 : 0;
    left = std::max(left, in_x && 2 * x < w ? x + 1 : 0);
    right = std::max(right, in_x && 2 * x >= w ? w - x : 0);
    rows = std::max(rows, in_y ? 1 : 0);
  }
  bands.left = std::max(bands.left, left);
  bands.right = std::max(bands.right, right);
  if (rows != 0 && 2 * y < h) bands.top = std::max(bands.top, y + 1);
  if (rows != 0 && 2 * y >= h) bands.bottom = std::max(bands.bottom, h - y);
}

// Row y: where no sample can leave the frame vertically, only the strips along the left and
// right edges that the largest horizontal move reaches need looking at.
void fill_outside_row(const ResamplingImage& a, const ResamplingImage& b, int y, const float* hu,
                      const float* hv, float* out_a, float* out_b, std::uint8_t* mask,
                      OutsideBands& bands) {
  const int w = a.width;
  float reach_x = 0.0f, reach_y = 0.0f;
#pragma omp simd reduction(max : reach_x, reach_y)
  for (int x = 0; x < w; ++x) {
    reach_x = std::max(reach_x, std::abs(hu[x]));
    reach_y = std::max(reach_y, std::abs(hv[x]));
  }
  const float fy = static_cast<float>(y), ymax = static_cast<float>(a.height - 1);
  const int strip = static_cast<int>(reach_x + 0.5f) + 1;
  if (fy - reach_y < -0.5f || fy + reach_y > ymax + 0.5f || 2 * strip >= w) {
    fill_outside_pixels(a, b, y, 0, w, hu, hv, out_a, out_b, mask, bands);
    return;
  }
  std::memset(mask + strip, 0, static_cast<std::size_t>(w - 2 * strip));
  fill_outside_pixels(a, b, y, 0, strip, hu, hv, out_a, out_b, mask, bands);
  fill_outside_pixels(a, b, y, w - strip, w, hu, hv, out_a, out_b, mask, bands);
}

}  // namespace

void deform_symmetric(const ResamplingImage& a, const ResamplingImage& b,
                      const VectorField2D& predictor, std::span<float> out_a,
                      std::span<float> out_b, OutsidePixels* outside) {
  const int w = a.width, h = a.height;
  CHUTELAB_ASSERT(b.width == w && b.height == h && b.method == a.method);
  CHUTELAB_ASSERT(out_a.size() == static_cast<std::size_t>(w) * h && out_b.size() == out_a.size());
  const PredictorRows rows(predictor, w);
  const int k = a.method == Interpolation::bspline5 ? 6 : 4;
  if (outside) outside->mask.resize(out_a.size());
  OutsideBands bands;
#pragma omp parallel if (!omp_in_parallel())
  {
    RowScratch scratch(w, k);
    std::vector<std::uint8_t> mask_row(outside ? 0 : static_cast<std::size_t>(w));
    OutsideBands thread_bands;
    std::vector<float> hu(static_cast<std::size_t>(w)), hv(static_cast<std::size_t>(w));
    std::vector<float> nu(static_cast<std::size_t>(predictor.grid.nx));
    std::vector<float> nv(static_cast<std::size_t>(predictor.grid.nx));
#pragma omp for schedule(static)
    for (int y = 0; y < h; ++y) {
      rows.half_row(y, w, hu.data(), hv.data(), nu.data(), nv.data());
      const std::size_t row = static_cast<std::size_t>(y) * w;
      if (k == 6) {
        resample_pair_row<6>(a, b, y, hu.data(), hv.data(), out_a.data() + row, out_b.data() + row,
                             scratch);
      } else {
        resample_pair_row<4>(a, b, y, hu.data(), hv.data(), out_a.data() + row, out_b.data() + row,
                             scratch);
      }
      fill_outside_row(a, b, y, hu.data(), hv.data(), out_a.data() + row, out_b.data() + row,
                       outside ? outside->mask.data() + row : mask_row.data(), thread_bands);
    }
#pragma omp critical(chutelab_outside_bands)
    bands.merge(thread_bands);
  }
  if (outside) {
    outside->left = bands.left;
    outside->right = bands.right;
    outside->top = bands.top;
    outside->bottom = bands.bottom;
  }
}

void deform_symmetric_reference(const ResamplingImage& a, const ResamplingImage& b,
                                const VectorField2D& predictor, std::span<float> out_a,
                                std::span<float> out_b) {
  const int w = a.width, h = a.height;
  const PredictorField field(predictor);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      double u = 0.0, v = 0.0;
      field.at(x, y, u, v);
      const std::size_t k = static_cast<std::size_t>(y) * w + x;
      const float hu = static_cast<float>(0.5 * u), hv = static_cast<float>(0.5 * v);
      if (sample_outside(static_cast<float>(x), hu, static_cast<float>(w - 1)) ||
          sample_outside(static_cast<float>(y), hv, static_cast<float>(h - 1))) {
        out_a[k] = a.mean;
        out_b[k] = b.mean;
        continue;
      }
      out_a[k] = a.sample(x - 0.5 * u, y - 0.5 * v);
      out_b[k] = b.sample(x + 0.5 * u, y + 0.5 * v);
    }
  }
}

}  // namespace chutelab::piv
