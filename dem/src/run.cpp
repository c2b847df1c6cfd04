#include "chutelab/dem/run.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>

#include "chutelab/core/atomic_file.hpp"
#include "chutelab/core/error.hpp"
#include "chutelab/core/field_error.hpp"
#include "chutelab/core/outputs.hpp"
#include "chutelab/core/progress.hpp"
#include "chutelab/core/run_context.hpp"
#include "chutelab/dem/case.hpp"
#include "chutelab/dem/measure.hpp"
#include "chutelab/dem/run_file.hpp"

namespace chutelab::dem {

std::string default_checkpoint_path(const std::string& out) {
  std::filesystem::path p(out);
  p.replace_extension(".checkpoint.h5");
  return p.string();
}

namespace {

// Steps between events: a whole number of time steps, at least one.
std::uint64_t steps_per(double interval_s, double dt_s) {
  if (interval_s <= 0.0) return 0;
  return std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::llround(interval_s / dt_s)));
}

void write_trajectory_rows(AtomicTextFile& csv, const System& s,
                           const std::vector<std::int64_t>& ids) {
  const ParticleData& p = s.particles();
  char line[512];
  for (std::int64_t id : ids) {
    const std::int64_t i = s.index_of(id);
    if (i < 0) continue;  // no longer in the system
    const auto k = static_cast<std::size_t>(i);
    std::snprintf(line, sizeof line, "%.9g,%lld,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n",
                  s.time(), static_cast<long long>(id), p.x[k], p.y[k], p.z[k], p.vx[k], p.vy[k],
                  p.vz[k], p.wx[k], p.wy[k], p.wz[k]);
    csv.stream() << line;
  }
}

[[noreturn]] void fail(std::string field, std::string problem) {
  throw FieldUserError({std::move(field), std::move(problem)});
}

void validate_options(const DemRunOptions& o) {
  if (o.out.empty()) fail("out", "no run file given");
  if (o.duration_s && !(*o.duration_s > 0.0 && std::isfinite(*o.duration_s))) {
    fail("duration_s", format_number(*o.duration_s) + " must be finite and > 0");
  }
  if (o.trajectory_csv.empty() != o.trajectory_ids.empty()) {
    if (o.trajectory_csv.empty()) fail("trajectory_ids", "ids are for a trajectory CSV: give one");
    fail("trajectory_ids", "the trajectory CSV needs the particles to follow: ids 0,1,...");
  }
  const std::string checkpoint =
      o.checkpoint.empty() ? default_checkpoint_path(o.out) : o.checkpoint;
  const std::vector<NamedPath> outputs = {
      {o.out, "out"}, {xdmf_path(o.out), "out"}, {o.trajectory_csv, "trajectory_csv"}};
  // The checkpoint may replace the one the run restarts from (it is read whole, first).
  if (auto e = check_output_files({{o.case_path, "case_path"}, {o.restart, "restart"}}, outputs)) {
    throw FieldUserError(*e);
  }
  std::vector<NamedPath> all = outputs;
  all.push_back({checkpoint, "checkpoint"});
  if (auto e = check_output_files({{o.case_path, "case_path"}}, all)) throw FieldUserError(*e);
}

// The first particle with a non-finite position or velocity, if any.
std::optional<std::int64_t> non_finite_particle(const ParticleData& p) {
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double sum =
        p.x[i] + p.y[i] + p.z[i] + p.vx[i] + p.vy[i] + p.vz[i] + p.wx[i] + p.wy[i] + p.wz[i];
    if (!std::isfinite(sum)) return p.id[i];
  }
  return std::nullopt;
}

// "950 kB", "3.2 MB", "12 GB": sizes in messages.
std::string format_bytes(double bytes) {
  const char* units[] = {"bytes", "kB", "MB", "GB", "TB"};
  int u = 0;
  while (bytes >= 1000.0 && u < 4) {
    bytes /= 1000.0;
    ++u;
  }
  char text[32];
  std::snprintf(text, sizeof text, bytes < 10.0 && u > 0 ? "%.1f %s" : "%.0f %s", bytes, units[u]);
  return text;
}

