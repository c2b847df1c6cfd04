#pragma once
// Distance tests over pair lists, eight at a time. scan_pairs is the first stage of the
// particle–particle force loop: the near list scanned for pairs that may touch. Candidates go
// into a ContactBatch for the contact kernel; the springs of entries found apart are zeroed (a
// contact that has ended takes its history with it). select_pairs builds the near list from the
// Verlet list, select_in_ranges the Verlet list from the cells.
//
// The fast paths use AVX-512: a compress instead of the touching/apart branch, which
// mispredicts on a fraction of the entries in a flowing bed. The *_scalar functions are their
// references (tested against them) and the fallback on machines without AVX-512.
#include <array>
#include <cstddef>
#include <cstdint>

#include "chutelab/dem/contact_batch.hpp"

namespace chutelab::dem {

// Minimum image of a separation along an axis of the given period (0: not periodic). Positions
// are wrapped every step and list partners are within a cutoff far below half the period, so
// one correction suffices (std::round here was 15 % of a step).
inline double min_image(double period, double d) {
  if (period == 0.0) return d;
  const double half = 0.5 * period;
  if (d > half) return d - period;
  if (d < -half) return d + period;
  return d;
}

// A list of pairs and the positions it refers to.
struct PairSelect {
  const double *x, *y, *z;  // positions of `count` particles
  std::size_t count = 0;
  const std::uint32_t *owner, *partner;   // list entry k is the pair (owner[k], partner[k])
  std::array<double, 3> period{0, 0, 0};  // box length of each periodic axis, 0 if not periodic
  double cut2 = 0.0;                      // the distance tested, squared
};

// The same with the tangential spring of each entry; candidates are the pairs with |d|² below
// cut2 = (2·largest radius)².
struct PairScan : PairSelect {
  double *sx, *sy, *sz;  // seen from the owner
};

// Scans entries k, k+1, … until `end`, or until the batch could not take eight more, appending
// the candidates in list order. Returns the first entry not scanned.
std::size_t scan_pairs(const PairScan& scan, std::size_t k, std::size_t end, ContactBatch& batch);
std::size_t scan_pairs_scalar(const PairScan& scan, std::size_t k, std::size_t end,
                              ContactBatch& batch);
// The entries of [k, end) within a distance (minimum image), for building the near list from
// the Verlet list: their indices are written to `out`, which must have room for end − k +
// kSelectPadding. Returns how many there are.
constexpr std::size_t kSelectPadding = 8;
std::size_t select_pairs(const PairSelect& select, std::size_t k, std::size_t end,
                         std::uint32_t* out);
std::size_t select_pairs_scalar(const PairSelect& select, std::size_t k, std::size_t end,
                                std::uint32_t* out);

// For building the Verlet list: the particles j in the ranges [from[r], to[r]) (the cells
// around a particle, of the cell-sorted particles) within sqrt(cut2) of the point (xi, yi, zi),
// minimum image, written in range order and ascending within each to `out`, which must have
// room for the ranges' total length + kSelectPadding. Returns how many there are.
std::size_t select_in_ranges(const PairSelect& select, const std::uint32_t* from,
                             const std::uint32_t* to, int ranges, double xi, double yi, double zi,
                             std::uint32_t* out);
std::size_t select_in_ranges_scalar(const PairSelect& select, const std::uint32_t* from,
                                    const std::uint32_t* to, int ranges, double xi, double yi,
                                    double zi, std::uint32_t* out);

// Whether scan_pairs and select_pairs run the AVX-512 path on this build.
bool scan_pairs_is_vectorised();

}  // namespace chutelab::dem
