#pragma once
// Tracking (§4.3): particles of successive frames linked into tracks by the predictive
// "4-frame best estimate" (Malik, Dracos & Papantoniou 1993; Ouellette, Xu & Bodenschatz 2006).
// A track's next position is predicted from a straight-line least-squares fit of its last few
// positions; each particle of the next frame near that prediction is scored by how well it, in
// turn, predicts a particle of the frame after (position, velocity and acceleration through the
// candidate), and links are made in order of that score, each particle and track once. A track
// with no particle near its prediction may bridge `max_gap` frames; particles left over start
// tracks of their own, linked first by nearest neighbour within the speed bound. Tracks shorter
// than `min_length` positions are dropped when they end.

#include <Eigen/Core>
#include <cstdint>
#include <deque>
#include <functional>
#include <optional>
#include <vector>

#include "chutelab/ptv/correspond.hpp"
#include "chutelab/ptv/options.hpp"

namespace chutelab::ptv {

// One finished track: consecutive frames, NaN-free positions; a bridged frame holds the
// prediction and is flagged.
struct Track {
  std::int64_t first_frame = 0;
  std::vector<Eigen::Vector3d> position;  // m, one per frame from first_frame
  // The triangulated positions, when `position` holds their smoothed estimate (chutelab ptv's
  // tracks); empty while tracking.
  std::vector<Eigen::Vector3d> triangulated;
  std::vector<float> residual_px;      // of the triangulation; NaN for a bridged frame
  std::vector<std::uint8_t> flag;      // kMeasured, kBridged or kRecovered
  std::vector<std::int32_t> particle;  // index in its frame's particles; −1 for a bridged frame
  std::size_t size() const { return position.size(); }
};
inline constexpr std::uint8_t kMeasured = 0, kBridged = 1, kRecovered = 2;

// Called with each frame as it will be linked: where the active tracks (of 3 positions or more)
// expect to be in it, so that the caller can look for particles the correspondence missed
// there (merged images, ambiguous sets) and add them, marking them in `recovered`.
using Recovery = std::function<void(std::span<const Eigen::Vector3d> predicted, Particles3D& frame,
                                    std::vector<std::uint8_t>& recovered)>;

class Tracker {
 public:
  Tracker(TrackingOptions options, double fps);
  // The particles of the next frame, in frame order; `recover`, if set, sees the frame first.
  void add_frame(Particles3D frame, const Recovery& recover = {});
  // Links the last frame and closes every open track.
  void finish();
  // Tracks finished so far (taken: the caller owns them).
  std::vector<Track> take_finished();
  std::size_t dropped_short() const { return dropped_short_; }

  // The straight-line least-squares prediction `ahead` frames past the last of `points`
  // (consecutive frames); a single point predicts itself.
  static Eigen::Vector3d predict(std::span<const Eigen::Vector3d> points, int ahead);

 private:
  struct Active {
    Track track;
    int gap = 0;  // frames since the last measured position
  };
  struct Frame {
    Particles3D particles;
    std::vector<std::uint8_t> recovered;
  };
  void link_next();
  void close(Active& a);

  TrackingOptions o_;
  double dt_;
  std::int64_t next_frame_ = 0;  // index of frames_.front()
  std::deque<Frame> frames_;     // the frame to link and the one after it
  std::vector<Active> active_;
  std::vector<Track> finished_;
  std::size_t dropped_short_ = 0;
};

}  // namespace chutelab::ptv
