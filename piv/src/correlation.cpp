#include "chutelab/piv/correlation.hpp"

#include <fftw3.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <mutex>
#include <vector>

#include "chutelab/core/error.hpp"
#include "window_side.hpp"

namespace chutelab::piv {
namespace {

// FFTW's planner is not thread-safe; execution of existing plans is.
std::mutex& planner_mutex() {
  static std::mutex m;
  return m;
}

float* alloc_floats(std::size_t n) {
  auto* p = static_cast<float*>(fftwf_malloc(n * sizeof(float)));
  if (p == nullptr) throw std::bad_alloc();
  return p;
}

}  // namespace

CorrelationPlan::CorrelationPlan(int window, CorrelationMode mode)
    : window_(window), size_(mode == CorrelationMode::linear ? 2 * window : window), mode_(mode) {
  CHUTELAB_ASSERT(window >= 4 && window % 2 == 0);
  const std::size_t m2 = static_cast<std::size_t>(size_) * static_cast<std::size_t>(size_);
  const std::size_t nc = static_cast<std::size_t>(size_) * static_cast<std::size_t>(size_ / 2 + 1);
  float* real = alloc_floats(m2);
  auto* spectrum = static_cast<fftwf_complex*>(fftwf_malloc(nc * sizeof(fftwf_complex)));
  auto* packed = static_cast<fftwf_complex*>(fftwf_malloc(m2 * sizeof(fftwf_complex)));
  auto* packed_out = static_cast<fftwf_complex*>(fftwf_malloc(m2 * sizeof(fftwf_complex)));
  {
    std::lock_guard lock(planner_mutex());
    // ESTIMATE, not MEASURE: measuring took 62 ms for 32 × 32 and 6 ms for 16 × 16 in every
    // command, and on this VM chose plans slower than the estimate (1.38 against 1.03 µs for a
    // 16 px window with its peak search; bench/piv_bench). The estimate is also the same plan in
    // every run, so results do not depend on timing noise.
    forward_ = fftwf_plan_dft_2d(size_, size_, packed, packed_out, FFTW_FORWARD, FFTW_ESTIMATE);
    inverse_ = fftwf_plan_dft_c2r_2d(size_, size_, spectrum, real, FFTW_ESTIMATE);
    inverse_pair_ =
        fftwf_plan_dft_2d(size_, size_, packed, packed_out, FFTW_BACKWARD, FFTW_ESTIMATE);
  }
  fftwf_free(packed_out);
  fftwf_free(packed);
  fftwf_free(spectrum);
  fftwf_free(real);
  CHUTELAB_ASSERT(forward_ != nullptr && inverse_ != nullptr && inverse_pair_ != nullptr);
}

CorrelationPlan::~CorrelationPlan() {
  std::lock_guard lock(planner_mutex());
  fftwf_destroy_plan(static_cast<fftwf_plan>(forward_));
  fftwf_destroy_plan(static_cast<fftwf_plan>(inverse_));
  fftwf_destroy_plan(static_cast<fftwf_plan>(inverse_pair_));
}

Correlator::Correlator(const CorrelationPlan& plan) : plan_(&plan) {
  const std::size_t m = static_cast<std::size_t>(plan.size());
  const std::size_t nc = m * (m / 2 + 1);
  for (Slot& s : slot_) {
    s.staging_a = alloc_floats(n2());
    s.staging_b = alloc_floats(n2());
    s.real_a = alloc_floats(m * m);
    s.real_b = alloc_floats(m * m);
    s.plane = alloc_floats(m * m);
    s.spectrum = fftwf_malloc(m * m * sizeof(fftwf_complex));
    if (!s.spectrum) throw std::bad_alloc();
    // The zero padding of linear correlation is written once and never touched again.
    std::fill(s.real_a, s.real_a + m * m, 0.0f);
    std::fill(s.real_b, s.real_b + m * m, 0.0f);
  }
  packed_ = fftwf_malloc(m * m * sizeof(fftwf_complex));
  cross_ = fftwf_malloc(nc * sizeof(fftwf_complex));
  cross_two_ = fftwf_malloc(m * m * sizeof(fftwf_complex));
  if (!packed_ || !cross_ || !cross_two_) throw std::bad_alloc();
  split_ = alloc_floats(4 * m * m + 4 * m);
  std::fill(split_, split_ + 4 * m * m + 4 * m, 0.0f);  // cross_row's discarded reads: defined
}

Correlator::~Correlator() {
  for (const Slot& s : slot_) {
    for (void* p : {static_cast<void*>(s.staging_a), static_cast<void*>(s.staging_b),
                    static_cast<void*>(s.real_a), static_cast<void*>(s.real_b),
                    static_cast<void*>(s.plane), s.spectrum}) {
      fftwf_free(p);
    }
  }
  for (void* p : {packed_, cross_, cross_two_, static_cast<void*>(split_)}) fftwf_free(p);
}

namespace {

// Copies an N×N window into the top-left of the M×M FFT input, mean-free over unmasked
// pixels, masked pixels zero. Returns the energy Σ (a − ā)² about the mean (0 for a flat
// window).
double load_mean_free(const float* window, std::span<const std::uint8_t> mask, int n, int m,
                      float* out) {
  const std::size_t n2 = static_cast<std::size_t>(n) * static_cast<std::size_t>(n);
  if (mask.empty()) {
    // Σx and Σx² in one pass, two independent chains; Σ(x − x̄)² = Σx² − n·x̄² in double holds
    // ~1e-16 of Σx², well below the float windows' own rounding. A second reduction for the
    // energy after the mean was a latency-bound chain that cost as much as the first.
    double sum = 0.0, square = 0.0;
#pragma omp simd reduction(+ : sum, square)
    for (std::size_t k = 0; k < n2; ++k) {
      const double v = window[k];
      sum += v;
      square += v * v;
    }
    const double mean = sum / static_cast<double>(n2);
    const float shift = static_cast<float>(mean);
    for (int y = 0; y < n; ++y) {
      const float* src = window + static_cast<std::size_t>(y) * n;
      float* dst = out + static_cast<std::size_t>(y) * m;
#pragma omp simd
      for (int x = 0; x < n; ++x) dst[x] = src[x] - shift;
    }
    // A flat window leaves only the rounding of Σx² (≤ n2·2⁻⁵³ of it): exactly 0, so that its
    // vector is kNoPeak, as with the two-pass sum before.
    const double energy = square - sum * mean;
    return energy > 1e-12 * square ? energy : 0.0;
  }
  double sum = 0.0;
  std::size_t count = 0;
  for (std::size_t k = 0; k < n2; ++k) {
    if (mask[k] == 0) {
      sum += window[k];
      ++count;
    }
  }
  if (count == 0) {
    for (int y = 0; y < n; ++y) std::fill(out + y * m, out + y * m + n, 0.0f);
    return 0.0;
  }
  const float mean = static_cast<float>(sum / static_cast<double>(count));
  double energy = 0.0;
  for (int y = 0; y < n; ++y) {
    const float* src = window + static_cast<std::size_t>(y) * n;
    float* dst = out + static_cast<std::size_t>(y) * m;
    const std::uint8_t* excluded = mask.data() + static_cast<std::size_t>(y) * n;
    float row_energy = 0.0f;
#pragma omp simd reduction(+ : row_energy)
    for (int x = 0; x < n; ++x) {
      const float value = excluded[x] ? 0.0f : src[x] - mean;
      dst[x] = value;
      row_energy += value * value;
    }
    energy += row_energy;
  }
  return energy;
}

}  // namespace

namespace {

// conj(Â)·B̂ at k from Z(k) = (zr, zi) and Z(−k) = (mr, mi) (header), with FFTW's factor M²
// folded into `quarter`.
inline void cross_at(float zr, float zi, float mr, float mi, float quarter, float& re, float& im) {
  const float wr = mr, wi = -mi;  // W = conj(Z(−k))
  const float sr = zr + wr, si = zi + wi, dr = zr - wr, di = zi - wi;
  const float qr = sr * dr + si * di, qi = sr * di - si * dr;  // conj(s)·d
  re = qi * quarter;                                           // −(i/4)·q
  im = -qr * quarter;
}

// Z split into real and imaginary planes: the stride-2 loads vectorise, and the mirrored reads
// of cross_row are then plain backward loads.
void split_spectrum(const fftwf_complex* z, std::size_t m2, float* re, float* im) {
#pragma omp simd
  for (std::size_t k = 0; k < m2; ++k) {
    re[k] = z[k][0];
    im[k] = z[k][1];
  }
}

// Row ky of the cross spectrum P = conj(Â)·B̂ from split Z, columns [0, count): Z(−k) is row
// (M − ky) mod M read backwards from column M − kx (column 0 for kx = 0). The vector loop runs
// from kx = 0, whose mirrored read lands one past the row (valid memory in Correlator::split_:
// each plane is followed by another, the last by the row buffers), and column 0 is redone
// alone: a loop from 1 has a scalar remainder as long as its vector part.
void cross_row(const float* re, const float* im, int m, int ky, int count, float quarter, float* pr,
               float* pi) {
  const float* zr = re + static_cast<std::size_t>(ky) * m;
  const float* zi = im + static_cast<std::size_t>(ky) * m;
  const float* mr = re + static_cast<std::size_t>((m - ky) % m) * m;
  const float* mi = im + static_cast<std::size_t>((m - ky) % m) * m;
#pragma omp simd
  for (int kx = 0; kx < count; ++kx) {
    cross_at(zr[kx], zi[kx], mr[m - kx], mi[m - kx], quarter, pr[kx], pi[kx]);
  }
  cross_at(zr[0], zi[0], mr[0], mi[0], quarter, pr[0], pi[0]);
}

}  // namespace

RawCorrelation Correlator::forward(int s, std::span<const std::uint8_t> mask) {
  const int n = window();
  const int m = size();
  Slot& slot = slot_[s];
  RawCorrelation out;
  out.energy_a = load_mean_free(slot.staging_a, mask, n, m, slot.real_a);
  out.energy_b = load_mean_free(slot.staging_b, mask, n, m, slot.real_b);
  auto* z = static_cast<fftwf_complex*>(packed_);
  const std::size_t m2 = static_cast<std::size_t>(m) * static_cast<std::size_t>(m);
#pragma omp simd
  for (std::size_t k = 0; k < m2; ++k) {
    z[k][0] = slot.real_a[k];
    z[k][1] = slot.real_b[k];
  }
  fftwf_execute_dft(static_cast<fftwf_plan>(plan_->forward_), z,
                    static_cast<fftwf_complex*>(slot.spectrum));
  out.plane = {slot.plane, m2};
  return out;
}

RawCorrelation Correlator::correlate(std::span<const std::uint8_t> mask) {
  const RawCorrelation out = forward(0, mask);
  const int m = size();
  const std::size_t m2 = static_cast<std::size_t>(m) * static_cast<std::size_t>(m);
  float* const re = split_;
  float* const im = split_ + m2;
  float* const pr = split_ + 4 * m2;
  float* const pi = pr + m;
  split_spectrum(static_cast<const fftwf_complex*>(slot_[0].spectrum), m2, re, im);
  auto* cross = static_cast<fftwf_complex*>(cross_);
  // R(s) = Σ a(x) b(x + s)  ⇔  R̂ = conj(Â)·B̂ (header), on the half spectrum kx ≤ M/2 that the
  // real inverse reads.
  const float quarter = 0.25f / (static_cast<float>(m) * static_cast<float>(m));
  const int half = m / 2 + 1;
  for (int ky = 0; ky < m; ++ky) {
    cross_row(re, im, m, ky, half, quarter, pr, pi);
    fftwf_complex* o = cross + static_cast<std::size_t>(ky) * half;
#pragma omp simd
    for (int kx = 0; kx < half; ++kx) {
      o[kx][0] = pr[kx];
      o[kx][1] = pi[kx];
    }
  }
  fftwf_execute_dft_c2r(static_cast<fftwf_plan>(plan_->inverse_), cross, slot_[0].plane);
  return out;
}

std::array<RawCorrelation, 2> Correlator::correlate_two(std::span<const std::uint8_t> mask0,
                                                        std::span<const std::uint8_t> mask1) {
  const std::array<RawCorrelation, 2> out = {forward(0, mask0), forward(1, mask1)};
  const int m = size();
  const std::size_t m2 = static_cast<std::size_t>(m) * static_cast<std::size_t>(m);
  float* const re0 = split_;
  float* const im0 = split_ + m2;
  float* const re1 = split_ + 2 * m2;
  float* const im1 = split_ + 3 * m2;
  float* const p0r = split_ + 4 * m2;
  float* const p0i = p0r + m;
  float* const p1r = p0i + m;
  float* const p1i = p1r + m;
  split_spectrum(static_cast<const fftwf_complex*>(slot_[0].spectrum), m2, re0, im0);
  split_spectrum(static_cast<const fftwf_complex*>(slot_[1].spectrum), m2, re1, im1);
  auto* q = static_cast<fftwf_complex*>(cross_two_);
  const float quarter = 0.25f / (static_cast<float>(m) * static_cast<float>(m));
  for (int ky = 0; ky < m; ++ky) {
    cross_row(re0, im0, m, ky, m, quarter, p0r, p0i);
    cross_row(re1, im1, m, ky, m, quarter, p1r, p1i);
    // Q = P₀ + i·P₁ on the whole M×M spectrum: (p0r − p1i) + i·(p0i + p1r).
    fftwf_complex* o = q + static_cast<std::size_t>(ky) * m;
#pragma omp simd
    for (int kx = 0; kx < m; ++kx) {
      o[kx][0] = p0r[kx] - p1i[kx];
      o[kx][1] = p0i[kx] + p1r[kx];
    }
  }
  // Out of place, as planned: the forward transform's input buffer is free again.
  auto* r = static_cast<fftwf_complex*>(packed_);
  fftwf_execute_dft(static_cast<fftwf_plan>(plan_->inverse_pair_), q, r);
  float* const r0 = slot_[0].plane;
  float* const r1 = slot_[1].plane;
#pragma omp simd
  for (std::size_t k = 0; k < m2; ++k) {
    r0[k] = r[k][0];
    r1[k] = r[k][1];
  }
  return out;
}

double CorrelationPeak::peak_ratio() const {
  if (second <= 0.0) return std::numeric_limits<double>::infinity();
  return height / second;
}

double subpixel_offset(double left, double centre, double right) {
  if (left > 0.0 && centre > 0.0 && right > 0.0) {
    const double ll = std::log(left), lc = std::log(centre), lr = std::log(right);
    const double denom = 2.0 * (ll - 2.0 * lc + lr);
    if (denom < 0.0) return (ll - lr) / denom;
  }
  const double denom = 2.0 * (left - 2.0 * centre + right);
  if (denom < 0.0) return (left - right) / denom;
  return 0.0;  // flat: no curvature to fit, the integer position stands
}

namespace {

// The first index of the plane's maximum: a vectorised max reduction, then a scan for it. The
// scan stops at once in deformed passes, whose peaks sit at shift (0, 0), index 0.
template <int M>
std::size_t index_of_maximum(const float* plane, int m_runtime) {
  const std::size_t m2 =
      M > 0 ? static_cast<std::size_t>(M) * M : static_cast<std::size_t>(m_runtime) * m_runtime;
  // A ternary, not std::max: with -fno-trapping-math GCC vectorises this form of the reduction.
  float top = -std::numeric_limits<float>::infinity();
#pragma omp simd reduction(max : top)
  for (std::size_t k = 0; k < m2; ++k) top = plane[k] > top ? plane[k] : top;
  std::size_t at = 0;
  while (at < m2 && plane[at] != top) ++at;
  return at < m2 ? at : 0;  // all NaN: index 0, whose value fails the caller's `best > 0`
}

// Whether plane value r at storage (ix, iy) of an m×m plane is a local maximum (≥ its four
// neighbours, wrapping), for the rows and columns along the plane's edges.
inline bool is_local_maximum_wrapped(const float* plane, int m, int ix, int iy) {
  const auto wrap = [m](int s) { return s < 0 ? s + m : (s >= m ? s - m : s); };
  const auto v = [&](int x, int y) {
    return plane[static_cast<std::size_t>(wrap(y)) * m + static_cast<std::size_t>(wrap(x))];
  };
  const float r = v(ix, iy);
  return (r >= v(ix - 1, iy)) & (r >= v(ix + 1, iy)) & (r >= v(ix, iy - 1)) & (r >= v(ix, iy + 1));
}

// The highest local maximum outside the 5×5 neighbourhood of the peak at storage indices
// (px, py), or 0. The interior rows and columns are one branch-free vector loop reading the
// plane in place, with a running maximum per column (no reduction per row); the edges, whose
// neighbours wrap, are checked alone. On random planes the branches of a scalar loop
// mispredicted, and two integer divisions per column cost more than the search.
template <int M>
float second_peak(const float* plane, int m_runtime, int px, int py) {
  const int m = M > 0 ? M : m_runtime;
  thread_local std::vector<float> scratch;
  float fixed[M > 0 ? 3 * M : 1];
  if (M == 0 && scratch.size() < 3 * static_cast<std::size_t>(m)) scratch.resize(3 * m);
  float* const keep_far = M > 0 ? fixed : scratch.data();  // 0 at the edge columns, else 1
  float* const keep_near = keep_far + m;                   // also 0 in the peak's columns
  float* const best = keep_near + m;                       // running maximum per column
  // Distances around the plane: the storage wraps, so index 0 neighbours index m − 1.
  const auto apart = [m](int a, int b) {
    const int d = a >= b ? a - b : b - a;
    return std::min(d, m - d);
  };
  for (int ix = 0; ix < m; ++ix) {
    const bool edge = ix == 0 || ix == m - 1;
    keep_far[ix] = edge ? 0.0f : 1.0f;
    keep_near[ix] = edge || apart(ix, px) <= 2 ? 0.0f : 1.0f;
    best[ix] = 0.0f;
  }
  for (int iy = 1; iy < m - 1; ++iy) {
    const float* row = plane + static_cast<std::size_t>(iy) * m;
    const float* keep = apart(iy, py) <= 2 ? keep_near : keep_far;
    // Column 0 reads row[−1] and column m − 1 row[m]: inside the plane, and kept out by `keep`.
#pragma omp simd
    for (int ix = 0; ix < m; ++ix) {
      const float r = row[ix];
      // `&`, not `&&`: all loads unconditional, or the loop does not vectorise.
      const bool is_max = (r >= row[ix - 1]) & (r >= row[ix + 1]) & (r >= row[ix - m]) &
                          (r >= row[ix + m]) & (keep[ix] > 0.0f);
      const float c = is_max ? r : 0.0f;
      best[ix] = c > best[ix] ? c : best[ix];
    }
  }
  float second = 0.0f;
  for (int ix = 0; ix < m; ++ix) second = best[ix] > second ? best[ix] : second;
  const auto consider = [&](int ix, int iy) {
    if (apart(ix, px) <= 2 && apart(iy, py) <= 2) return;
    const float r = plane[static_cast<std::size_t>(iy) * m + ix];
    if (r > second && is_local_maximum_wrapped(plane, m, ix, iy)) second = r;
  };
  for (int ix = 0; ix < m; ++ix) {
    consider(ix, 0);
    consider(ix, m - 1);
  }
  for (int iy = 1; iy < m - 1; ++iy) {
    consider(0, iy);
    consider(m - 1, iy);
  }
  return second;
}

}  // namespace

CorrelationPeak find_correlation_peak(std::span<const float> plane, int size, int window,
                                      CorrelationMode mode, double norm, bool want_second) {
  const int m = size;
  // s in (−m, 2m), wrapped to the plane's storage without a division (idiv costs ~30 cycles).
  const auto wrap = [m](int s) { return s < 0 ? s + m : (s >= m ? s - m : s); };
  const auto at = [&](int sx, int sy) {
    return static_cast<double>(plane[static_cast<std::size_t>(wrap(sy)) * m + wrap(sx)]);
  };
  const auto to_shift = [m](int index) { return index < m / 2 ? index : index - m; };
  // Displacements |s| up to this bound are inside the plane; the bound itself is its border.
  const int border = mode == CorrelationMode::linear ? window - 1 : window / 2;
  CorrelationPeak peak;
  const std::size_t at_top = detail::with_window_side(
      m, [&](auto side) { return index_of_maximum<decltype(side)::value>(plane.data(), m); });
  const int best_x = to_shift(static_cast<int>(at_top % m));
  const int best_y = to_shift(static_cast<int>(at_top / m));
  const double best = plane[at_top];
  if (!(best > 0.0)) return peak;  // flat or anti-correlated window: nothing to fit
  // Circular planes: index −N/2 is the border (and N/2 − 1 neighbours it across the wrap).
  const bool on_border =
      mode == CorrelationMode::circular
          ? (best_x <= -border || best_x >= border - 1 || best_y <= -border || best_y >= border - 1)
          : (std::abs(best_x) >= border || std::abs(best_y) >= border);
  if (on_border) return peak;
  peak.found = true;
  peak.sx = best_x;
  peak.sy = best_y;
  peak.x_samples = {at(best_x - 1, best_y), best, at(best_x + 1, best_y)};
  peak.y_samples = {at(best_x, best_y - 1), best, at(best_x, best_y + 1)};
  peak.dx = best_x + subpixel_offset(peak.x_samples[0], best, peak.x_samples[2]);
  peak.dy = best_y + subpixel_offset(peak.y_samples[0], best, peak.y_samples[2]);
  peak.height = best * norm;
  if (!want_second) return peak;
  const int px = static_cast<int>(at_top % m), py = static_cast<int>(at_top / m);
  const float second = detail::with_window_side(
      m, [&](auto side) { return second_peak<decltype(side)::value>(plane.data(), m, px, py); });
  peak.second = second * norm;
  return peak;
}

}  // namespace chutelab::piv
