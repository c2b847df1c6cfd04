#include "chutelab/ptv/blobs.hpp"

#include <algorithm>
#include <experimental/simd>
#include <numeric>

#include "chutelab/core/error.hpp"

namespace chutelab::ptv {

namespace {

// The runs of one row above t, appended. A vector of pixels is tested at once (std::simd, the
// machine's width: 16 floats with AVX-512), and only one with signal is walked pixel by pixel.
void row_runs(const float* row, int w, int y, float t, std::vector<Blobs::Run>& runs) {
  using Pixels = std::experimental::native_simd<float>;
  constexpr int kBlock = static_cast<int>(Pixels::size());
  int x = 0;
  while (x < w) {
    if (x + kBlock <= w &&
        std::experimental::none_of(Pixels(row + x, std::experimental::element_aligned) > t)) {
      x += kBlock;
      continue;
    }
    const int end = std::min(w, x + kBlock);
    for (; x < end; ++x) {
      if (!(row[x] > t)) continue;
      const int x0 = x;
      while (x + 1 < w && row[x + 1] > t) ++x;  // a run may cross the block's end
      runs.push_back({y, x0, x});
    }
  }
}

std::int32_t root(std::vector<std::int32_t>& parent, std::int32_t i) {
  while (parent[i] != i) {
    parent[i] = parent[parent[i]];  // path halving
    i = parent[i];
  }
  return i;
}

}  // namespace

void label_blobs(const Image& signal, float threshold, Blobs& out) {
  CHUTELAB_ASSERT(signal.channels() == 1 && signal.type() == PixelType::f32);
  const int w = signal.width(), h = signal.height();
  const float* px = signal.samples<float>().data();
  thread_local std::vector<Blobs::Run> runs;
  thread_local std::vector<std::int32_t> parent, label, count;
  runs.clear();
  // Pass 1: the runs, each joined to the touching runs of the row above. 8-connected: runs of
  // adjacent rows touch if their spans, each widened by a pixel, overlap.
  std::size_t above = 0, above_end = 0;
  parent.clear();
  for (int y = 0; y < h; ++y) {
    const std::size_t begin = runs.size();
    row_runs(px + static_cast<std::ptrdiff_t>(y) * w, w, y, threshold, runs);
    for (std::size_t r = begin; r < runs.size(); ++r) {
      parent.push_back(static_cast<std::int32_t>(r));
      // The runs above are in x order: one that ends left of this run's reach ends left of
      // every later run's too, so the sweep only moves forward.
      while (above < above_end && runs[above].x1 + 1 < runs[r].x0) ++above;
      for (std::size_t a = above; a < above_end && runs[a].x0 <= runs[r].x1 + 1; ++a) {
        const std::int32_t ra = root(parent, static_cast<std::int32_t>(a)),
                           rr = root(parent, static_cast<std::int32_t>(r));
        if (ra < rr) {
          parent[rr] = ra;
        } else if (rr < ra) {
          parent[ra] = rr;
        }
      }
    }
    above = begin;
    above_end = runs.size();
  }
  // Pass 2: a blob per root, numbered in the order of the roots, which are each component's
  // first run in raster order (unions keep the smaller index).
  const std::size_t n = runs.size();
  label.assign(n, -1);
  std::int32_t blobs = 0;
  for (std::size_t r = 0; r < n; ++r) {
    const std::int32_t q = root(parent, static_cast<std::int32_t>(r));
    if (label[q] < 0) label[q] = blobs++;
    label[r] = label[q];
  }
  // Runs grouped by blob (a counting sort, stable: raster order kept within a blob).
  count.assign(static_cast<std::size_t>(blobs) + 1, 0);
  for (std::size_t r = 0; r < n; ++r) ++count[static_cast<std::size_t>(label[r]) + 1];
  std::partial_sum(count.begin(), count.end(), count.begin());
  out.run_start.assign(count.begin(), count.end());
  out.runs.resize(n);
  out.box.assign(static_cast<std::size_t>(blobs), {});
  for (std::size_t r = 0; r < n; ++r)
    out.runs[static_cast<std::size_t>(count[label[r]]++)] = runs[r];
  for (std::int32_t b = 0; b < blobs; ++b) {
    Blobs::Box& box = out.box[static_cast<std::size_t>(b)];
    const auto rs = out.runs_of(static_cast<std::size_t>(b));
    box = {rs.front().x0, rs.front().y, rs.front().x1, rs.back().y, 0};
    for (const Blobs::Run& r : rs) {
      box.x0 = std::min(box.x0, r.x0);
      box.x1 = std::max(box.x1, r.x1);
      box.area += r.x1 - r.x0 + 1;
    }
  }
}

}  // namespace chutelab::ptv
