#pragma once
// Track smoothing by a local polynomial (§4.5; a loess-like filter, Cleveland 1979): at each
// point of a track, a least-squares polynomial through the measured positions of a window of
// the track, weighted by the tricube kernel, evaluated and differentiated there. It gives
// `chutelab ptv` each tracked particle's position, the triangulations' frame-to-frame noise
// averaged along the track (docs/ptv.md "Positions along tracks"), and `ptv fields` the tracks'
// velocities.

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

namespace chutelab::ptv {

struct SmoothedTrack {
  std::vector<Eigen::Vector3d> position;  // m
  std::vector<Eigen::Vector3d> velocity;  // m/s; NaN where the window cannot give one
};

// `position` holds one point per consecutive frame and `flag` its Track flag: a bridged point
// (a prediction, not a measurement) weighs nothing in any fit but gets its window's value. The
// window of `points` (odd) keeps its length at the ends of the track, shifted inwards; a track
// shorter than it is fitted by one polynomial over all its points, of lower order if needed. A
// window holding fewer measured points than the polynomial's terms leaves the point as it is,
// with a NaN velocity. Needs points ≥ 2 and order ≥ 1 (a value and a slope).
SmoothedTrack smooth_track(std::span<const Eigen::Vector3d> position,
                           std::span<const std::uint8_t> flag, double fps, int points, int order);

// The same fit solved afresh at every point: the reference that smooth_track's filters are
// tested against.
SmoothedTrack smooth_track_reference(std::span<const Eigen::Vector3d> position,
                                     std::span<const std::uint8_t> flag, double fps, int points,
                                     int order);

}  // namespace chutelab::ptv
