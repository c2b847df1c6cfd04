#include "chutelab/dem/pair_scan.hpp"

#include <bit>
#include <limits>

#if defined(__AVX512F__) && defined(__AVX512VL__)
// GCC 12's AVX-512 header starts unmasked intrinsics from _mm512_undefined_pd(), which trips
// -Wmaybe-uninitialized where they are inlined (fixed in GCC 13).
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <immintrin.h>
#define CHUTELAB_PAIR_SCAN_AVX512 1
#endif

namespace chutelab::dem {

namespace {

// The batch takes a whole vector of candidates only while this many slots are free.
constexpr int kLanes = 8;

}  // namespace

std::size_t scan_pairs_scalar(const PairScan& s, std::size_t k, std::size_t end, ContactBatch& b) {
  int q = b.size;
  for (; k < end && q <= ContactBatch::kCapacity - kLanes; ++k) {
    const std::uint32_t i = s.owner[k], j = s.partner[k];
    const double dx = min_image(s.period[0], s.x[j] - s.x[i]);
    const double dy = min_image(s.period[1], s.y[j] - s.y[i]);
    const double dz = min_image(s.period[2], s.z[j] - s.z[i]);
    const double d2 = dx * dx + dy * dy + dz * dz;
    if (d2 >= s.cut2) {
      s.sx[k] = s.sy[k] = s.sz[k] = 0.0;
      continue;
    }
    b.i[q] = i;
    b.j[q] = j;
    b.k[q] = static_cast<std::uint32_t>(k);
    b.dx[q] = dx;
    b.dy[q] = dy;
    b.dz[q] = dz;
    b.d2[q] = d2;
    b.sx[q] = s.sx[k];
    b.sy[q] = s.sy[k];
    b.sz[q] = s.sz[k];
    ++q;
  }
  b.size = q;
  return k;
}

std::size_t select_pairs_scalar(const PairSelect& s, std::size_t k, std::size_t end,
                                std::uint32_t* out) {
  std::size_t found = 0;
  for (; k < end; ++k) {
    const std::uint32_t i = s.owner[k], j = s.partner[k];
    const double dx = min_image(s.period[0], s.x[j] - s.x[i]);
    const double dy = min_image(s.period[1], s.y[j] - s.y[i]);
    const double dz = min_image(s.period[2], s.z[j] - s.z[i]);
    if (dx * dx + dy * dy + dz * dz < s.cut2) out[found++] = static_cast<std::uint32_t>(k);
  }
  return found;
}

std::size_t select_in_ranges_scalar(const PairSelect& s, const std::uint32_t* from,
                                    const std::uint32_t* to, int ranges, double xi, double yi,
                                    double zi, std::uint32_t* out) {
  std::size_t found = 0;
  for (int r = 0; r < ranges; ++r) {
    for (std::uint32_t j = from[r]; j < to[r]; ++j) {
      const double dx = min_image(s.period[0], s.x[j] - xi);
      const double dy = min_image(s.period[1], s.y[j] - yi);
      const double dz = min_image(s.period[2], s.z[j] - zi);
      if (dx * dx + dy * dy + dz * dz < s.cut2) out[found++] = j;
    }
  }
  return found;
}

#ifdef CHUTELAB_PAIR_SCAN_AVX512

namespace {

// The live lanes of the eight entries from k on.
inline __mmask8 live_lanes(std::size_t k, std::size_t end) {
  const std::size_t left = end - k;
  return static_cast<__mmask8>(left >= kLanes ? 0xffu : (1u << static_cast<unsigned>(left)) - 1u);
}

// The minimum image of eight separations along each axis (see min_image).
class PeriodicImage8 {
 public:
  explicit PeriodicImage8(const std::array<double, 3>& period) {
    for (int a = 0; a < 3; ++a) {
      // half = +inf on an axis that is not periodic: no correction there.
      const double h = period[a] == 0.0 ? std::numeric_limits<double>::infinity() : 0.5 * period[a];
      half_[a] = _mm512_set1_pd(h);
      neg_half_[a] = _mm512_set1_pd(-h);
      period_[a] = _mm512_set1_pd(period[a]);
    }
  }

