#include "chutelab/data_synthetic/piv_scene.hpp"

#include <omp.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <unordered_map>

#include "chutelab/core/case_file.hpp"
#include "chutelab/core/error.hpp"
#include "chutelab/core/grid.hpp"
#include "chutelab/core/hdf5.hpp"
#include "chutelab/core/image_io.hpp"
#include "chutelab/core/parallel.hpp"
#include "chutelab/core/progress.hpp"
#include "chutelab/data_synthetic/cameras.hpp"
#include "scatter.hpp"

namespace chutelab::synth {

Eigen::Vector2d AnalyticFlow::velocity(double x, double z) const {
  double vx = spanwise_m_s, vz = speed_m_s;
  switch (kind) {
    case Kind::uniform:
      break;
    case Kind::shear:
      vz = speed_m_s + shear_per_s * x;
      break;
    case Kind::chute:  // a bead accelerating down a frictionless incline from z0
      vz = std::sqrt(std::max(0.0, speed_m_s * speed_m_s + 2.0 * acceleration_m_s2 * (z - z0_m)));
      break;
    case Kind::vortex: {
      // Lamb–Oseen: tangential u = U·(rc/r)·(1 − exp(−r²/rc²))/0.638 peaks at U near r = 1.12 rc.
      const double dx = x, dz = z - centre_z_m, r2 = dx * dx + dz * dz;
      if (r2 < 1e-18) return {vx, 0.0};
      const double rc = vortex_core_m;
      const double u = speed_m_s / 0.6382 * rc * (1.0 - std::exp(-r2 / (rc * rc))) / std::sqrt(r2);
      const double r = std::sqrt(r2);
      return {vx - u * dz / r, u * dx / r};
    }
  }
  return {vx, vz};
}

RenderOptions default_piv_render() {
  RenderOptions r;
  r.supersampling = 3;
  r.exposure_s = 0.3e-3;  // §2.2
  r.blur_samples = 3;
  r.base_rgb = {0.02, 0.02, 0.02};  // black base for PIV
  r.read_noise = 0.01;
  r.photons_at_full_scale = 4000;
  return r;
}

PivSceneOptions read_piv_scene(const CaseSection& root) {
  PivSceneOptions o;
  o.render = default_piv_render();
  // The camera is the case's (examples/synth_piv_chute.toml holds the rig's), not the code's.
  const CaseSection cam = root.section("camera");
  require_keys(cam, {"height", "z", "focal_length", "pixel_pitch", "width_px", "height_px"});
  o.camera_height_m = cam.number("height", Range::positive());
  o.camera_z_m = cam.number("z");
  o.intrinsics = read_intrinsics(cam, CameraIntrinsics{});
  const CaseSection beads = root.section("beads");
  o.bead_diameter_m = beads.number("diameter", 0.003, Range::positive());
  o.coverage = beads.number("coverage", 0.6, Range{0.0, 0.9, false, true});
  o.tracer_fraction = beads.number("tracer_fraction", 1.0 / 30.0, Range::closed(0, 1));
  o.chute_width_m = beads.number("chute_width", 0.08, Range::positive());
  const CaseSection flow = root.section("flow");
  const std::string kind = flow.string("type", "uniform", {"uniform", "shear", "vortex", "chute"});
  o.flow.kind = kind == "shear"    ? AnalyticFlow::Kind::shear
                : kind == "vortex" ? AnalyticFlow::Kind::vortex
                : kind == "chute"  ? AnalyticFlow::Kind::chute
                                   : AnalyticFlow::Kind::uniform;
  o.flow.speed_m_s = flow.number("speed", 2.0);
  o.flow.shear_per_s = flow.number("shear", 20.0);
  o.flow.acceleration_m_s2 = flow.number("acceleration", 4.9);
  o.flow.z0_m = flow.number("z0", 0.0);
  o.flow.vortex_core_m = flow.number("core_radius", 0.02, Range::positive());
  o.flow.centre_z_m = flow.number("centre_z", o.camera_z_m);
  o.flow.spanwise_m_s = flow.number("spanwise", 0.0);
  const CaseSection seq = root.section("sequence");
  o.pairs = static_cast<int>(seq.integer("pairs", 4, Range::closed(1, 100000)));
  o.dt_s = seq.number("dt", 1.2e-3, Range::positive());
  o.pair_interval_s = seq.number("pair_interval", 0.01, Range::positive());
  o.piv_window = static_cast<int>(seq.integer("truth_window", 16, Range::closed(8, 256)));
  const CaseSection r = root.section("render");
  read_render_options(r, o.render);
  o.seed = static_cast<std::uint64_t>(
      root.section("sequence").integer("seed", 1, Range::closed(0, 1e15)));
  o.render.seed = o.seed;
  return o;
}

PinholeCamera piv_camera(const PivSceneOptions& o) {
  // Straight down on the base; image "up" towards the left wall so image x runs downstream.
  const Eigen::Vector3d eye(0.0, o.camera_height_m, o.camera_z_m);
  return PinholeCamera(o.intrinsics, look_at(eye, {0.0, 0.0, o.camera_z_m}, {1.0, 0.0, 0.0}));
}

std::vector<FrameScene> analytic_frames(const PivSceneOptions& o) {
  // The field of view along the chute, with a margin for beads entering during the run.
  const double half_view =
      0.5 * o.intrinsics.width_px * o.camera_height_m / o.intrinsics.focal_px();
  const double travel =
      2.0 * std::abs(o.flow.speed_m_s) * (o.pairs * o.pair_interval_s + o.dt_s) + 0.05;
  std::mt19937_64 rng(o.seed);
  const double d = o.bead_diameter_m, r = 0.5 * d, half = 0.5 * o.chute_width_m - r;
  const double z_lo = o.camera_z_m - half_view - travel, z_hi = o.camera_z_m + half_view + 0.02;
  const std::size_t target = checked_bead_count(
      o.coverage * (2.0 * half) * (z_hi - z_lo) / (std::numbers::pi * d * d / 4.0),
      "the beads that pass the camera during the sequence (flow.speed, sequence.pairs)");
  const std::vector<Eigen::Vector3d> start =
      scatter_spheres({-half, r, z_lo}, {half, r, z_hi}, d, target, rng);
  std::bernoulli_distribution is_tracer(o.tracer_fraction);
  std::vector<std::uint8_t> tracer(start.size());
  for (auto& t : tracer) t = is_tracer(rng) ? 1 : 0;
  const int frames = 2 * o.pairs;
  std::vector<FrameScene> out(static_cast<std::size_t>(frames));
  for (int f = 0; f < frames; ++f) {
    FrameScene& fs = out[f];
    fs.time = (f / 2) * o.pair_interval_s + (f % 2) * o.dt_s;
    fs.id.resize(start.size());
    for (std::size_t b = 0; b < start.size(); ++b) fs.id[b] = static_cast<std::int64_t>(b);
    fs.species.assign(start.size(), 0);
    fs.spheres.centre.resize(start.size());
    fs.spheres.velocity.resize(start.size());
    fs.spheres.radius.assign(start.size(), r);
    fs.spheres.tracer = tracer;
  }
  // Bead paths: advected by the surface flow with RK4 steps of 0.1 ms, stored at frame times.
#pragma omp parallel for schedule(static)
  for (std::size_t b = 0; b < start.size(); ++b) {
    Eigen::Vector2d p(start[b].x(), start[b].z());
    double t = 0.0;
    const auto v = [&](const Eigen::Vector2d& q) { return o.flow.velocity(q.x(), q.y()); };
    for (int f = 0; f < frames; ++f) {
      while (t < out[f].time - 1e-12) {
        const double h = std::min(1e-4, out[f].time - t);
        const Eigen::Vector2d k1 = v(p), k2 = v(p + 0.5 * h * k1), k3 = v(p + 0.5 * h * k2),
                              k4 = v(p + h * k3);
        p += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        t += h;
      }
      const Eigen::Vector2d vel = v(p);
      out[f].spheres.centre[b] = {p.x(), r, p.y()};
      out[f].spheres.velocity[b] = {vel.x(), 0.0, vel.y()};
    }
  }
  return out;
}

std::vector<std::pair<std::size_t, std::size_t>> double_frame_pairs(const dem::RunReader& run,
                                                                    const std::string& name) {
  const double gap = run.double_frame_dt_s();
  if (!(gap > 0.0)) {
    throw UserError(
        "the DEM run was not written at double-frame timing: set "
        "output.double_frame_dt in its case (1.2e-3 s on the rig)",
        name);
  }
  // Frames A and B of a pair are double_frame_dt apart (to half a time step); a snapshot without
  // a partner may open or close the run (a restarted run starts with one), nowhere else.
  const std::size_t n = run.snapshot_count();
  const double tolerance = 0.5 * run.dt_s() + 1e-12 * gap;
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  for (std::size_t k = 0; k + 1 < n;) {
    if (std::abs(run.time(k + 1) - run.time(k) - gap) <= tolerance) {
      pairs.emplace_back(k, k + 1);
      k += 2;
      continue;
    }
    if (k != 0) {
      throw UserError("snapshots at t = " + format_number(run.time(k)) + " and " +
                          format_number(run.time(k + 1)) + " s are neither a double frame (" +
                          format_number(gap) + " s apart) nor the start of one",
                      name);
    }
    ++k;
  }
  if (pairs.empty()) {
    throw UserError("no two snapshots are " + format_number(gap) + " s apart: no PIV pair", name);
  }
  return pairs;
}

std::vector<FrameScene> dem_frames(const dem::RunReader& run, const PivSceneOptions& o,
                                   const std::string& name) {
  std::vector<FrameScene> out;
  for (const auto& [a, b] : double_frame_pairs(run, name)) {
    out.push_back(dem_frame(run, a, o.seed, o.tracer_fraction));
    out.push_back(dem_frame(run, b, o.seed, o.tracer_fraction));
  }
  return out;
}

SynthSummary render_piv_frames(const std::vector<FrameScene>& frames, const PivSceneOptions& o,
                               const std::filesystem::path& dir, const std::string& parameters) {
  CHUTELAB_ASSERT(frames.size() % 2 == 0);
  const PinholeCamera camera = piv_camera(o);
  const RayTable rays(camera, o.render.supersampling);
  const int count_frames = static_cast<int>(frames.size());
  // Render every frame; OpenMP over frames, each frame its own seed.
  std::vector<RenderResult> results(frames.size());
  Progress progress("synth", frames.size(), "frames");
  FirstError errors;
#pragma omp parallel for schedule(dynamic, 1)
  for (int f = 0; f < count_frames; ++f) {
    errors.run(static_cast<std::size_t>(f), [&] {
      RenderOptions ro = o.render;
      ro.seed = o.seed * 1000003ULL + static_cast<std::uint64_t>(f);
      results[f] = render_spheres(rays, frames[f].spheres, ro);
      char name[64];
      std::snprintf(name, sizeof name, "frame_%06d.png", f);
      write_image(dir / name, results[f].image);
      progress.advance();
    });
  }
  errors.rethrow();
  progress.finish();

  // Truth. Per frame: ids, positions, visibility, projected centres. Per pair: the
  // displacement field on the PIV grid, the mean projected displacement of the beads visible
  // in both frames (matched by id) whose mid-point lies in each window.
  H5Writer out(dir / "truth.h5");
  out.write_provenance(parameters);
  out.set_attribute("/", "format", std::string("chutelab-synth-piv 1"));
  write_pinhole_camera(out, "camera", camera);
  const auto& in = o.intrinsics;
  std::vector<double> times(frames.size());
  for (std::size_t f = 0; f < frames.size(); ++f) times[f] = frames[f].time;
  out.write<double>("frames/time", times, {frames.size()}, {"s", "time of each frame"});
  std::size_t visible_total = 0, beads_total = 0;
  for (std::size_t f = 0; f < frames.size(); ++f) {
    const std::size_t n = frames[f].id.size();
    std::vector<double> pos(3 * n), proj(2 * n);
    for (std::size_t b = 0; b < n; ++b) {
      for (int a = 0; a < 3; ++a) pos[3 * b + a] = frames[f].spheres.centre[b][a];
      proj[2 * b] = results[f].projected[b].x();
      proj[2 * b + 1] = results[f].projected[b].y();
      visible_total += results[f].visible[b];
    }
    beads_total += n;
    const std::string g = "frames/" + six_digits(f);
    out.write<std::int64_t>(g + "/id", frames[f].id, {n}, {"", "bead ids"});
    out.write<std::uint8_t>(g + "/tracer", frames[f].spheres.tracer, {n}, {"", "1: blue tracer"});
    out.write<double>(g + "/position", pos, {n, 3}, {"m", "bead centres, chute frame"});
    out.write<double>(g + "/projected", proj, {n, 2}, {"px", "image of each centre"});
    out.write<std::uint8_t>(g + "/visible", results[f].visible, {n}, {"", "1: seen by the camera"});
  }
  // The truth grid of `chutelab piv --window W` at 50 % overlap, final pass.
  const int win = o.piv_window, step = std::max(1, win / 2);
  Grid2D grid;
  grid.nx = (in.width_px - win) / step + 1;
  grid.ny = (in.height_px - win) / step + 1;
  grid.dx = grid.dy = step;
  grid.x0 = (in.width_px - ((grid.nx - 1) * step + win)) / 2 + 0.5 * (win - 1);
  grid.y0 = (in.height_px - ((grid.ny - 1) * step + win)) / 2 + 0.5 * (win - 1);
  const std::size_t pairs = frames.size() / 2;
  std::vector<double> u(pairs * grid.size(), std::nan("")), v = u;
  std::vector<std::int32_t> count(u.size(), 0);
  for (std::size_t p = 0; p < pairs; ++p) {
    const FrameScene &fa = frames[2 * p], &fb = frames[2 * p + 1];
    std::unordered_map<std::int64_t, std::size_t> in_b;
    for (std::size_t b = 0; b < fb.id.size(); ++b) in_b[fb.id[b]] = b;
    // What the camera sees: each bead weighted by the sub-pixel rays it owns in the two frames,
    // as the correlation weighs its image. An equal weight would count beads of a lower layer
    // that show a sliver between the top ones, and make the truth slower than the surface.
    std::vector<double> su(grid.size(), 0.0), sv(grid.size(), 0.0), sw(grid.size(), 0.0);
    for (std::size_t a = 0; a < fa.id.size(); ++a) {
      const auto it = in_b.find(fa.id[a]);
      if (it == in_b.end() || !results[2 * p].visible[a] || !results[2 * p + 1].visible[it->second])
        continue;
      const Eigen::Vector2d pa = results[2 * p].projected[a],
                            pb = results[2 * p + 1].projected[it->second];
      // A particle wrapped across a periodic boundary between the frames jumps by the period:
      // not a motion. Keep pairs whose image displacement agrees with the bead's velocity.
      const double gap = fb.time - fa.time;
      Eigen::Vector3d ahead = fa.spheres.centre[a];
      if (!fa.spheres.velocity.empty()) ahead += gap * fa.spheres.velocity[a];
      const auto ahead_px = camera.project(ahead);
      if (!ahead_px) continue;
      const Eigen::Vector2d expected = *ahead_px - pa;
      if ((pb - pa - expected).norm() > 1.0 + 0.5 * expected.norm()) continue;
      const Eigen::Vector2d mid = 0.5 * (pa + pb);
      const double weight =
          static_cast<double>(results[2 * p].rays[a] + results[2 * p + 1].rays[it->second]);
      for (int j = 0; j < grid.ny; ++j) {
        if (std::abs(mid.y() - grid.y(j)) > 0.5 * win) continue;
        for (int i = 0; i < grid.nx; ++i) {
          if (std::abs(mid.x() - grid.x(i)) > 0.5 * win) continue;
          const std::size_t k = grid.index(i, j);
          su[k] += weight * (pb.x() - pa.x());
          sv[k] += weight * (pb.y() - pa.y());
          sw[k] += weight;
          ++count[p * grid.size() + k];
        }
      }
    }
    for (std::size_t k = 0; k < grid.size(); ++k) {
      const std::int32_t m = count[p * grid.size() + k];
      if (m == 0) continue;
      u[p * grid.size() + k] = su[k] / sw[k];
      v[p * grid.size() + k] = sv[k] / sw[k];
    }
  }
  std::vector<double> gx(grid.nx), gy(grid.ny);
  for (int i = 0; i < grid.nx; ++i) gx[i] = grid.x(i);
  for (int j = 0; j < grid.ny; ++j) gy[j] = grid.y(j);
  const std::vector<std::size_t> shape = {pairs, static_cast<std::size_t>(grid.ny),
                                          static_cast<std::size_t>(grid.nx)};
  out.write<double>("piv/grid_x", gx, {gx.size()}, {"px", "window centres"});
  out.write<double>("piv/grid_y", gy, {gy.size()}, {"px", "window centres"});
  out.write<double>("piv/u", u, shape,
                    {"px",
                     "true displacement A→B: mean over the visible beads in each window, "
                     "weighted by the sub-pixel rays each bead owns in A and B"});
  out.write<double>("piv/v", v, shape, {"px", "true displacement A→B"});
  out.write<std::int32_t>("piv/count", count, shape, {"", "visible beads averaged per window"});
  out.commit();

  SynthSummary s;
  s.images = frames.size();
  s.objects = frames.empty() ? 0 : frames.front().id.size();
  s.visible_fraction =
      beads_total ? static_cast<double>(visible_total) / static_cast<double>(beads_total) : 0.0;
  return s;
}

}  // namespace chutelab::synth
