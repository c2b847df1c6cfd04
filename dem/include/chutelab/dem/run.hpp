#pragma once
// `chutelab dem`: a case file to a run file. The program parses its flags into DemRunOptions
// and calls run_dem; the tests call it the same way.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "chutelab/dem/measure.hpp"

namespace chutelab::dem {

struct DemRunOptions {
  std::string case_path;
  std::string out;                   // RUN.h5 (and RUN.xmf beside it)
  std::optional<double> duration_s;  // overrides the case's dem.duration; > 0
  std::string restart;               // checkpoint to continue from, or empty
  std::string checkpoint;            // where checkpoints go; default RUN.checkpoint.h5
  std::string trajectory_csv;        // t,id,x,y,z,vx,vy,vz,wx,wy,wz at every snapshot, or empty
  std::vector<std::int64_t> trajectory_ids;
  MeasureOptions measure;  // a chute run's measurements (measure.hpp)
};

struct DemRunSummary {
  std::uint64_t steps = 0;
  std::size_t particles = 0;
  std::size_t snapshots = 0;
  double seconds = 0.0;
  double particle_steps_per_s = 0.0;  // the particles each step had, summed, over the seconds
  // A chute case's feed and drain over this run (kg, kg/s); zero without them.
  bool chute = false;
  double fed_kg = 0.0, drained_kg = 0.0;
  double fed_kg_s = 0.0, drained_kg_s = 0.0;  // over the run's simulated time
  std::uint64_t skipped_sites = 0;            // inflow sites left empty (a blocked sluice)
  std::size_t spilled = 0;                    // particles that fell over a side wall
  std::string measurements;                   // their summary, for a chute run
};

// Limits checked before a run starts (docs/dem.md "Limits"), with the particle limits of case.hpp.
inline constexpr double kMaxSteps = 1e10;     // 70 days of the peer case at 50 M particle-steps/s
inline constexpr double kMaxSnapshots = 1e6;  // groups in one run file

// Everything is checked before the first step: the options (a FieldUserError naming the field:
// "duration_s", "trajectory_ids", "out", ...), the case, the checkpoint's physics, the number of
// steps and snapshots and the disk space the run file needs. A state that turns non-finite stops
// the run with an error naming the step and a particle; the last checkpoint written stays. All
// outputs (RUN.h5, RUN.xmf, the trajectory CSV, the final checkpoint) appear together at the end.
DemRunSummary run_dem(const DemRunOptions& options);

// The default checkpoint path for a run file: RUN.checkpoint.h5.
std::string default_checkpoint_path(const std::string& out);

}  // namespace chutelab::dem
