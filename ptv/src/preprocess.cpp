#include "chutelab/ptv/preprocess.hpp"

#include <omp.h>
#include <sys/mman.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <new>
#include <opencv2/imgproc.hpp>
#include <utility>

#include "chutelab/core/error.hpp"

namespace chutelab::ptv {

TracerKind resolve_tracers(TracerKind kind, int channels) {
  if (kind == TracerKind::automatic) return channels == 3 ? TracerKind::blue : TracerKind::bright;
  if (kind == TracerKind::blue && channels != 3)
    throw FieldUserError({"detection.tracers",
                          "blue tracers need colour images, but these are gray: give colour "
                          "images or choose bright or dark tracers"});
  return kind;
}

namespace {

template <class T>
void combine(const Image& frame, TracerKind kind, std::span<float> out) {
  const std::span<const T> in = frame.samples<T>();
  const std::size_t n = out.size();
  if (frame.channels() == 3) {
    for (std::size_t i = 0; i < n; ++i) {
      const float r = static_cast<float>(in[3 * i]), g = static_cast<float>(in[3 * i + 1]),
                  b = static_cast<float>(in[3 * i + 2]);
      // Blue beads: blue minus the mean of red and green is zero for anything gray (glass,
      // base, walls), whatever its brightness. Gray and dark use Rec. 601 luma, as to_gray does.
      const float luma = 0.299f * r + 0.587f * g + 0.114f * b;
      out[i] =
          kind == TracerKind::blue ? b - 0.5f * (r + g) : (kind == TracerKind::dark ? -luma : luma);
    }
  } else {
    for (std::size_t i = 0; i < n; ++i) {
      const float v = static_cast<float>(in[i]);
      out[i] = kind == TracerKind::dark ? -v : v;
    }
  }
}

}  // namespace

Image tracer_signal(const Image& frame, TracerKind kind) {
  Image out;
  tracer_signal(frame, kind, out);
  return out;
}

void reuse_signal_image(Image& out, int width, int height) {
  if (out.width() != width || out.height() != height || out.channels() != 1 ||
      out.type() != PixelType::f32)
    out = Image(width, height, 1, PixelType::f32);
}

void tracer_signal(const Image& frame, TracerKind kind, Image& out) {
  reuse_signal_image(out, frame.width(), frame.height());
  tracer_signal(frame, kind, out.samples<float>());
}

void tracer_signal(const Image& frame, TracerKind kind, std::span<float> out) {
  CHUTELAB_ASSERT(kind != TracerKind::automatic);
  CHUTELAB_ASSERT(kind != TracerKind::blue || frame.channels() == 3);
  CHUTELAB_ASSERT(out.size() == static_cast<std::size_t>(frame.width()) *
                                    static_cast<std::size_t>(frame.height()));
  switch (frame.type()) {
    case PixelType::u8:
      combine<std::uint8_t>(frame, kind, out);
      break;
    case PixelType::u16:
      combine<std::uint16_t>(frame, kind, out);
      break;
    case PixelType::f32:
      combine<float>(frame, kind, out);
      break;
  }
}

SignalStack::SignalStack(int width, int height, std::size_t frames)
    : width_(width), height_(height), frames_(frames) {
  CHUTELAB_ASSERT(width >= 0 && height >= 0);
  // A whole number of 2 MB pages, aligned to one, so the kernel may back it with large pages.
  constexpr std::size_t kLargePage = std::size_t{2} << 20;
  const std::size_t bytes =
      static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * frames * sizeof(float);
  if (bytes == 0) return;
  const std::size_t rounded = (bytes + kLargePage - 1) / kLargePage * kLargePage;
  data_.reset(static_cast<float*>(std::aligned_alloc(kLargePage, rounded)));
  if (!data_) throw std::bad_alloc();
  madvise(data_.get(), rounded, MADV_HUGEPAGE);  // advice only: without it, small pages
}

std::span<float> SignalStack::frame(std::size_t k) {
  CHUTELAB_ASSERT(k < frames_);
  const std::size_t n = static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_);
  return {data_.get() + k * n, n};
}

std::span<const float> SignalStack::frame(std::size_t k) const {
  return const_cast<SignalStack*>(this)->frame(k);
}

std::vector<std::pair<std::uint32_t, std::uint32_t>> batcher_sorting_network(std::size_t n) {
  CHUTELAB_ASSERT(n > 0 && (n & (n - 1)) == 0);
  // Batcher's odd–even merge sort (Knuth, TAOCP vol. 3, §5.3.4): runs of p sorted wires are
  // merged into runs of 2p; in each merge, wires k apart are compared (k = p, p/2, …, 1), except
  // pairs that straddle two runs of 2p.
  std::vector<std::pair<std::uint32_t, std::uint32_t>> out;
  for (std::size_t p = 1; p < n; p *= 2) {
    for (std::size_t k = p; k >= 1; k /= 2) {
      for (std::size_t j = k % p; j + k < n; j += 2 * k) {
        for (std::size_t i = 0; i < k && i + j + k < n; ++i) {
          if ((i + j) / (2 * p) == (i + j + k) / (2 * p))
            out.emplace_back(static_cast<std::uint32_t>(i + j),
                             static_cast<std::uint32_t>(i + j + k));
        }
      }
    }
  }
  return out;
}

