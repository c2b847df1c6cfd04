#include "chutelab/data_synthetic/frame_scene.hpp"

#include "scatter.hpp"

namespace chutelab::synth {

FrameScene dem_frame(const dem::RunReader& run, std::size_t index, std::uint64_t seed,
                     double tracer_fraction) {
  const dem::Snapshot s = run.read(index);
  FrameScene fs;
  fs.time = s.time;
  fs.id = s.id;
  const std::size_t m = s.id.size();
  fs.species.resize(m);
  fs.spheres.centre.resize(m);
  fs.spheres.velocity.resize(m);
  fs.spheres.radius.resize(m);
  fs.spheres.tracer.resize(m);
  for (std::size_t i = 0; i < m; ++i) {
    fs.species[i] = static_cast<std::int32_t>(s.species[i]);
    fs.spheres.centre[i] = {s.position[3 * i], s.position[3 * i + 1], s.position[3 * i + 2]};
    fs.spheres.velocity[i] = {s.velocity[3 * i], s.velocity[3 * i + 1], s.velocity[3 * i + 2]};
    fs.spheres.radius[i] = 0.5 * run.species()[s.species[i]].diameter_m;
    fs.spheres.tracer[i] = tracer_of(s.id[i], seed, tracer_fraction) ? 1 : 0;
  }
  return fs;
}

}  // namespace chutelab::synth
