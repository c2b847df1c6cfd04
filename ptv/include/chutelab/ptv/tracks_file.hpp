#pragma once
// TRACKS.h5 (docs/formats.md "PTV tracks"): the tracks of one `chutelab ptv` run, with the
// counts per frame that say how much of each frame was found, written by `ptv` and read by
// `ptv fields`, the scorer and the validation stage.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "chutelab/core/hdf5.hpp"
#include "chutelab/ptv/track.hpp"

namespace chutelab::ptv {

struct TrackSet {
  double fps = 0.0;
  std::int64_t frames = 0;
  std::vector<std::string> cameras;
  std::vector<Track> tracks;
  std::vector<std::int32_t> images_per_frame;     // [frame × camera]: particle images detected
  std::vector<std::int32_t> particles_per_frame;  // [frame]: triangulated (recovered included)
  std::vector<std::int32_t> recovered_per_frame;  // [frame]: of those, found at predictions
  // Every particle triangulated, frame by frame (frame f: particle_offset[f] up to
  // particle_offset[f + 1]), with the kept track it belongs to (−1: none). Its position is its
  // track's where it has one (the smoothed estimate), else the triangulated one.
  std::vector<std::int64_t> particle_offset;
  std::vector<Eigen::Vector3d> particle_position;
  std::vector<Eigen::Vector3d> particle_triangulated;
  std::vector<float> particle_residual;
  std::vector<std::uint8_t> particle_recovered;
  std::vector<std::int32_t> particle_track;
  std::size_t points() const;
};

// Version 2: positions smoothed along tracks, the triangulated ones beside them. Version 1 files
// (triangulated positions alone) are read too, their positions taken for both.
inline constexpr const char* kTracksFormat = "chutelab-ptv-tracks 2";
inline constexpr const char* kTracksFormatV1 = "chutelab-ptv-tracks 1";

void write_tracks(H5Writer& out, const TrackSet& tracks);
// A file that is not a tracks file (or is damaged) is a UserError naming it.
TrackSet read_tracks(const std::filesystem::path& path);

}  // namespace chutelab::ptv