// Bytes of one snapshot in RUN.h5 (id, species, three vectors and a radius per particle).
constexpr double kSnapshotBytesPerParticle = 8 + 4 + 3 * 24 + 4;

}  // namespace

DemRunSummary run_dem(const DemRunOptions& o) {
  validate_options(o);
  const DemCase dem_case = read_dem_case(o.case_path);
  const double duration = o.duration_s.value_or(dem_case.duration_s);
  const double dt = dem_case.system.dt_s;
  // Counted in floating point before anything is converted: --duration 1e300 is not 2^64 steps.
  const double wanted_steps = std::round(duration / dt);
  if (!(wanted_steps <= kMaxSteps)) {
    fail(o.duration_s ? "duration_s" : "case_path",
         "a duration of " + format_number(duration) + " s at dt = " + format_number(dt) + " s is " +
             format_number(wanted_steps) + " steps; at most " + format_number(kMaxSteps));
  }
  const auto total = static_cast<std::uint64_t>(wanted_steps);
  // The memory the engine will hold, said before the work (a large lattice takes a while to
  // build) and refused when the machine does not have it.
  const double particles = static_cast<double>(dem_case.particles.size());
  const double memory = particles * kBytesPerParticle, installed = physical_memory_bytes();
  if (installed > 0.0 && memory > 0.8 * installed) {
    fail("case_path", format_number(particles) + " particles need about " + format_bytes(memory) +
                          " of memory; this machine has " + format_bytes(installed));
  }
  if (!run_context().quiet && particles >= 1e6) {
    std::fprintf(stderr, "dem: %.0f particles, about %.1f GB of memory, %.3g steps\n", particles,
                 memory / 1e9, wanted_steps);
  }
  System system(dem_case.system);
  // The chute's operations: the drain after each of its steps, the feed before the next.
  std::shared_ptr<Outflow> outflow;
  std::shared_ptr<Inflow> inflow;
  if (dem_case.chute && dem_case.outflow) {
    outflow = std::make_shared<Outflow>(*dem_case.outflow, *dem_case.chute, system.config());
    system.add_operation(outflow);
  }
  if (dem_case.chute && dem_case.inflow) {
    inflow = std::make_shared<Inflow>(*dem_case.inflow, *dem_case.chute, system.config());
    system.add_operation(inflow);
  }
  std::size_t next_snapshot = 0;
  InflowState fed_before;
  double drained_before = 0.0;
  const std::string operations =
      describe_operations(dem_case.inflow ? &*dem_case.inflow : nullptr,
                          dem_case.outflow ? &*dem_case.outflow : nullptr);
  // What a checkpoint records of the chute's operations, now.
  const auto chute_checkpoint = [&] {
    ChuteCheckpoint c;
    c.settings = operations;
    if (inflow) c.inflow = inflow->state();
    c.drained_kg = outflow ? outflow->mass_kg() : 0.0;
    return c;
  };
  if (o.restart.empty()) {
    system.add_particles(dem_case.particles);
  } else {
    // Against the engine's own configuration, normalised as the checkpoint's was.
    Checkpoint c = read_checkpoint(o.restart, system.config());
    next_snapshot = c.next_snapshot;
    system.restore(std::move(c.particles), c.time, c.steps, c.springs);
    if (dem_case.chute) {
      if (!c.chute || (inflow && !c.chute->inflow)) {
        fail("restart", "the checkpoint has no feed or drain: it is not of this chute case");
      }
      check_same_settings("[inflow] and [outflow] settings differ", c.chute->settings, operations,
                          o.restart);
      if (inflow) {
        inflow->restore(*c.chute->inflow, system.time());
        fed_before = *c.chute->inflow;
      }
      if (outflow) {
        outflow->restore(c.chute->drained_kg, system.time());
        drained_before = c.chute->drained_kg;
      }
    }
  }
  if (system.step_count() >= total) {
    fail(!o.restart.empty() ? "restart"
         : o.duration_s     ? "duration_s"
                            : "case_path",
         "the run would end at step " + std::to_string(total) + " but starts at step " +
             std::to_string(system.step_count()) + ": nothing to do");
  }
  for (std::int64_t id : o.trajectory_ids) {
    if (system.index_of(id) < 0) {
      fail("trajectory_ids", "particle " + std::to_string(id) + " is not in the starting state");
    }
  }
  const std::uint64_t snap_every = steps_per(dem_case.output.snapshot_interval_s, dt);
  // Double frames: a second snapshot `second` steps after each regular one.
  const std::uint64_t second = dem_case.output.double_frame_dt_s > 0.0
                                   ? steps_per(dem_case.output.double_frame_dt_s, dt)
                                   : 0;
  const double snapshots =
      (static_cast<double>(total - system.step_count()) / static_cast<double>(snap_every) + 1.0) *
      (second > 0 ? 2.0 : 1.0);
  if (snapshots > kMaxSnapshots) {
    fail("case_path", format_number(std::round(snapshots)) + " snapshots; at most " +
                          format_number(kMaxSnapshots) + " (raise output.snapshot_interval)");
  }
  const double run_bytes =
      snapshots * kSnapshotBytesPerParticle * static_cast<double>(system.particles().size());
  std::error_code ec;
  const auto space = std::filesystem::space(std::filesystem::absolute(o.out).parent_path(), ec);
  if (!ec && run_bytes > static_cast<double>(space.available)) {
    fail("out", "the run file needs about " + format_bytes(run_bytes) + ", its disk has " +
                    format_bytes(static_cast<double>(space.available)) + " free (disk full)");
  }
  const auto is_snapshot = [&](std::uint64_t step) {
    return step % snap_every == 0 || (second > 0 && step % snap_every == second);
  };
  const auto next_snapshot_after = [&](std::uint64_t step) {
    std::uint64_t next = (step / snap_every + 1) * snap_every;
    if (second > 0) {
      const std::uint64_t partner = (step / snap_every) * snap_every + second;
      if (partner > step) next = std::min(next, partner);
    }
    return next;
  };
  const std::uint64_t ckpt_every = steps_per(dem_case.output.checkpoint_interval_s, dt);
  const std::string checkpoint =
      o.checkpoint.empty() ? default_checkpoint_path(o.out) : o.checkpoint;

  RunWriter run(o.out, dem_case);
  run.set_first_index(next_snapshot);
  std::optional<AtomicTextFile> csv;
  if (!o.trajectory_csv.empty()) {
    csv.emplace(o.trajectory_csv);
    csv->stream() << "t,id,x,y,z,vx,vy,vz,wx,wy,wz\n";
  }
  const auto snapshot = [&] {
    run.write_snapshot(system);
    if (csv) write_trajectory_rows(*csv, system, o.trajectory_ids);
  };
  const double start_time = system.time();
  if (o.restart.empty()) snapshot();  // the initial state

  const auto start = std::chrono::steady_clock::now();
  const std::uint64_t first_step = system.step_count();
  // Particle-steps done: summed chunk by chunk, as a fed chute's count grows from nothing.
  double particle_steps = 0.0;
  Progress progress("dem", total - first_step, "steps");
  char detail[160];
  std::string last_checkpoint = o.restart;
  while (system.step_count() < total) {
    const std::uint64_t now = system.step_count();
    // Run to the next snapshot, checkpoint or end, at most 1000 steps for progress reports.
    std::uint64_t next = std::min<std::uint64_t>(total, now + 1000);
    next = std::min(next, next_snapshot_after(now));
    if (ckpt_every) next = std::min(next, (now / ckpt_every + 1) * ckpt_every);
    const auto before = static_cast<double>(system.particles().size());
    system.run(next - now);
    particle_steps += 0.5 * (before + static_cast<double>(system.particles().size())) *
                      static_cast<double>(next - now);
    if (const auto id = non_finite_particle(system.particles())) {
      throw UserError(
          "the state turned non-finite by step " + std::to_string(system.step_count()) +
              " (particle " + std::to_string(*id) +
              "): dt too large for the contacts, or a particle escaped; " +
              (last_checkpoint.empty() ? "no checkpoint was written"
                                       : "the last good checkpoint is " + last_checkpoint),
          o.case_path);
    }
    progress.advance(next - now);
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const double rate = elapsed > 0 ? particle_steps / elapsed : 0.0;
    std::snprintf(detail, sizeof detail, "t = %.4g s, %zu particles, %.3g particle-steps/s",
                  system.time(), system.particles().size(), rate);
    progress.set_detail(detail);
    const std::uint64_t step = system.step_count();
    if (is_snapshot(step)) snapshot();
    if (ckpt_every && step % ckpt_every == 0 && step < total) {
      system.prepare_checkpoint();
      const ChuteCheckpoint chute = chute_checkpoint();
      write_checkpoint(checkpoint, system, next_snapshot + run.snapshots(), dem_case.text,
                       dem_case.chute ? &chute : nullptr);
      last_checkpoint = checkpoint;
    }
  }
  // A final checkpoint lets a finished run be extended with --restart and a longer --duration.
  // It is committed with the other outputs: all of them appear, or none.
  system.prepare_checkpoint();
  H5Writer final_checkpoint(checkpoint);
  const ChuteCheckpoint chute_now = chute_checkpoint();
  write_checkpoint(final_checkpoint, system, next_snapshot + run.snapshots(), dem_case.text,
                   dem_case.chute ? &chute_now : nullptr);
  if (dem_case.chute) {
    const int rough = dem_case.chute->rough_species;
    run.write_chute(
        *dem_case.chute,
        rough >= 0 ? dem_case.system.species[static_cast<std::size_t>(rough)].diameter_m : 0.0,
        inflow.get(), outflow.get(), dem_case.outflow.value_or(OutflowOptions{}),
        system.config().frame);
  }
  progress.finish();
  OutputSet outputs;
  std::optional<Measurements> measured;
  outputs.add(
      [&] {
        run.finish();
        // A chute run is measured from its own snapshots (read back from the unpublished
        // file), and the measurements join it. A restarted segment shorter than a snapshot
        // interval has none: `dem measure` can measure the runs together later.
        if (!dem_case.chute || run.snapshots() == 0) return;
        measured = measure_run(run.h5().unpublished_path(), o.measure);
        run.h5().reopen();
        write_measurements(run.h5(), *measured, "measurements");
        run.h5().finish();
      },
      [&] { run.publish(); });
  if (csv) outputs.add([&] { csv->finish(); }, [&] { csv->publish(); });
  outputs.add([&] { final_checkpoint.finish(); }, [&] { final_checkpoint.publish(); });
  outputs.commit();

  DemRunSummary s;
  s.steps = system.step_count() - first_step;
  s.particles = system.particles().size();
  s.snapshots = run.snapshots();
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  s.particle_steps_per_s = s.seconds > 0 ? particle_steps / s.seconds : 0;
  const double simulated = system.time() - start_time;
  if (inflow || outflow) s.chute = true;
  if (inflow) {
    s.fed_kg = inflow->state().mass_kg - fed_before.mass_kg;
    s.skipped_sites = inflow->state().skipped - fed_before.skipped;
  }
  if (outflow) {
    s.drained_kg = outflow->mass_kg() - drained_before;
    for (const ExitRecord& r : outflow->records()) s.spilled += r.spilled ? 1 : 0;
  }
  s.fed_kg_s = simulated > 0 ? s.fed_kg / simulated : 0.0;
  if (measured) s.measurements = summarize(*measured);
  s.drained_kg_s = simulated > 0 ? s.drained_kg / simulated : 0.0;
  return s;
}

}  // namespace chutelab::dem