namespace {

// The background of frames given as m pointers to n samples each.
Image background_of(std::span<const float* const> in, int width, int height, BackgroundKind kind) {
  Image bg(width, height, 1, PixelType::f32);
  std::span<float> out = bg.samples<float>();
  const std::size_t n = out.size(), m = in.size();
  if (kind == BackgroundKind::minimum) {
    std::copy_n(in[0], n, out.begin());
    for (std::size_t k = 1; k < m; ++k) {
      for (std::size_t i = 0; i < n; ++i) out[i] = std::min(out[i], in[k][i]);
    }
    return bg;
  }
  // Tiles of pixels: each signal's stretch of a tile is copied into a row of the tile (the
  // frames are far apart in memory), padded to a power of two with +∞ rows, then sorted lane by
  // lane by Batcher's network: each comparator is a min and a max of two rows, which vectorise
  // across the tile's pixels (nth_element pixel by pixel took 1500 cycles a pixel, mostly in
  // mispredicted branches). Sorted, the median is row m / 2, as nth_element's would be.
  constexpr std::size_t kTile = 128;  // 64 rows of 128 floats: the tile stays in L1
  std::size_t rows = 1;
  while (rows < m) rows *= 2;
  const std::vector<std::pair<std::uint32_t, std::uint32_t>> network =
      batcher_sorting_network(rows);
  const auto tiles = static_cast<std::ptrdiff_t>((n + kTile - 1) / kTile);
  const int threads = omp_get_max_threads();
  std::vector<float> buffers(static_cast<std::size_t>(threads) * kTile * rows);
#pragma omp parallel num_threads(threads)
  {
    float* tile = buffers.data() + static_cast<std::size_t>(omp_get_thread_num()) * kTile * rows;
#pragma omp for schedule(static)
    for (std::ptrdiff_t t = 0; t < tiles; ++t) {
      const std::size_t t0 = static_cast<std::size_t>(t) * kTile;
      const std::size_t len = std::min(kTile, n - t0);
      for (std::size_t k = 0; k < m; ++k) std::copy(in[k] + t0, in[k] + t0 + len, tile + k * kTile);
      // The padding, every tile: a NaN sample would leave the network's +∞ rows changed.
      std::fill(tile + m * kTile, tile + rows * kTile, std::numeric_limits<float>::infinity());
      for (const auto& [i, j] : network) {
        float* a = tile + i * kTile;
        float* b = tile + j * kTile;
        for (std::size_t q = 0; q < kTile; ++q) {
          const float lo = std::min(a[q], b[q]), hi = std::max(a[q], b[q]);
          a[q] = lo;
          b[q] = hi;
        }
      }
      const float* median = tile + (m / 2) * kTile;
      std::copy(median, median + len, out.begin() + static_cast<std::ptrdiff_t>(t0));
    }
  }
  return bg;
}

}  // namespace

Image temporal_background(std::span<const Image> signals, BackgroundKind kind) {
  if (kind == BackgroundKind::off || signals.empty()) return {};
  const Image& first = signals.front();
  // Every signal's samples, checked here: nothing inside the parallel loop may throw.
  std::vector<const float*> in(signals.size());
  for (std::size_t k = 0; k < signals.size(); ++k) {
    CHUTELAB_ASSERT(signals[k].samples<float>().size() == first.sample_count());
    in[k] = signals[k].samples<float>().data();
  }
  return background_of(in, first.width(), first.height(), kind);
}

Image temporal_background(const SignalStack& signals, BackgroundKind kind) {
  if (kind == BackgroundKind::off || signals.frames() == 0) return {};
  std::vector<const float*> in(signals.frames());
  for (std::size_t k = 0; k < in.size(); ++k) in[k] = signals.frame(k).data();
  return background_of(in, signals.width(), signals.height(), kind);
}

