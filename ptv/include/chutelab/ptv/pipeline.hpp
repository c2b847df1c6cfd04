#pragma once
// The PTV chain of §4.3 over a whole sequence, in the order the thesis gives it: per camera the
// static background; then, per frame, tracer signal, background removed, high-pass, particle
// images; their correspondences triangulated; the particles linked into tracks, with particles
// recovered at the tracks' predictions. Frames are taken in blocks: images of a block are read,
// flattened and detected in parallel over frames and cameras, matched in parallel over frames,
// then tracked in frame order.

#include <functional>
#include <span>
#include <string>
#include <vector>

#include "chutelab/core/camera_model.hpp"
#include "chutelab/core/image.hpp"
#include "chutelab/ptv/correspond.hpp"
#include "chutelab/ptv/detect.hpp"
#include "chutelab/ptv/options.hpp"
#include "chutelab/ptv/tracks_file.hpp"

namespace chutelab::ptv {

// Frame f of camera c, as read from its file; called from several threads at once.
using FrameReader = std::function<Image(std::size_t camera, std::size_t frame)>;
// The particle images of frame f in every camera, called in frame order (for --particles-csv).
using DetectionSink = std::function<void(std::size_t frame, std::span<const Particles2D> images)>;

struct PipelineStats {
  std::size_t images = 0;       // particle images, all cameras and frames
  std::size_t particles = 0;    // triangulated
  std::size_t recovered = 0;    // of those, found at predictions
  std::size_t ambiguous = 0;    // candidate sets refused as ambiguous
  std::size_t split_blobs = 0;  // blobs split into several images
  std::size_t partly_seen = 0;  // particles dropped: some camera saw too little of them
  std::size_t dropped_short = 0;
};

struct Camera {
  std::string name;
  const CameraModel* model = nullptr;
};

// options.detection.tracers must already be concrete (resolve_tracers).
TrackSet track_sequence(std::span<const Camera> cameras, std::size_t frames,
                        const FrameReader& read, const PtvOptions& options,
                        const DetectionSink& sink = {}, PipelineStats* stats = nullptr);

}  // namespace chutelab::ptv