  __m512d operator()(__m512d d, int a) const {
    const __mmask8 above = _mm512_cmp_pd_mask(d, half_[a], _CMP_GT_OQ);
    const __mmask8 below = _mm512_cmp_pd_mask(d, neg_half_[a], _CMP_LT_OQ);
    d = _mm512_mask_sub_pd(d, above, d, period_[a]);
    return _mm512_mask_add_pd(d, below, d, period_[a]);
  }

 private:
  __m512d half_[3], neg_half_[3], period_[3];
};

// |d|², contracted as GCC contracts the scalar sum; the two may still differ in the last bit.
inline __m512d squared_norm8(__m512d dx, __m512d dy, __m512d dz) {
  return _mm512_fmadd_pd(dz, dz, _mm512_fmadd_pd(dx, dx, _mm512_mul_pd(dy, dy)));
}

// Minimum-image separations of eight list entries, d = r_partner − r_owner, and |d|².
class Separations8 {
 public:
  struct Lanes {
    __m256i owner, partner;
    __m512d dx, dy, dz, d2;
  };

  Separations8(const double* x, const double* y, const double* z, std::size_t count,
               const std::array<double, 3>& period)
      : c_{x, y, z}, count_(count), image_(period) {}

  Lanes operator()(const std::uint32_t* owner, const std::uint32_t* partner, std::size_t k,
                   __mmask8 live) const {
    Lanes l;
    l.owner = _mm256_maskz_loadu_epi32(live, owner + k);
    l.partner = _mm256_maskz_loadu_epi32(live, partner + k);
    // Owners of consecutive entries are consecutive particles (a particle has a few entries):
    // when the eight owners lie within eight particles of the first, their positions are one
    // load and a permutation instead of a gather. Gathers cost per element, and they are most
    // of this loop's time. Lanes past the end gather nothing and stay 0.
    const std::uint32_t first = owner[k];
    const std::uint32_t last = owner[k + static_cast<std::size_t>(std::popcount(live)) - 1];
    const bool compact = last - first < kLanes && first + kLanes <= count_;
    const __m512i slot = _mm512_cvtepu32_epi64(
        _mm256_sub_epi32(l.owner, _mm256_set1_epi32(static_cast<int>(first))));
    const __m512d zero = _mm512_setzero_pd();
    __m512d d[3];
    for (int a = 0; a < 3; ++a) {
      const __m512d cj = _mm512_mask_i32gather_pd(zero, live, l.partner, c_[a], 8);
      const __m512d ci = compact ? _mm512_permutexvar_pd(slot, _mm512_loadu_pd(c_[a] + first))
                                 : _mm512_mask_i32gather_pd(zero, live, l.owner, c_[a], 8);
      d[a] = image_(_mm512_sub_pd(cj, ci), a);
    }
    l.dx = d[0];
    l.dy = d[1];
    l.dz = d[2];
    l.d2 = squared_norm8(l.dx, l.dy, l.dz);
    return l;
  }

 private:
  const double* c_[3];
  std::size_t count_;
  PeriodicImage8 image_;
};

// Appends the lanes of v selected by m at out (a whole vector is written; there is room).
inline void append(double* out, __mmask8 m, __m512d v) {
  _mm512_storeu_pd(out, _mm512_maskz_compress_pd(m, v));
}
inline void append(std::uint32_t* out, __mmask8 m, __m256i v) {
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(out), _mm256_maskz_compress_epi32(m, v));
}

const __m256i kLaneIndex = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);

}  // namespace