namespace {

// s −= the coarse image interpolated bilinearly to w × h, with the sampling of OpenCV's
// INTER_LINEAR (pixel centres aligned, clamped at the edges), in one pass: along y once per row
// (the coarse image is a few values wide), then along x. Between two coarse centres the
// interpolation is a straight line in x, so each stretch of a row is one vectorised loop.
// Writing the full-size interpolated image and subtracting it took three passes over the frame.
void subtract_bilinear(const cv::Mat& coarse, int w, int h, std::span<float> s) {
  const int cw = coarse.cols, ch = coarse.rows;
  // Where output coordinate `out` samples the n_in coarse values: the left one and the weight
  // of the right one; false where clamped to an edge value.
  const auto source = [](int out, int n_in, int n_out, int& i0, float& f) {
    const float x =
        (static_cast<float>(out) + 0.5f) * static_cast<float>(n_in) / static_cast<float>(n_out) -
        0.5f;
    i0 = static_cast<int>(std::floor(x));
    f = x - static_cast<float>(i0);
    if (i0 < 0 || i0 >= n_in - 1) {
      i0 = std::clamp(i0, 0, n_in - 1);
      f = 0.0f;
      return false;
    }
    return true;
  };
  // The stretches of a row that share a left coarse value: [begin, end), the weight at begin
  // and its step per pixel (0 where clamped).
  struct Stretch {
    int begin, end, left;
    float f0, step;
  };
  thread_local std::vector<Stretch> stretches;
  thread_local std::vector<float> row;
  stretches.clear();
  for (int x = 0; x < w;) {
    int left = 0, next_left = 0;
    float f = 0.0f, next_f = 0.0f;
    const bool inside = source(x, cw, w, left, f);
    int end = x + 1;
    while (end < w && source(end, cw, w, next_left, next_f) == inside && next_left == left) ++end;
    stretches.push_back(
        {x, end, left, f, inside ? static_cast<float>(cw) / static_cast<float>(w) : 0.0f});
    x = end;
  }
  row.resize(static_cast<std::size_t>(cw) + 1);
  for (int y = 0; y < h; ++y) {
    int y0 = 0;
    float fy = 0.0f;
    source(y, ch, h, y0, fy);
    const float* a = coarse.ptr<float>(y0);
    const float* b = coarse.ptr<float>(std::min(y0 + 1, ch - 1));
    for (int i = 0; i < cw; ++i) row[i] = a[i] + fy * (b[i] - a[i]);
    row[cw] = row[cw - 1];  // the last value comes with a zero weight
    float* out = s.data() + static_cast<std::ptrdiff_t>(y) * w;
    for (const Stretch& t : stretches) {
      const float l = row[t.left], d = row[t.left + 1] - l;
      for (int x = t.begin; x < t.end; ++x)
        out[x] -= l + (t.f0 + static_cast<float>(x - t.begin) * t.step) * d;
    }
  }
}

// s −= background (none if null), and the means of s over block × block tiles into `coarse`, in
// one pass, for frames that are a whole number of blocks each way, where the means are what
// OpenCV's INTER_AREA gives. Column sums over a row of tiles vectorise; each tile's sum is
// then the sum of its columns'. The separate subtraction and resize were a quarter of
// detection's time.
void subtract_and_block_means(std::span<float> s, const float* background, int w, int h, int block,
                              cv::Mat& coarse) {
  const int bw = w / block, bh = h / block;
  coarse.create(bh, bw, CV_32F);
  thread_local std::vector<float> columns;
  columns.assign(static_cast<std::size_t>(w), 0.0f);
  const float scale = 1.0f / static_cast<float>(block * block);
  for (int by = 0; by < bh; ++by) {
    for (int y = by * block; y < (by + 1) * block; ++y) {
      float* row = s.data() + static_cast<std::ptrdiff_t>(y) * w;
      if (background) {
        const float* b = background + static_cast<std::ptrdiff_t>(y) * w;
        for (int x = 0; x < w; ++x) {
          row[x] -= b[x];
          columns[x] += row[x];
        }
      } else {
        for (int x = 0; x < w; ++x) columns[x] += row[x];
      }
    }
    float* out = coarse.ptr<float>(by);
    for (int bx = 0; bx < bw; ++bx) {
      float sum = 0.0f;
      for (int k = 0; k < block; ++k) sum += columns[bx * block + k];
      out[bx] = sum * scale;
    }
    std::fill(columns.begin(), columns.end(), 0.0f);
  }
}

}  // namespace

void flatten_signal(Image& signal, const Image& background, int highpass_block_px) {
  std::span<float> s = signal.samples<float>();
  const float* b = background.empty() ? nullptr : background.samples<float>().data();
  CHUTELAB_ASSERT(!b || background.samples<float>().size() == s.size());
  const int w = signal.width(), h = signal.height(), block = highpass_block_px;
  // The local mean: means over blocks of the given size (area resampling), interpolated back
  // bilinearly. It follows illumination that varies over tens of pixels and costs a fraction of
  // a Gaussian blur of that width (a 33-tap σ = 4 px Gaussian takes 1 ms per rig frame, this
  // 0.05 ms).
  thread_local cv::Mat coarse;
  if (block > 0 && w >= block && h >= block && w % block == 0 && h % block == 0) {
    subtract_and_block_means(s, b, w, h, block, coarse);
  } else {
    if (b) {
      for (std::size_t i = 0; i < s.size(); ++i) s[i] -= b[i];
    }
    if (block <= 0) return;
    const int bw = std::max(1, (w + block / 2) / block);
    const int bh = std::max(1, (h + block / 2) / block);
    cv::Mat m(h, w, CV_32F, s.data());
    cv::resize(m, coarse, cv::Size(bw, bh), 0, 0, cv::INTER_AREA);
  }
  subtract_bilinear(coarse, w, h, s);
}

std::vector<std::size_t> background_sample(std::size_t n, int count) {
  std::vector<std::size_t> frames;
  const std::size_t k = std::min(n, static_cast<std::size_t>(std::max(count, 1)));
  for (std::size_t i = 0; i < k; ++i) frames.push_back(i * n / k);
  return frames;
}

}  // namespace chutelab::ptv
