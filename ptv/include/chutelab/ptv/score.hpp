#pragma once
// How well a PTV run found what a synthetic sequence holds (issue #12): a tracks file scored
// against the `truth.h5` of `chutelab synth ptv`. Used by the tests, the benchmark and the
// `ptv_score` tool (docs/ptv.md "Scoring").
//
// Per frame, the true particles are the tracers every camera sees, at least
// `min_visible_fraction` of their disc each. A reconstruction is a particle of the tracks file's
// particles/ (kept track or not); it finds a true particle if it lies within `tolerance_m` of it
// (each true particle matched once, nearest first); a reconstruction within `track_tolerance_m`
// (half a diameter: inside no tracer) of no tracer at all, seen or hidden, is a ghost: it invents a
// particle. Tracks are scored by identity: their points matched to tracers within
// track_tolerance_m. A true track is a run of at least `min_track_frames` consecutive frames in
// which every camera sees a tracer (occlusion by a passing bead ends a run); it is recovered if
// one kept track, without an identity swap, holds the tracer in at least `track_coverage` of
// those frames (and in min_track_frames at least). A kept track swaps if its points match two
// different tracer ids (in two frames or more each). Tracers closer than a diameter to another
// (beads passing through each other: older analytic scenes, or the few the pushes of
// synth ptv leave) are left out of the track scores in those frames (they end a run and match
// no track point).

#include <filesystem>

#include "chutelab/ptv/tracks_file.hpp"

namespace chutelab::ptv {

struct ScoreOptions {
  double tolerance_m = 0.3e-3;        // accuracy: 0.1 d (issue #12)
  double track_tolerance_m = 1.5e-3;  // identity and ghosts: d/2, no two tracer centres closer
  double bead_diameter_m = 0.003;
  int min_track_frames = 10;
  double track_coverage = 0.8;
  // A tracer is seen by a camera if that camera sees at least this fraction of its disc (the
  // truth's visible_fraction); 0 counts every tracer that owns a single sub-pixel ray.
  double min_visible_fraction = 0.5;
};

struct PtvScore {
  std::size_t frames = 0;
  std::size_t true_particles = 0;  // tracer-frames seen by every camera
  std::size_t found = 0;           // of those, reconstructed within tolerance
  std::size_t reconstructions = 0;
  std::size_t ghosts = 0;
  double rms_error_m = 0.0;  // of the found ones
  double rms_error_xyz_m[3] = {0.0, 0.0, 0.0};
  double mean_error_xyz_m[3] = {0.0, 0.0, 0.0};    // bias: reconstructed − true
  double error_percentile_m[3] = {0.0, 0.0, 0.0};  // 50th, 90th and 98th of the found ones
  std::size_t true_tracks = 0;
  std::size_t tracks_recovered = 0;
  std::size_t kept_tracks = 0;
  std::size_t swapped_tracks = 0;         // kept tracks holding two tracer ids
  std::size_t track_points_on_truth = 0;  // measured points of kept tracks that find a tracer
  std::size_t track_points = 0;           // measured points of kept tracks

  double found_fraction() const;
  double ghost_fraction() const;
  double track_fraction() const;
};

PtvScore score_tracks(const std::filesystem::path& truth, const TrackSet& tracks,
                      const ScoreOptions& options = {});

// A few lines a person reads.
std::string score_text(const PtvScore& score);

}  // namespace chutelab::ptv
