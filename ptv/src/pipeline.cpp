#include "chutelab/ptv/pipeline.hpp"

#include <algorithm>
#include <atomic>
#include <memory>
#include <opencv2/core/utility.hpp>

#include "chutelab/core/parallel.hpp"
#include "chutelab/core/progress.hpp"
#include "chutelab/ptv/preprocess.hpp"
#include "chutelab/ptv/smooth.hpp"
#include "chutelab/ptv/visibility.hpp"

namespace chutelab::ptv {

namespace {

constexpr std::size_t kBlock = 64;  // frames read and matched together

// A whole tracer image's flux: this quantile of a block's unsplit images (visibility.hpp).
// Measured with --min-seen 0.5: the median left 9 % ghosts on the DEM bed, whose images are
// mostly of partly hidden tracers (3.8 % at 0.75); 0.9 dropped whole tracers there, 3 of its
// 156 true tracks lost against 0.75.
constexpr double kWholeFluxQuantile = 0.75;

// A median needs frames enough that a frame is not most of its own background: below this the
// minimum is used.
constexpr std::size_t kMinMedianFrames = 8;

// A kept track's positions become the local quadratic's estimate (ptv/smooth.hpp), the
// triangulated ones kept beside them: the triangulations' errors are nearly independent from
// frame to frame (the images' noise, the pixel phase), and along the track they average out.
void smooth_positions(Track& track, int points) {
  track.triangulated = track.position;
  if (points <= 1) return;
  // A quadratic: a tracer between collisions falls and decelerates smoothly.
  constexpr int kOrder = 2;
  track.position = smooth_track(track.triangulated, track.flag, 1.0, points, kOrder).position;
}

// Frames and cameras are spread over the OpenMP threads; OpenCV's own pool (TBB) would start
// more threads inside each, which only spin and yield (12 % of a one-thread run's time).
class OpenCvThreadsOff {
 public:
  OpenCvThreadsOff() : before_(cv::getNumThreads()) { cv::setNumThreads(0); }
  ~OpenCvThreadsOff() { cv::setNumThreads(before_); }
  OpenCvThreadsOff(const OpenCvThreadsOff&) = delete;
  OpenCvThreadsOff& operator=(const OpenCvThreadsOff&) = delete;

 private:
  int before_;
};

struct Backgrounds {
  std::vector<Image> image;        // per camera (empty: none)
  std::vector<float> noise_floor;  // per camera: half the sampled frames' typical noise σ
  // The sampled frames' tracer signals, [camera][sample], kept for when their frame's turn
  // comes (they are in memory at once anyway): a short sequence would otherwise decode a third
  // of its frames twice.
  std::vector<std::size_t> sample;
  std::vector<SignalStack> signals;  // per camera, one frame per sample

