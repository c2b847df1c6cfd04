#pragma once
// What one frame of a synthetic sequence shows, from an analytic scene or a DEM snapshot.
#include <cstdint>
#include <vector>

#include "chutelab/data_synthetic/render.hpp"
#include "chutelab/dem/run_file.hpp"

namespace chutelab::synth {

struct FrameScene {
  double time = 0.0;
  std::vector<std::int64_t> id;       // stable across frames: the truth matches beads by id
  std::vector<std::int32_t> species;  // DEM species index; 0 for analytic scenes
  SphereScene spheres;
};

// Snapshot `index` of a DEM run. Tracers are chosen by a hash of the id and `seed`, a fraction
// `tracer_fraction` of them, so a particle keeps its colour in every frame.
FrameScene dem_frame(const dem::RunReader& run, std::size_t index, std::uint64_t seed,
                     double tracer_fraction);

}  // namespace chutelab::synth
