#include "chutelab/data_synthetic/ptv_scene.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include "chutelab/core/atomic_file.hpp"
#include "chutelab/core/error.hpp"
#include "chutelab/core/hdf5.hpp"
#include "chutelab/core/image_io.hpp"
#include "chutelab/core/parallel.hpp"
#include "chutelab/core/progress.hpp"
#include "scatter.hpp"

namespace chutelab::synth {

RenderOptions default_ptv_render() {
  RenderOptions r;
  r.supersampling = 2;
  r.exposure_s = 0.2e-3;  // within the 0.5 ms frame of 2000 fps; the thesis gives no exposure
  r.blur_samples = 3;
  r.base_rgb = {0.9, 0.9, 0.9};     // white base for PTV (§4.2)
  r.bead_rgb = {0.65, 0.65, 0.65};  // clear glass over the white base: a little darker than it
  r.colour = true;                  // the tracers are told apart by their colour
  r.read_noise = 0.01;
  r.photons_at_full_scale = 2000;  // short exposures: fewer photons than for PIV
  return r;
}

PtvCase read_ptv_case(const CaseSection& root) {
  PtvCase c;
  c.cameras = read_cameras(root);
  const CaseSection bed = root.section("bed");
  c.bed.bead_diameter_m = bed.number("diameter", c.bed.bead_diameter_m, Range::positive());
  c.bed.depth_m = bed.number("depth", c.bed.depth_m, Range::positive());
  c.bed.volume_fraction =
      bed.number("volume_fraction", c.bed.volume_fraction, Range{0.0, 0.4, false, true});
  c.bed.tracer_fraction = bed.number("tracer_fraction", c.bed.tracer_fraction, Range::closed(0, 1));
  c.bed.chute_width_m = bed.number("chute_width", c.bed.chute_width_m, Range::positive());
  c.bed.chute_length_m = bed.number("chute_length", c.bed.chute_length_m, Range::positive());
  if (c.bed.depth_m < c.bed.bead_diameter_m)
    throw UserError("key '" + bed.key_path("depth") + "' = " + format_number(c.bed.depth_m) +
                        " is less than one bead diameter (" + format_number(c.bed.bead_diameter_m) +
                        " m)",
                    bed.location("depth"));
  if (c.bed.chute_width_m < c.bed.bead_diameter_m)
    throw UserError("key '" + bed.key_path("chute_width") + "' is less than one bead diameter",
                    bed.location("chute_width"));
  const CaseSection t = root.section("tracks");
  c.tracks.speed_m_s = t.number("speed", c.tracks.speed_m_s);
  c.tracks.shear_per_s = t.number("shear", c.tracks.shear_per_s);
  c.tracks.acceleration_m_s2 = t.number("acceleration", c.tracks.acceleration_m_s2);
  c.tracks.spanwise_m_s = t.number("spanwise", c.tracks.spanwise_m_s);
  c.tracks.hop_amplitude_m =
      t.number("hop_amplitude", c.tracks.hop_amplitude_m, Range::non_negative());
  c.tracks.hop_frequency_hz =
      t.number("hop_frequency", c.tracks.hop_frequency_hz, Range::non_negative());
  const CaseSection seq = root.section("sequence");
  c.frames = static_cast<int>(seq.integer("frames", c.frames, Range::closed(1, 1000000)));
  c.fps = seq.number("fps", c.fps, Range::positive());
  c.seed = static_cast<std::uint64_t>(seq.integer("seed", 1, Range::closed(0, 1e15)));
  c.render = default_ptv_render();
  read_render_options(root.section("render"), c.render);
  c.render.seed = c.seed;
  if (c.render.exposure_s > 1.0 / c.fps)
    throw UserError(
        "key 'render.exposure' = " + format_number(c.render.exposure_s) +
            " s is longer than a frame (1/sequence.fps = " + format_number(1.0 / c.fps) + " s)",
        root.section("render").location("exposure"));
  const CaseSection p = root.section("plate");
  CalibrationPlate& plate = c.calibration.plate;
  const int rows = static_cast<int>(p.integer("rows", plate.layout.rows, Range::closed(2, 1000)));
  const int columns =
      static_cast<int>(p.integer("columns", plate.layout.columns, Range::closed(3, 1000)));
  PlateLayout& layout = plate.layout;
  layout = default_plate_layout(rows, columns);
  layout.pitch_m = p.number("pitch", layout.pitch_m, Range::positive());
  layout.dot_diameter_m = p.number("dot_diameter", layout.dot_diameter_m, Range::positive());
  layout.marker_diameter_m =
      p.number("marker_diameter", layout.marker_diameter_m, Range::positive());
  plate.length_m = p.number("length", plate.length_m, Range::positive());
  plate.width_m = p.number("width", plate.width_m, Range::positive());
  layout.origin_z_m = p.number("z_centre", 0.5 * c.bed.chute_length_m);
  if (layout.marker_diameter_m >= layout.pitch_m || layout.dot_diameter_m >= layout.pitch_m)
    throw UserError(
        "keys 'plate.dot_diameter' and 'plate.marker_diameter' must be less than 'plate.pitch'",
        p.location("marker_diameter"));
  // Calibration tells the markers from the dots by their size.
  if (layout.marker_diameter_m <= layout.dot_diameter_m)
    throw UserError("key 'plate.marker_diameter' must be larger than 'plate.dot_diameter'",
                    p.location("marker_diameter"));
  c.calibration.heights_m = p.numbers("heights", c.calibration.heights_m, Range::non_negative());
  if (c.calibration.heights_m.empty())
    throw UserError("key 'plate.heights' is empty: give at least one height (m)",
                    p.location("heights"));
  for (std::size_t a = 0; a < c.calibration.heights_m.size(); ++a) {
    for (std::size_t b = 0; b < a; ++b) {
      if (c.calibration.heights_m[a] == c.calibration.heights_m[b])
        throw UserError("key 'plate.heights' lists " + format_number(c.calibration.heights_m[a]) +
                            " twice: each placement needs a height of its own",
                        p.location("heights"));
    }
  }
  c.calibration.max_offset_m = p.number("max_offset", 0.0, Range::closed(0, 0.01));
  return c;
}

AnalyticBed::AnalyticBed(const PtvCase& c) : bed_(c.bed), tracks_(c.tracks) {
  const double d = bed_.bead_diameter_m, r = 0.5 * d, half = 0.5 * bed_.chute_width_m - r;
  const double a = tracks_.hop_amplitude_m;
  const double y_lo = r + a, y_hi = std::max(y_lo, bed_.depth_m - r - a);
  y_top_ = y_hi;
  const double volume = bed_.chute_width_m * bed_.depth_m * bed_.chute_length_m;
  const std::size_t target =
      checked_bead_count(bed_.volume_fraction * volume / (std::numbers::pi * d * d * d / 6.0),
                         "the bed (bed.chute_length, chute_width, depth, diameter)");
  std::mt19937_64 rng(c.seed);
  start_ = scatter_spheres({-half, y_lo, 0.0}, {half, y_hi, bed_.chute_length_m}, d, target, rng);
  std::uniform_real_distribution<double> angle(0.0, 2.0 * std::numbers::pi);
  std::bernoulli_distribution is_tracer(bed_.tracer_fraction);
  phase_.resize(start_.size());
  tracer_.resize(start_.size());
  for (std::size_t b = 0; b < start_.size(); ++b) {
    phase_[b] = angle(rng);
    tracer_[b] = is_tracer(rng) ? 1 : 0;
  }
}

namespace {

// Beads on analytic tracks pass through each other: shear and hops move neighbours at different
// speeds, where real beads would touch and push. A bead inside a tracer would cut the tracer's
// image for many frames and shift its centre in one camera and not another (the 400-tracer
// sequence had 46 % of its tracers cut so, and found a fifth fewer of them within 0.3 mm). So
// two tracers that reach into each other are both pushed back along their line of centres until
// they touch (their truth is where they are drawn), and then each glass bead that reaches into
// a tracer is pushed out until it touches it; two sweeps catch one pushed into a second tracer.
// Glass beads may still pass through each other: they only hide.
Eigen::Vector3d away_from(const Eigen::Vector3d& apart, double distance) {
  // Concentric beads have no line of centres: apart straight up.
  return distance > 0.0 ? Eigen::Vector3d(apart / distance) : Eigen::Vector3d::UnitY();
}

void push_tracers_apart(std::vector<Eigen::Vector3d>& centre,
                        const std::vector<std::uint8_t>& tracer, double diameter) {
  std::vector<std::size_t> tracers;
  for (std::size_t b = 0; b < centre.size(); ++b) {
    if (tracer[b]) tracers.push_back(b);
  }
  std::sort(tracers.begin(), tracers.end(),
            [&](std::size_t a, std::size_t b) { return centre[a].z() < centre[b].z(); });
  for (std::size_t i = 0; i < tracers.size(); ++i) {
    for (std::size_t j = i + 1; j < tracers.size(); ++j) {
      Eigen::Vector3d& a = centre[tracers[i]];
      Eigen::Vector3d& b = centre[tracers[j]];
      if (b.z() > a.z() + 2.0 * diameter) break;  // pushes move a bead by under a radius
      const Eigen::Vector3d apart = b - a;
      const double distance = apart.norm();
      if (distance >= diameter) continue;
      const Eigen::Vector3d half = 0.5 * (diameter - distance) * away_from(apart, distance);
      a -= half;
      b += half;
    }
  }
}

void push_glass_out_of_tracers(std::vector<Eigen::Vector3d>& centre,
                               const std::vector<std::uint8_t>& tracer, double diameter) {
  const double radius = 0.5 * diameter;
  std::vector<std::size_t> by_z(centre.size());
  std::vector<double> z_sorted(centre.size());
  for (std::size_t b = 0; b < by_z.size(); ++b) by_z[b] = b;
  for (int sweep = 0; sweep < 2; ++sweep) {
    // Searched in the sweep's starting heights along z: a push moves a bead by less than a
    // diameter, and the search reaches a diameter further.
    std::sort(by_z.begin(), by_z.end(),
              [&](std::size_t a, std::size_t b) { return centre[a].z() < centre[b].z(); });
    for (std::size_t k = 0; k < by_z.size(); ++k) z_sorted[k] = centre[by_z[k]].z();
    for (std::size_t t = 0; t < centre.size(); ++t) {
      if (!tracer[t]) continue;
      const double z = centre[t].z();
      const auto lo = std::lower_bound(z_sorted.begin(), z_sorted.end(), z - 2.0 * diameter);
      const auto hi = std::upper_bound(lo, z_sorted.end(), z + 2.0 * diameter);
      for (auto k = lo - z_sorted.begin(); k < hi - z_sorted.begin(); ++k) {
        const std::size_t g = by_z[static_cast<std::size_t>(k)];
        if (tracer[g]) continue;
        const Eigen::Vector3d apart = centre[g] - centre[t];
        const double distance = apart.norm();
        if (distance >= diameter) continue;
        centre[g] = centre[t] + diameter * away_from(apart, distance);
        // Not through the base: along it instead, to where the bead touches both.
        if (centre[g].y() < radius) {
          const Eigen::Vector2d across(apart.x(), apart.z());
          const Eigen::Vector2d way =
              across.norm() > 0.0 ? Eigen::Vector2d(across.normalized()) : Eigen::Vector2d(1, 0);
          const double dy = centre[t].y() - radius;
          const double reach = std::sqrt(std::max(0.0, diameter * diameter - dy * dy));
          centre[g] = {centre[t].x() + reach * way.x(), radius, centre[t].z() + reach * way.y()};
        }
      }
    }
  }
}

}  // namespace

FrameScene AnalyticBed::free_frame(double t) const {
  const std::size_t n = start_.size();
  const double r = 0.5 * bed_.bead_diameter_m, half = 0.5 * bed_.chute_width_m - r;
  const double length = bed_.chute_length_m,
               omega = 2.0 * std::numbers::pi * tracks_.hop_frequency_hz;
  FrameScene fs;
  fs.time = t;
  fs.id.resize(n);
  fs.species.assign(n, 0);
  fs.spheres.centre.resize(n);
  fs.spheres.velocity.resize(n);
  fs.spheres.radius.assign(n, r);
  fs.spheres.tracer = tracer_;
  for (std::size_t b = 0; b < n; ++b) {
    const Eigen::Vector3d& p0 = start_[b];
    const double vz0 = tracks_.speed_m_s + tracks_.shear_per_s * (p0.y() - y_top_);
    const double z_run = p0.z() + vz0 * t + 0.5 * tracks_.acceleration_m_s2 * t * t;
    const double lap = std::floor(z_run / length);
    // Spanwise: a triangle wave, i.e. specular reflection at the walls x = ±half.
    double x = p0.x(), vx = tracks_.spanwise_m_s;
    if (half > 0.0) {
      const double m =
          std::fmod(std::fmod(p0.x() + half + vx * t, 4.0 * half) + 4.0 * half, 4.0 * half);
      x = (m < 2.0 * half ? m : 4.0 * half - m) - half;
      if (m >= 2.0 * half) vx = -vx;
    }
    const double s = omega * t + phase_[b];
    fs.id[b] = static_cast<std::int64_t>(b) +
               static_cast<std::int64_t>(lap) * static_cast<std::int64_t>(n);
    fs.spheres.centre[b] = {x, p0.y() + tracks_.hop_amplitude_m * std::sin(s),
                            z_run - lap * length};
    fs.spheres.velocity[b] = {vx, tracks_.hop_amplitude_m * omega * std::cos(s),
                              vz0 + tracks_.acceleration_m_s2 * t};
  }
  return fs;
}

// The pushes of push_tracers_apart and push_glass_out_of_tracers, then back into the chute: a
// push may reach over the base, a wall or the chute's end, where the free tracks never go.
// Clamped at the ends, not wrapped: a wrap would carry the bead's lap, and so its id, with it.
void AnalyticBed::resolve_contacts(std::vector<Eigen::Vector3d>& centre) const {
  const double d = bed_.bead_diameter_m, r = 0.5 * d, half = 0.5 * bed_.chute_width_m - r;
  push_tracers_apart(centre, tracer_, d);
  push_glass_out_of_tracers(centre, tracer_, d);
  for (Eigen::Vector3d& p : centre) {
    p.x() = std::clamp(p.x(), -half, half);
    p.y() = std::max(p.y(), r);
    p.z() = std::clamp(p.z(), 0.0, std::nextafter(bed_.chute_length_m, 0.0));
  }
}

// A pushed bead keeps its track's velocity (the motion blur and the truth's velocities): a
// push follows the free track's geometry, and a glass bead's push can swing round a tracer in
// a few frames, which as a velocity would smear it over the image.
FrameScene AnalyticBed::frame(double t) const {
  FrameScene fs = free_frame(t);
  resolve_contacts(fs.spheres.centre);
  return fs;
}

namespace {

void make_folders(const std::filesystem::path& dir, const std::vector<NamedCamera>& cameras) {
  for (const NamedCamera& cam : cameras) {
    std::error_code ec;
    std::filesystem::create_directories(dir / cam.name, ec);
    if (ec || !std::filesystem::is_directory(dir / cam.name))
      throw UserError("cannot create output directory", (dir / cam.name).string());
  }
}

void write_cameras(H5Writer& out, const std::vector<NamedCamera>& cameras) {
  std::string names;
  for (std::size_t c = 0; c < cameras.size(); ++c) {
    write_pinhole_camera(out, "cameras/" + cameras[c].name, cameras[c].camera);
    out.set_attribute("cameras/" + cameras[c].name, "index", static_cast<std::int64_t>(c));
    names += (c ? "," : "") + cameras[c].name;
  }
  out.set_attribute("cameras", "names", names);
}

std::vector<RayTable> ray_tables(const PtvCase& c) {
  std::vector<RayTable> rays;
  for (const NamedCamera& cam : c.cameras) rays.emplace_back(cam.camera, c.render.supersampling);
  return rays;
}

std::string numbered(const char* stem, std::size_t k) {
  return std::string(stem) + "_" + six_digits(k) + ".png";
}

}  // namespace

SynthSummary render_ptv_sequence(const PtvCase& c, std::size_t frames, const FrameSource& source,
                                 const std::filesystem::path& dir, const std::string& parameters) {
  make_folders(dir, c.cameras);
  const std::vector<RayTable> rays = ray_tables(c);
  const std::size_t cams = c.cameras.size();
  H5Writer out(dir / "truth.h5");
  out.write_provenance(parameters);
  out.set_attribute("/", "format", std::string("chutelab-synth-ptv 1"));
  write_cameras(out, c.cameras);
  std::vector<double> times;
  Progress progress("synth", frames * cams, "images");
  std::size_t visible_total = 0, beads_total = 0, bead_count = 0;
  // Blocks of frames: render in parallel (frames × cameras), then write their truth in order,
  // so a long sequence never holds more than a block in memory.
  const std::size_t block = 32;
  for (std::size_t first = 0; first < frames; first += block) {
    const std::size_t n = std::min(block, frames - first);
    std::vector<FrameScene> scenes;
    for (std::size_t f = first; f < first + n; ++f) scenes.push_back(source(f));
    std::vector<RenderResult> results(n * cams);
    FirstError errors;
    const int jobs = static_cast<int>(n * cams);
#pragma omp parallel for schedule(dynamic, 1)
    for (int k = 0; k < jobs; ++k) {
      errors.run(static_cast<std::size_t>(k), [&] {
        const std::size_t f = static_cast<std::size_t>(k) / cams,
                          cam = static_cast<std::size_t>(k) % cams;
        RenderOptions ro = c.render;
        ro.seed = c.seed * 1000003ULL + (first + f) * cams +
                  cam;  // per image: same bytes on any thread count
        results[k] = render_spheres(rays[cam], scenes[f].spheres, ro);
        write_image(dir / c.cameras[cam].name / numbered("frame", first + f), results[k].image);
        results[k].image = Image();
        progress.advance();
      });
    }
    errors.rethrow();
    for (std::size_t f = 0; f < n; ++f) {
      const FrameScene& s = scenes[f];
      const std::size_t m = s.id.size();
      std::vector<double> pos(3 * m), vel(3 * m, 0.0), proj(cams * m * 2);
      std::vector<std::uint8_t> visible(cams * m);
      std::vector<float> seen(cams * m);
      for (std::size_t b = 0; b < m; ++b) {
        for (int a = 0; a < 3; ++a) {
          pos[3 * b + a] = s.spheres.centre[b][a];
          if (!s.spheres.velocity.empty()) vel[3 * b + a] = s.spheres.velocity[b][a];
        }
      }
      for (std::size_t cam = 0; cam < cams; ++cam) {
        const RenderResult& r = results[f * cams + cam];
        for (std::size_t b = 0; b < m; ++b) {
          visible[cam * m + b] = r.visible[b];
          seen[cam * m + b] = r.disc_rays[b] > 0.0f
                                  ? std::min(1.0f, static_cast<float>(r.rays[b]) / r.disc_rays[b])
                                  : 0.0f;
          visible_total += r.visible[b];
          proj[(cam * m + b) * 2] = r.projected[b].x();
          proj[(cam * m + b) * 2 + 1] = r.projected[b].y();
        }
      }
      beads_total += m * cams;
      bead_count = std::max(bead_count, m);
      times.push_back(s.time);
      const std::string g = "frames/" + six_digits(first + f);
      out.write<std::int64_t>(g + "/id", s.id, {m}, {"", "bead ids"});
      out.write<std::int32_t>(g + "/species", s.species, {m},
                              {"", "DEM species index (0 for analytic scenes)"});
      out.write<std::uint8_t>(g + "/tracer", s.spheres.tracer, {m}, {"", "1: blue tracer"});
      out.write<double>(g + "/position", pos, {m, 3}, {"m", "bead centres, chute frame"});
      out.write<double>(g + "/velocity", vel, {m, 3}, {"m/s", "bead velocities, chute frame"});
      out.write<std::uint8_t>(g + "/visible", visible, {cams, m},
                              {"", "1: seen by camera (row: camera index)"});
      out.write<float>(g + "/visible_fraction", seen, {cams, m},
                       {"1", "fraction of the bead's disc the camera sees (occlusion)"});
      out.write<double>(g + "/projected", proj, {cams, m, 2},
                        {"px", "image of each centre per camera (NaN: behind)"});
    }
  }
  progress.finish();
  out.write<double>("frames/time", times, {times.size()}, {"s", "time of each frame"});
  out.commit();
  SynthSummary summary;
  summary.images = frames * cams;
  summary.objects = bead_count;
  summary.visible_fraction =
      beads_total ? static_cast<double>(visible_total) / static_cast<double>(beads_total) : 0.0;
  return summary;
}

SynthSummary render_calibration_views(const PtvCase& c, const std::filesystem::path& dir,
                                      const std::string& parameters) {
  make_folders(dir, c.cameras);
  const std::vector<RayTable> rays = ray_tables(c);
  const std::size_t cams = c.cameras.size(), heights = c.calibration.heights_m.size();
  // The positioning error of each placement (§4.3), drawn once from the seed.
  std::mt19937_64 rng(c.seed);
  std::uniform_real_distribution<double> error(-c.calibration.max_offset_m,
                                               c.calibration.max_offset_m);
  std::vector<Eigen::Vector3d> offsets(heights, Eigen::Vector3d::Zero());
  // The lowest placement lies on the base (the rig's 9 mm plate at 9 mm, §4.2, §4.3) and is
  // the reference the manifest names; the others stand on spacers and each has an error.
  const std::size_t reference = static_cast<std::size_t>(
      std::min_element(c.calibration.heights_m.begin(), c.calibration.heights_m.end()) -
      c.calibration.heights_m.begin());
  if (c.calibration.max_offset_m > 0.0) {
    for (std::size_t h = 0; h < heights; ++h) {
      const Eigen::Vector3d e(error(rng), error(rng), error(rng));
      if (h != reference) offsets[h] = e;
    }
  }
  Progress progress("synth", cams * heights, "views");
  FirstError errors;
  const int jobs = static_cast<int>(cams * heights);
#pragma omp parallel for schedule(dynamic, 1)
  for (int k = 0; k < jobs; ++k) {
    errors.run(static_cast<std::size_t>(k), [&] {
      const std::size_t cam = static_cast<std::size_t>(k) / heights,
                        h = static_cast<std::size_t>(k) % heights;
      RenderOptions ro = c.render;
      ro.seed = c.seed * 1000003ULL + static_cast<std::uint64_t>(k);
      const Image view =
          render_plate(rays[cam], c.calibration.plate, c.calibration.heights_m[h], offsets[h], ro);
      write_image(dir / c.cameras[cam].name / numbered("plate", h), view);
      progress.advance();
    });
  }
  errors.rethrow();
  progress.finish();

  // The manifest that calibrates these images unchanged: chutelab calib DIR/manifest.toml.
  std::vector<ManifestView> views;
  for (std::size_t cam = 0; cam < cams; ++cam) {
    for (std::size_t h = 0; h < heights; ++h) {
      views.push_back({c.cameras[cam].name, c.calibration.heights_m[h],
                       std::filesystem::path(c.cameras[cam].name) / numbered("plate", h)});
    }
  }
  AtomicTextFile manifest(dir / "manifest.toml");
  manifest.stream() << manifest_text(c.calibration.plate.layout, views,
                                     c.calibration.heights_m[reference]);
  manifest.commit();

  H5Writer out(dir / "truth.h5");
  out.write_provenance(parameters);
  out.set_attribute("/", "format", std::string("chutelab-synth-calib 2"));
  write_cameras(out, c.cameras);
  const CalibrationPlate& plate = c.calibration.plate;
  std::vector<double> off(3 * heights);
  for (std::size_t h = 0; h < heights; ++h) {
    for (int a = 0; a < 3; ++a) off[3 * h + a] = offsets[h][a];
  }
  out.write<double>("plate/height", c.calibration.heights_m, {heights},
                    {"m", "nominal height of each placement above the base"});
  out.write<double>("plate/offset", off, {heights, 3},
                    {"m", "positioning error of each placement, chute frame"});
  const std::vector<PlateDot> layout = plate_dots(plate, 0.0, Eigen::Vector3d::Zero());
  const std::size_t nd = layout.size();
  std::vector<std::int32_t> row(nd), column(nd);
  std::vector<std::uint8_t> marker(nd);
  std::vector<double> diameter(nd);
  for (std::size_t i = 0; i < nd; ++i) {
    row[i] = layout[i].row;
    column[i] = layout[i].column;
    marker[i] = layout[i].marker ? 1 : 0;
    diameter[i] = layout[i].diameter_m;
  }
  out.write<std::int32_t>("plate/row", row, {nd}, {"", "dot row (across the chute, x)"});
  out.write<std::int32_t>("plate/column", column, {nd}, {"", "dot column (along the chute, z)"});
  out.write<std::uint8_t>("plate/marker", marker, {nd},
                          {"", "1: one of the three larger marker dots"});
  out.write<double>("plate/diameter", diameter, {nd}, {"m", "dot diameter"});
  out.set_attribute("plate", "pitch_m", plate.layout.pitch_m);
  std::size_t inside = 0;
  for (std::size_t h = 0; h < heights; ++h) {
    const std::vector<PlateDot> dots = plate_dots(plate, c.calibration.heights_m[h], offsets[h]);
    std::vector<double> pos(3 * nd), proj(cams * nd * 2);
    std::vector<std::uint8_t> in_image(cams * nd);
    for (std::size_t i = 0; i < nd; ++i) {
      for (int a = 0; a < 3; ++a) pos[3 * i + a] = dots[i].centre[a];
      for (std::size_t cam = 0; cam < cams; ++cam) {
        const PinholeCamera& camera = c.cameras[cam].camera;
        const auto p = camera.project(dots[i].centre);
        const std::size_t k = cam * nd + i;
        proj[2 * k] = p ? p->x() : std::nan("");
        proj[2 * k + 1] = p ? p->y() : std::nan("");
        in_image[k] = p && camera.in_image(*p) ? 1 : 0;
        inside += in_image[k];
      }
    }
    const std::string g = "views/" + six_digits(h);
    out.write<double>(g + "/position", pos, {nd, 3},
                      {"m", "dot centres, chute frame (height and offset applied)"});
    out.write<double>(g + "/projected", proj, {cams, nd, 2},
                      {"px", "image of each dot centre per camera"});
    out.write<std::uint8_t>(g + "/in_image", in_image, {cams, nd},
                            {"", "1: the centre lies in the camera's image"});
  }
  out.commit();
  SynthSummary summary;
  summary.images = cams * heights;
  summary.objects = nd;
  summary.object_name = "dots";
  summary.visible_fraction = static_cast<double>(inside) / static_cast<double>(cams * heights * nd);
  return summary;
}

}  // namespace chutelab::synth
