// chutelab dem: run the DEM of a case file (issue #4; docs/dem.md).
#include <iostream>
#include <memory>

#include "chutelab/core/field_error.hpp"
#include "chutelab/core/run_context.hpp"
#include "chutelab/dem/run.hpp"
#include "commands.hpp"

namespace chutelab::app {
namespace {

// Which flag sets which DemRunOptions field (the library names only fields).
constexpr FieldInput kDemFlags[] = {
    {"case_path", "case"},          {"out", "--out"},
    {"duration_s", "--duration"},   {"restart", "--restart"},
    {"checkpoint", "--checkpoint"}, {"trajectory_csv", "--trajectory-csv"},
    {"trajectory_ids", "--ids"},
};

}  // namespace

Action add_dem_command(CLI::App& sub) {
  auto o = std::make_shared<dem::DemRunOptions>();
  auto duration = std::make_shared<double>(0.0);
  sub.add_option("case", o->case_path, "Case file (TOML, keys in docs/dem.md)")->required();
  sub.add_option("--out", o->out, "Run file (HDF5; RUN.xmf beside it opens in ParaView)")
      ->required();
  CLI::Option* duration_flag = sub.add_option(
      "--duration", *duration, "Simulated time, s (default: the case's dem.duration)");
  sub.add_option("--restart", o->restart, "Continue from this checkpoint, bit for bit");
  sub.add_option("--checkpoint", o->checkpoint, "Checkpoint file (default RUN.checkpoint.h5)");
  sub.add_option("--trajectory-csv", o->trajectory_csv,
                 "CSV t,id,x,y,z,vx,vy,vz,wx,wy,wz of the --ids particles at every snapshot");
  sub.add_option("--ids", o->trajectory_ids, "Particle ids for --trajectory-csv")->delimiter(',');
  return [o, duration, duration_flag] {
    if (duration_flag->count() > 0) o->duration_s = *duration;
    dem::DemRunSummary s;
    with_field_inputs(kDemFlags, [&] { s = dem::run_dem(*o); });
    if (!run_context().quiet) {
      std::fprintf(
          stderr,
          "dem: %llu steps of %zu particles in %.1f s: %.3g particle-steps/s, %zu snapshots\n",
          static_cast<unsigned long long>(s.steps), s.particles, s.seconds, s.particle_steps_per_s,
          s.snapshots);
      if (s.chute) {
        std::fprintf(stderr, "dem: fed %.4g kg (%.4g kg/s), drained %.4g kg (%.4g kg/s)%s%s\n",
                     s.fed_kg, s.fed_kg_s, s.drained_kg, s.drained_kg_s,
                     s.skipped_sites ? ", sluice blocked: sites left empty " : "",
                     s.skipped_sites ? std::to_string(s.skipped_sites).c_str() : "");
        if (s.spilled)
          std::fprintf(stderr, "dem: %zu particles fell over a side wall\n", s.spilled);
        std::fputs(s.measurements.c_str(), stderr);
      }
    }
  };
}

}  // namespace chutelab::app