std::size_t scan_pairs(const PairScan& s, std::size_t k, std::size_t end, ContactBatch& b) {
  // Locals, not s.sx etc.: the spring stores below could alias the struct, and GCC would
  // reload every pointer after each of them.
  const std::uint32_t *owner = s.owner, *partner = s.partner;
  double *spring_x = s.sx, *spring_y = s.sy, *spring_z = s.sz;
  const Separations8 separations(s.x, s.y, s.z, s.count, s.period);
  const __m512d cut2 = _mm512_set1_pd(s.cut2), zero = _mm512_setzero_pd();
  int q = b.size;
  for (; k < end && q <= ContactBatch::kCapacity - kLanes; k += kLanes) {
    const __mmask8 live = live_lanes(k, end);
    const Separations8::Lanes l = separations(owner, partner, k, live);
    const __mmask8 hit = _mm512_mask_cmp_pd_mask(live, l.d2, cut2, _CMP_LT_OQ);
    const auto apart = static_cast<__mmask8>(live & ~hit);
    const __m512d sx = _mm512_maskz_loadu_pd(live, spring_x + k);
    const __m512d sy = _mm512_maskz_loadu_pd(live, spring_y + k);
    const __m512d sz = _mm512_maskz_loadu_pd(live, spring_z + k);
    _mm512_mask_storeu_pd(spring_x + k, apart, zero);
    _mm512_mask_storeu_pd(spring_y + k, apart, zero);
    _mm512_mask_storeu_pd(spring_z + k, apart, zero);
    if (hit == 0) continue;
    const __m256i vk = _mm256_add_epi32(_mm256_set1_epi32(static_cast<int>(k)), kLaneIndex);
    append(b.i + q, hit, l.owner);
    append(b.j + q, hit, l.partner);
    append(b.k + q, hit, vk);
    append(b.dx + q, hit, l.dx);
    append(b.dy + q, hit, l.dy);
    append(b.dz + q, hit, l.dz);
    append(b.d2 + q, hit, l.d2);
    append(b.sx + q, hit, sx);
    append(b.sy + q, hit, sy);
    append(b.sz + q, hit, sz);
    q += std::popcount(static_cast<unsigned>(hit));
  }
  b.size = q;
  return k < end ? k : end;
}

std::size_t select_pairs(const PairSelect& s, std::size_t k, std::size_t end, std::uint32_t* out) {
  const Separations8 separations(s.x, s.y, s.z, s.count, s.period);
  const __m512d cut2 = _mm512_set1_pd(s.cut2);
  std::size_t found = 0;
  for (; k < end; k += kLanes) {
    const __mmask8 live = live_lanes(k, end);
    const Separations8::Lanes l = separations(s.owner, s.partner, k, live);
    const __mmask8 hit = _mm512_mask_cmp_pd_mask(live, l.d2, cut2, _CMP_LT_OQ);
    append(out + found, hit, _mm256_add_epi32(_mm256_set1_epi32(static_cast<int>(k)), kLaneIndex));
    found += static_cast<std::size_t>(std::popcount(static_cast<unsigned>(hit)));
  }
  return found;
}

std::size_t select_in_ranges(const PairSelect& s, const std::uint32_t* from,
                             const std::uint32_t* to, int ranges, double xi, double yi, double zi,
                             std::uint32_t* out) {
  const double* c[3] = {s.x, s.y, s.z};
  const __m512d ci[3] = {_mm512_set1_pd(xi), _mm512_set1_pd(yi), _mm512_set1_pd(zi)};
  const PeriodicImage8 image(s.period);
  const __m512d cut2 = _mm512_set1_pd(s.cut2);
  std::size_t found = 0;
  for (int r = 0; r < ranges; ++r) {
    for (std::uint32_t j = from[r]; j < to[r]; j += kLanes) {
      const __mmask8 live = live_lanes(j, to[r]);
      __m512d d[3];
      for (int a = 0; a < 3; ++a) {  // the particles of a cell are contiguous: plain loads
        d[a] = image(_mm512_sub_pd(_mm512_maskz_loadu_pd(live, c[a] + j), ci[a]), a);
      }
      const __m512d d2 = squared_norm8(d[0], d[1], d[2]);
      const __mmask8 hit = _mm512_mask_cmp_pd_mask(live, d2, cut2, _CMP_LT_OQ);
      append(out + found, hit,
             _mm256_add_epi32(_mm256_set1_epi32(static_cast<int>(j)), kLaneIndex));
      found += static_cast<std::size_t>(std::popcount(static_cast<unsigned>(hit)));
    }
  }
  return found;
}

bool scan_pairs_is_vectorised() {
  return true;
}

#else

std::size_t scan_pairs(const PairScan& s, std::size_t k, std::size_t end, ContactBatch& b) {
  return scan_pairs_scalar(s, k, end, b);
}

std::size_t select_pairs(const PairSelect& s, std::size_t k, std::size_t end, std::uint32_t* out) {
  return select_pairs_scalar(s, k, end, out);
}

std::size_t select_in_ranges(const PairSelect& s, const std::uint32_t* from,
                             const std::uint32_t* to, int ranges, double xi, double yi, double zi,
                             std::uint32_t* out) {
  return select_in_ranges_scalar(s, from, to, ranges, xi, yi, zi, out);
}

bool scan_pairs_is_vectorised() {
  return false;
}

#endif

}  // namespace chutelab::dem
