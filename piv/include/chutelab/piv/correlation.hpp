#pragma once
// FFT cross-correlation of interrogation windows (eq. 2.3, §2.2) with FFTW in single precision.
// Plans are made once per window size and shared by all threads (FFTW's new-array execute is
// thread-safe); every thread owns a Correlator with its own aligned buffers, so nothing is
// allocated per window.
//
// Both real windows go through one complex transform, z = a + i·b (Brigham 1988, §9.3): with
// W(k) = conj(Z(−k)), Â = (Z + W)/2 and B̂ = (Z − W)/(2i), so the cross spectrum is
// conj(Â)·B̂ = −(i/4)·conj(Z + W)·(Z − W). FFTW's 16 × 16 complex transform takes 0.2 µs
// against 0.3 µs for each real one (0.9 against 1.26 µs at 32 × 32; bench/piv_bench). The
// rounding error then scales with the larger window's energy: ~1e-5 of a coefficient when one
// window has 1e-6 of the other's energy (a nearly flat window), 1e-7 for like windows.
//
// Two window pairs (two nodes) also share one inverse: their planes are real, so the complex
// inverse of P₀ + i·P₁ is R₀ + i·R₁. One complex 16 × 16 inverse takes 0.28 µs against 0.37 µs
// for each real one.

#include <array>
#include <cstdint>
#include <span>

#include "chutelab/piv/options.hpp"

namespace chutelab::piv {

// Plans for windows of side N: circular (N×N) or linear (zero-padded to 2N×2N).
class CorrelationPlan {
 public:
  CorrelationPlan(int window, CorrelationMode mode);
  ~CorrelationPlan();
  CorrelationPlan(const CorrelationPlan&) = delete;
  CorrelationPlan& operator=(const CorrelationPlan&) = delete;

  int window() const { return window_; }
  int size() const { return size_; }  // side M of the FFT and of the correlation plane
  CorrelationMode mode() const { return mode_; }

 private:
  friend class Correlator;
  int window_;
  int size_;
  CorrelationMode mode_;
  void* forward_ = nullptr;       // fftwf_plan: complex M×M, both windows at once
  void* inverse_ = nullptr;       // fftwf_plan: the half spectrum M×(M/2+1) to the real plane
  void* inverse_pair_ = nullptr;  // fftwf_plan: complex M×M backward, two planes at once
};

// The raw correlation of one window pair: plane R(s) = Σ a'(x)·b'(x + s) of the mean-free
// windows, stored M×M with s at index (s mod M), and the energies Σa'², Σb'² that normalise it.
struct RawCorrelation {
  std::span<const float> plane;
  double energy_a = 0.0;
  double energy_b = 0.0;
};

class Correlator {
 public:
  explicit Correlator(const CorrelationPlan& plan);
  ~Correlator();
  Correlator(const Correlator&) = delete;
  Correlator& operator=(const Correlator&) = delete;

  int window() const { return plan_->window(); }
  int size() const { return plan_->size(); }
  // N×N staging buffers the caller fills with the two windows, row-major; slot 1 is the second
  // pair of correlate_two().
  std::span<float> window_a(int slot = 0) { return {slot_[slot].staging_a, n2()}; }
  std::span<float> window_b(int slot = 0) { return {slot_[slot].staging_b, n2()}; }

  // Subtracts each window's mean over its unmasked pixels (eq. 2.3), zeroes masked pixels
  // (mask: N×N, nonzero = excluded, or empty) and correlates slot 0. The plane stays valid
  // until the next call.
  RawCorrelation correlate(std::span<const std::uint8_t> mask = {});

  // The same for both slots, sharing one inverse transform (header). Each plane equals what
  // correlate() gives for its slot to within float rounding (~1e-7 of the peak).
  std::array<RawCorrelation, 2> correlate_two(std::span<const std::uint8_t> mask0,
                                              std::span<const std::uint8_t> mask1);

  // The mean-free, masked windows of a slot's last correlation, M×M with the window in the
  // top-left and zeros elsewhere: the pixel products the correlation-statistics uncertainty is
  // built from.
  std::span<const float> mean_free_a(int slot = 0) const { return {slot_[slot].real_a, m2()}; }
  std::span<const float> mean_free_b(int slot = 0) const { return {slot_[slot].real_b, m2()}; }

 private:
  std::size_t n2() const {
    return static_cast<std::size_t>(window()) * static_cast<std::size_t>(window());
  }
  std::size_t m2() const {
    return static_cast<std::size_t>(size()) * static_cast<std::size_t>(size());
  }
  // Mean-free windows and the transform Z of a + i·b, per slot.
  struct Slot {
    float* staging_a = nullptr;
    float* staging_b = nullptr;
    float* real_a = nullptr;  // M×M mean-free windows
    float* real_b = nullptr;
    void* spectrum = nullptr;  // fftwf_complex M×M: Z
    float* plane = nullptr;    // M×M
  };
  // Loads slot s's windows mean-free and transforms them; returns their energies.
  RawCorrelation forward(int s, std::span<const std::uint8_t> mask);

  const CorrelationPlan* plan_;
  Slot slot_[2];
  void* packed_ = nullptr;     // fftwf_complex M×M: a + i·b, the forward transform's input
  void* cross_ = nullptr;      // fftwf_complex M×(M/2+1): conj(Â)·B̂, the real inverse's input
  void* cross_two_ = nullptr;  // fftwf_complex M×M: P₀ + i·P₁ (R₀ + i·R₁ goes to packed_)
  // Z of each slot split into real and imaginary planes (4 M×M), then four rows of M for the
  // cross spectra of one row: interleaved and read backwards at −k, the cross spectrum did not
  // vectorise and cost more than both transforms.
  float* split_ = nullptr;
};

// The highest correlation peak with its sub-pixel position and the second-highest peak.
struct CorrelationPeak {
  bool found = false;  // false: flat plane or peak on the plane border (never clamped)
  double dx = 0.0;     // sub-pixel displacement, px
  double dy = 0.0;
  double height = 0.0;        // correlation coefficient of the highest peak
  double second = 0.0;        // coefficient of the second-highest local maximum
  double peak_ratio() const;  // height / second; infinite if there is no second peak
  // The integer peak (shift s) and the raw plane values the sub-pixel fit used:
  // x_samples = R(sx − 1, sy), R(sx, sy), R(sx + 1, sy); y_samples along y.
  int sx = 0;
  int sy = 0;
  std::array<double, 3> x_samples{};
  std::array<double, 3> y_samples{};
};

// Integer maximum, 3-point Gaussian fit in x and y (parabolic where a value is ≤ 0), and the
// second peak outside the 5×5 neighbourhood of the first. norm scales the plane to
// coefficients (1/√(Ea·Eb)). window is N: for circular planes displacements ±N/2 and for
// linear planes ±(N−1) lie on the border. Without want_second the second peak is left at 0
// (peak ratio infinite); it costs about 0.12 µs on a 16 × 16 plane (bench/piv_bench).
CorrelationPeak find_correlation_peak(std::span<const float> plane, int size, int window,
                                      CorrelationMode mode, double norm, bool want_second = true);

// Sub-pixel offset of a peak from three samples (left, centre, right): the 3-point Gaussian
// estimator, or the parabolic one where a value is ≤ 0. In (−0.5, 0.5) for a true maximum.
double subpixel_offset(double left, double centre, double right);

}  // namespace chutelab::piv