  // The stored signal of (camera, frame), copied into `out`; false if the frame was not sampled.
  bool take_signal(std::size_t camera, std::size_t frame, Image& out) const {
    const auto it = std::lower_bound(sample.begin(), sample.end(), frame);
    if (it == sample.end() || *it != frame) return false;
    const SignalStack& stack = signals[camera];
    reuse_signal_image(out, stack.width(), stack.height());
    const std::span<const float> stored =
        stack.frame(static_cast<std::size_t>(it - sample.begin()));
    std::copy(stored.begin(), stored.end(), out.samples<float>().begin());
    return true;
  }
};

Backgrounds backgrounds(std::size_t cams, std::size_t frames, const FrameReader& read,
                        const DetectionOptions& o) {
  Backgrounds bg{std::vector<Image>(cams),
                 std::vector<float>(cams, 0.0f),
                 background_sample(frames, o.background_frames),
                 {}};
  const std::vector<std::size_t>& sample = bg.sample;
  bg.signals.resize(cams);
  std::vector<SignalStack>& signals = bg.signals;
  // Each camera's first sampled frame sizes its stack (ImageSequence::read checks that every
  // frame of a sequence has one size); then the other frames fill it. Errors are ordered by
  // camera, then frame; a camera without a stack has already failed at its first frame.
  const std::size_t m = sample.size();
  FirstError errors;
  const int cameras = m > 0 ? static_cast<int>(cams) : 0;
#pragma omp parallel for schedule(dynamic, 1)
  for (int c = 0; c < cameras; ++c) {
    const std::size_t cam = static_cast<std::size_t>(c);
    errors.run(cam * m, [&] {
      const Image frame = read(cam, sample[0]);
      signals[cam] = SignalStack(frame.width(), frame.height(), m);
      tracer_signal(frame, o.tracers, signals[cam].frame(0));
    });
  }
  const int jobs = m > 1 ? static_cast<int>(cams * (m - 1)) : 0;
#pragma omp parallel for schedule(dynamic, 1)
  for (int j = 0; j < jobs; ++j) {
    const std::size_t c = static_cast<std::size_t>(j) / (m - 1),
                      k = 1 + static_cast<std::size_t>(j) % (m - 1);
    if (signals[c].frames() == 0) continue;
    errors.run(c * m + k, [&] {
      const Image frame = read(c, sample[k]);
      CHUTELAB_ASSERT(frame.width() == signals[c].width() && frame.height() == signals[c].height());
      tracer_signal(frame, o.tracers, signals[c].frame(k));
    });
  }
  errors.rethrow();
  BackgroundKind kind = o.background;
  if (kind == BackgroundKind::median && sample.size() < kMinMedianFrames)
    kind = BackgroundKind::minimum;
  // One camera at a time, each spread over the threads (three cameras on two threads would
  // leave one idle for a third of the time).
  for (std::size_t c = 0; c < cams; ++c) {
    bg.image[c] = temporal_background(signals[c], kind);
    // The noise of a typical frame, from up to eight of the sample, flattened as every frame.
    const std::size_t step = std::max<std::size_t>(1, sample.size() / 8);
    std::vector<float> sigma((sample.size() + step - 1) / step);
    if (sigma.empty()) continue;  // no frames
    FirstError sigma_errors;
#pragma omp parallel for schedule(dynamic, 1)
    for (int i = 0; i < static_cast<int>(sigma.size()); ++i) {
      sigma_errors.run(static_cast<std::size_t>(i), [&] {
        Image s;
        bg.take_signal(c, sample[static_cast<std::size_t>(i) * step], s);
        flatten_signal(s, bg.image[c], o.highpass_block_px);
        sigma[static_cast<std::size_t>(i)] = robust_noise_sigma(s);
      });
    }
    sigma_errors.rethrow();
    std::nth_element(sigma.begin(), sigma.begin() + static_cast<std::ptrdiff_t>(sigma.size() / 2),
                     sigma.end());
    bg.noise_floor[c] = 0.5f * sigma[sigma.size() / 2];
  }
  return bg;
}

}  // namespace

TrackSet track_sequence(std::span<const Camera> cameras, std::size_t frames,
                        const FrameReader& read, const PtvOptions& o, const DetectionSink& sink,
                        PipelineStats* stats) {
  const OpenCvThreadsOff opencv_threads_off;
  const std::size_t nc = cameras.size();
  std::vector<const CameraModel*> models;
  TrackSet out;
  for (const Camera& c : cameras) {
    models.push_back(c.model);
    out.cameras.push_back(c.name);
  }
  out.fps = o.fps;
  out.frames = static_cast<std::int64_t>(frames);
  out.images_per_frame.assign(frames * nc, 0);
  out.particles_per_frame.assign(frames, 0);
  out.recovered_per_frame.assign(frames, 0);
  out.particle_offset.assign(1, 0);
  const Correspondence correspondence(models, o.correspondence);
  Tracker tracker(o.tracking, o.fps);
  PipelineStats st;
  Backgrounds bg = backgrounds(nc, frames, read, o.detection);

  Progress progress("ptv", frames, "frames");
  // A block's images, particles and counts; two of them, so that one block is tracked (in
  // frame order, on one thread) while the other threads detect and match the next.
  struct Block {
    std::size_t first = 0, n = 0;
    std::vector<Particles2D> detections;
    std::vector<Particles3D> particles;
    std::vector<CorrespondenceStats> cstats;
    std::vector<DetectionStats> dstats;
    std::unique_ptr<std::atomic<int>[]> cameras_done;  // per frame: camera images found
  };
  Block blocks[2];
  for (Block& k : blocks) {
    k.detections.resize(kBlock * nc);
    k.particles.resize(kBlock);
    k.cstats.resize(kBlock);
    k.dstats.resize(kBlock * nc);
    k.cameras_done = std::make_unique<std::atomic<int>[]>(kBlock);
  }
  // A whole tracer image's flux per camera, carried from block to block (visibility.hpp).
  std::vector<double> whole_flux(nc, 0.0);
  const double recover_radius =
      std::max(o.tracking.min_search_m, o.tracking.max_acceleration_m_s2 / (o.fps * o.fps));
  // Images to particles: called by every thread of a team, the work shared out by `omp for`.
  // Whichever thread finds a frame's last camera image matches the frame: no barrier between
  // detection and matching. Errors are ordered by frame, then camera, then matching.
  const auto detect_and_match = [&](Block& k, FirstError& errors) {
    const int jobs = static_cast<int>(k.n * nc);
#pragma omp for schedule(dynamic, 1)
    for (int j = 0; j < jobs; ++j) {
      const std::size_t f = static_cast<std::size_t>(j) / nc, c = static_cast<std::size_t>(j) % nc;
      errors.run(f * (nc + 1) + c, [&] {
        thread_local Image s;  // one signal buffer per thread, kept between frames
        if (!bg.take_signal(c, k.first + f, s))
          tracer_signal(read(c, k.first + f), o.detection.tracers, s);
        flatten_signal(s, bg.image[c], o.detection.highpass_block_px);
        k.detections[f * nc + c] =
            detect_particles(s, o.detection, &k.dstats[f * nc + c], bg.noise_floor[c]);
      });
      // acq_rel: the thread that counts the last camera sees the others' detections.
      if (k.cameras_done[f].fetch_add(1, std::memory_order_acq_rel) + 1 != static_cast<int>(nc))
        continue;
      errors.run(f * (nc + 1) + nc, [&] {
        k.particles[f] = correspondence.match(
            std::span<const Particles2D>(k.detections).subspan(f * nc, nc), &k.cstats[f]);
      });
    }
  };
  // Particles to tracks, frame by frame.
  const auto track = [&](Block& k) {
    if (o.correspondence.min_seen_fraction > 0.0)
      update_whole_tracer_flux(std::span<const Particles2D>(k.detections).first(k.n * nc), nc,
                               kWholeFluxQuantile, whole_flux);
    for (std::size_t f = 0; f < k.n; ++f) {
      const std::span<const Particles2D> images =
          std::span<const Particles2D>(k.detections).subspan(f * nc, nc);
      if (o.correspondence.min_seen_fraction > 0.0)
        st.partly_seen += drop_partly_seen(k.particles[f], images, whole_flux,
                                           o.correspondence.min_seen_fraction);
      if (sink) sink(k.first + f, images);
      for (std::size_t c = 0; c < nc; ++c) {
        out.images_per_frame[(k.first + f) * nc + c] = static_cast<std::int32_t>(images[c].size());
        st.images += images[c].size();
        st.split_blobs += k.dstats[f * nc + c].split_blobs;
      }
      st.ambiguous += k.cstats[f].ambiguous;
      std::size_t recovered = 0;
      const Recovery hook = [&](std::span<const Eigen::Vector3d> predicted, Particles3D& frame,
                                std::vector<std::uint8_t>& flags) {
        if (o.tracking.recover_merged)
          recover_at_predictions(correspondence, images, predicted, recover_radius,
                                 2.0 * o.correspondence.epipolar_band_px, frame, flags);
        recovered = static_cast<std::size_t>(std::count(flags.begin(), flags.end(), 1));
        out.particle_position.insert(out.particle_position.end(), frame.position.begin(),
                                     frame.position.end());
        out.particle_residual.insert(out.particle_residual.end(), frame.residual_px.begin(),
                                     frame.residual_px.end());
        out.particle_recovered.insert(out.particle_recovered.end(), flags.begin(), flags.end());
        out.particle_offset.push_back(static_cast<std::int64_t>(out.particle_position.size()));
      };
      const std::size_t found = k.particles[f].size();
      tracker.add_frame(std::move(k.particles[f]), hook);
      out.particles_per_frame[k.first + f] = static_cast<std::int32_t>(found + recovered);
      out.recovered_per_frame[k.first + f] = static_cast<std::int32_t>(recovered);
      st.particles += found + recovered;
      st.recovered += recovered;
      for (Track& t : tracker.take_finished()) out.tracks.push_back(std::move(t));
      progress.advance();
    }
  };
  // Block b + 1 is detected and matched while block b is tracked: the thread that tracks joins
  // the detection when it is done (dynamic schedules hand it what is left).
  Block* tracked = nullptr;
  for (std::size_t first = 0, b = 0; first < frames || tracked; first += kBlock, ++b) {
    Block* next = first < frames ? &blocks[b % 2] : nullptr;
    if (next) {
      next->first = first;
      next->n = std::min(kBlock, frames - first);
      for (std::size_t f = 0; f < kBlock; ++f) next->cameras_done[f].store(0);
    }
    FirstError errors, track_errors;
#pragma omp parallel
    {
#pragma omp single nowait
      if (tracked) track_errors.run(0, [&] { track(*tracked); });
      if (next) detect_and_match(*next, errors);
    }
    track_errors.rethrow();
    errors.rethrow();
    tracked = next;
  }
  tracker.finish();
  for (Track& t : tracker.take_finished()) out.tracks.push_back(std::move(t));
  std::sort(out.tracks.begin(), out.tracks.end(), [](const Track& a, const Track& b) {
    return a.first_frame < b.first_frame ||
           (a.first_frame == b.first_frame && a.position.front().z() < b.position.front().z());
  });
  // Apparent centres to bead centres: a constant shift in height, which tracking never sees.
  const Eigen::Vector3d shift(0.0, o.apparent_height_offset_m, 0.0);
  for (Eigen::Vector3d& p : out.particle_position) p -= shift;
  for (Track& t : out.tracks) {
    for (Eigen::Vector3d& p : t.position) p -= shift;
  }
  out.particle_track.assign(out.particle_position.size(), -1);
  out.particle_triangulated = out.particle_position;
  for (std::size_t t = 0; t < out.tracks.size(); ++t) {
    Track& tr = out.tracks[t];
    smooth_positions(tr, o.position_smoothing_points);
    for (std::size_t i = 0; i < tr.size(); ++i) {
      if (tr.particle[i] < 0) continue;
      const auto frame = static_cast<std::size_t>(tr.first_frame) + i;
      const std::size_t q = static_cast<std::size_t>(out.particle_offset[frame]) +
                            static_cast<std::size_t>(tr.particle[i]);
      out.particle_track[q] = static_cast<std::int32_t>(t);
      out.particle_position[q] = tr.position[i];
    }
  }
  st.dropped_short = tracker.dropped_short();
  progress.finish();
  if (stats) *stats = st;
  return out;
}

}  // namespace chutelab::ptv
