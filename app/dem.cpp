// chutelab dem: run the DEM of a case file (issue #4; docs/dem.md).
#include <iostream>
#include <memory>

#include "chutelab/core/error.hpp"
#include "chutelab/core/field_error.hpp"
#include "chutelab/core/run_context.hpp"
#include "chutelab/dem/measure.hpp"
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

// The same for `dem measure` (measure.hpp's fields).
constexpr FieldInput kMeasureFlags[] = {
    {"run_file", "run"},
    {"out", "--out"},
    {"window", "--window"},
    {"column_dz_m", "--column-dz"},
    {"column_dx_m", "--column-dx"},
    {"top_count", "--top"},
    {"cell_m", "--cell"},
    {"steady_span_s", "--steady-span"},
    {"steady_tolerance", "--steady-tolerance"},
};

// `dem measure RUN.h5 --out MEAS.h5`: the measurements again, with other grids or windows.
CLI::App* add_measure_options(CLI::App& sub, dem::MeasureCommand& m, std::vector<double>& window) {
  CLI::App* measure = sub.add_subcommand(
      "measure", "Measurements of a chute run from its snapshots, with other grids or windows");
  dem::MeasureOptions& o = m.options;
  measure->add_option("run", m.run_file, "Run file of chutelab dem (a chute case)")->required();
  measure->add_option("--out", m.out, "Measurements file (HDF5, docs/formats.md)")->required();
  measure->add_option("--window", window, "Time window T0,T1 (s); default: the steady window")
      ->delimiter(',')
      ->expected(2);
  measure->add_option("--column-dz", o.column_dz_m, "Column length along the chute (m)")
      ->capture_default_str();
  measure->add_option("--column-dx", o.column_dx_m, "Column width across the chute (m)")
      ->capture_default_str();
  measure->add_option("--top", o.top_count, "Topmost particles per column for the surface")
      ->capture_default_str();
  measure->add_option("--cell", o.cell_m, "Cell size for temperatures and profiles (m)")
      ->capture_default_str();
  measure->add_option("--steady-span", o.steady_span_s, "Span of the steady test (s)")
      ->capture_default_str();
  measure
      ->add_option("--steady-tolerance", o.steady_tolerance,
                   "Drained rate within this fraction of the fed rate: steady")
      ->capture_default_str();
  return measure;
}

}  // namespace

Action add_dem_command(CLI::App& sub) {
  auto o = std::make_shared<dem::DemRunOptions>();
  auto duration = std::make_shared<double>(0.0);
  auto m = std::make_shared<dem::MeasureCommand>();
  auto window = std::make_shared<std::vector<double>>();
  // `case` and `--out` are checked in the action: `dem measure` has neither.
  CLI::Option* case_path =
      sub.add_option("case", o->case_path, "Case file (TOML, keys in docs/dem.md)");
  CLI::Option* out =
      sub.add_option("--out", o->out, "Run file (HDF5; RUN.xmf beside it opens in ParaView)");
  CLI::App* measure = add_measure_options(sub, *m, *window);
  CLI::Option* duration_flag = sub.add_option(
      "--duration", *duration, "Simulated time, s (default: the case's dem.duration)");
  sub.add_option("--restart", o->restart, "Continue from this checkpoint, bit for bit");
  sub.add_option("--checkpoint", o->checkpoint, "Checkpoint file (default RUN.checkpoint.h5)");
  sub.add_option("--trajectory-csv", o->trajectory_csv,
                 "CSV t,id,x,y,z,vx,vy,vz,wx,wy,wz of the --ids particles at every snapshot");
  sub.add_option("--ids", o->trajectory_ids, "Particle ids for --trajectory-csv")->delimiter(',');
  return [o, duration, duration_flag, m, window, measure, case_path, out] {
    if (measure->parsed()) {
      if (window->size() == 2) m->options.window = std::pair{(*window)[0], (*window)[1]};
      with_field_inputs(kMeasureFlags, [&] { dem::run_measure(*m); });
      return;
    }
    if (case_path->count() == 0) throw UserError("no case file given", "case");
    if (out->count() == 0) throw UserError("no run file given", "--out");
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
