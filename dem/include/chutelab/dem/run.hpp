#pragma once
// `chutelab dem`: a case file to a run file. The program parses its flags into DemRunOptions
// and calls run_dem; the tests call it the same way.

#include <cstdint>
#include <string>
#include <vector>

namespace chutelab::dem {

struct DemRunOptions {
  std::string case_path;
  std::string out;             // RUN.h5 (and RUN.xmf beside it)
  double duration_s = 0.0;     // > 0 overrides the case's dem.duration
  std::string restart;         // checkpoint to continue from, or empty
  std::string checkpoint;      // where checkpoints go; default RUN.checkpoint.h5
  std::string trajectory_csv;  // t,id,x,y,z,vx,vy,vz,wx,wy,wz at every snapshot, or empty
  std::vector<std::int64_t> trajectory_ids;
};

struct DemRunSummary {
  std::uint64_t steps = 0;
  std::size_t particles = 0;
  std::size_t snapshots = 0;
  double seconds = 0.0;
  double particle_steps_per_s = 0.0;
};

DemRunSummary run_dem(const DemRunOptions& options);

// The default checkpoint path for a run file: RUN.checkpoint.h5.
std::string default_checkpoint_path(const std::string& out);

}  // namespace chutelab::dem
