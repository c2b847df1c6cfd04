#pragma once
// Connected components of the pixels above a threshold (8-connected), by runs (Rosenfeld &
// Pfaltz 1966, the two-pass method on runs rather than pixels): each row's runs of pixels above
// the threshold, each joined to the runs of the row above it touches (union–find, the smaller
// label kept). Tracer images cover a few per cent of a frame, so the work goes with the runs,
// not the pixels; stretches without signal are skipped a vector of pixels at a time. The blobs are
// numbered in the raster order of their first pixel. (OpenCV's connectedComponents, which finds
// the same blobs, numbers them by blocks of two rows; the test holds one to the other.)

#include <cstdint>
#include <span>
#include <vector>

#include "chutelab/core/image.hpp"

namespace chutelab::ptv {

struct Blobs {
  struct Run {
    std::int32_t y = 0, x0 = 0, x1 = 0;  // pixels x0 … x1 of row y, inclusive
  };
  struct Box {
    std::int32_t x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // inclusive
    std::int32_t area = 0;                        // px
  };
  std::vector<Run> runs;                // grouped by blob, raster order within each
  std::vector<std::int32_t> run_start;  // blob b's runs: [run_start[b], run_start[b + 1])
  std::vector<Box> box;                 // per blob

  std::size_t size() const { return box.size(); }
  std::span<const Run> runs_of(std::size_t b) const {
    return std::span<const Run>(runs).subspan(
        static_cast<std::size_t>(run_start[b]),
        static_cast<std::size_t>(run_start[b + 1] - run_start[b]));
  }
};

// The blobs of the pixels of a single-channel float image strictly above `threshold`. `out`'s
// buffers are reused (no allocation per frame once they have grown).
void label_blobs(const Image& signal, float threshold, Blobs& out);

}  // namespace chutelab::ptv
