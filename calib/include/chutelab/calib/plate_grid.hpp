#pragma once
// Which dot of the plate each blob is (§4.3 "identify the centre and orientation"). The blobs
// are first joined into a lattice by walking from dot to neighbouring dot, predicting each step
// from the last one actually taken, so lens distortion and perspective never accumulate; the
// lattice is then placed on the plate by the markers the manifest lists: of the four rotations
// and every marker-to-marker offset, the one under which every detected marker lands on a
// marker, no marker of the plate lands on a plain dot, and the most dots land on the plate.
// Two equally good placements are an error, never a guess. Cameras see the dotted face of the
// plate, so the lattice is never mirrored.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "chutelab/calib/dots.hpp"
#include "chutelab/core/calibration_manifest.hpp"

namespace chutelab::calib {

struct IndexedDot {
  std::size_t blob = 0;  // index into DotDetection::blobs
  int row = 0, column = 0;
  bool marker = false;
};

struct PlateIndexing {
  std::vector<IndexedDot> dots;
  std::size_t markers_found = 0;  // marker-sized blobs on the lattice
  std::size_t unindexed = 0;      // accepted blobs off the lattice or off the plate
  std::size_t off_plate = 0;      // of those, lattice dots beyond the plate's rows and columns
  std::size_t holes = 0;          // plate dots inside the lattice's extent with no blob
  double pitch_px = 0.0;          // median neighbour distance
};

// The indexing, or a one-line problem ("no marker-sized dot among 310").
struct IndexingResult {
  std::optional<PlateIndexing> indexing;
  std::string problem;
};

IndexingResult index_plate(const DotDetection& detection, const PlateLayout& plate);

}  // namespace chutelab::calib
