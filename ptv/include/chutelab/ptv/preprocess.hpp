#pragma once
// Images to tracer signal (§4.3): a float image per frame in which tracer images are positive
// peaks on a flat, near-zero background. First the channel combination that makes a tracer
// bright (gray as it is, inverted for dark tracers, blue minus red and green for the rig's blue
// beads among clear glass on a white base, §4.2); then the static background, the temporal
// minimum or median over frames sampled through the sequence (bed, base, walls and their
// lighting do not move); then a high-pass, the frame minus its local mean over blocks several
// times a particle image's size, which removes what is left of slow illumination (the side
// lights) and leaves 3 px particle images as they are.

#include <cstdint>
#include <cstdlib>
#include <memory>
#include <span>
#include <utility>
#include <vector>

#include "chutelab/core/image.hpp"
#include "chutelab/ptv/options.hpp"

namespace chutelab::ptv {

// `automatic` made concrete for images with this many channels; blue needs colour images
// (a FieldUserError naming detection.tracers otherwise).
TracerKind resolve_tracers(TracerKind kind, int channels);

// Single-channel float, tracers positive; kind must be concrete. The second form reuses `out`'s
// buffer when it has the frame's size (no allocation per frame).
Image tracer_signal(const Image& frame, TracerKind kind);
void tracer_signal(const Image& frame, TracerKind kind, Image& out);
// Into a buffer of the frame's pixel count.
void tracer_signal(const Image& frame, TracerKind kind, std::span<float> out);
// Makes `out` a single-channel float image of width × height, keeping its buffer if it is one.
void reuse_signal_image(Image& out, int width, int height);

// The tracer signals of frames of one camera, in one block of memory, not zeroed. The
// background's sample (64 frames) is held at once; as 64 separate images it was zeroed and then
// faulted in page by page, a fifth of a short run's time. One block is advised to the kernel
// for large pages.
class SignalStack {
 public:
  SignalStack() = default;
  SignalStack(int width, int height, std::size_t frames);
  int width() const { return width_; }
  int height() const { return height_; }
  std::size_t frames() const { return frames_; }
  std::span<float> frame(std::size_t k);
  std::span<const float> frame(std::size_t k) const;

 private:
  struct Free {
    void operator()(float* p) const { std::free(p); }
  };
  std::unique_ptr<float[], Free> data_;
  int width_ = 0, height_ = 0;
  std::size_t frames_ = 0;
};

// The comparators (i < j: wire i gets the smaller) of Batcher's sorting network on n wires, n a
// power of two: 543 for 64 wires.
std::vector<std::pair<std::uint32_t, std::uint32_t>> batcher_sorting_network(std::size_t n);

// Per-pixel minimum or median over the given signals (all of one size). Empty for `off`. The
// median of an even count is the upper middle value (nth_element at m / 2).
Image temporal_background(std::span<const Image> signals, BackgroundKind kind);
Image temporal_background(const SignalStack& signals, BackgroundKind kind);

// signal − background (if any), then minus its local mean over blocks of highpass_block_px
// (if > 0); in place.
void flatten_signal(Image& signal, const Image& background, int highpass_block_px);

// Which frames of a sequence of n sample the background: at most `count`, evenly spaced.
std::vector<std::size_t> background_sample(std::size_t n, int count);

}  // namespace chutelab::ptv
