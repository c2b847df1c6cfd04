#include "chutelab/calib/run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <sstream>

#include "chutelab/calib/plate_grid.hpp"
#include "chutelab/calib/polynomial_fit.hpp"
#include "chutelab/calib/residual_figure.hpp"
#include "chutelab/core/atomic_file.hpp"
#include "chutelab/core/calibration_manifest.hpp"
#include "chutelab/core/case_file.hpp"
#include "chutelab/core/csv.hpp"
#include "chutelab/core/image_io.hpp"
#include "chutelab/core/outputs.hpp"
#include "chutelab/core/parallel.hpp"
#include "chutelab/core/progress.hpp"

namespace chutelab::calib {

std::optional<FieldError> CalibRunOptions::validate() const {
  if (manifest.empty() == points_csv.empty())
    return FieldError{"input", "give either a manifest or a points table, not both or neither"};
  if (out.empty()) return FieldError{"out", "no calibration file to write"};
  if (height_order != 2 && height_order != 3)
    return field_error("height_order", height_order, "must be 2 or 3");
  for (int a = 0; a < 2; ++a) {
    if (image_size[static_cast<std::size_t>(a)] < 0 ||
        image_size[static_cast<std::size_t>(a)] > 100000)
      return field_error("image_size", image_size[static_cast<std::size_t>(a)],
                         "must be 0 (unknown) to 100000 px");
  }
  if (!manifest.empty() && (image_size[0] || image_size[1]))
    return FieldError{"image_size", "the images give the size; only a points table needs it"};
  if (!points_csv.empty() && centre != CentreMethod::centroid)
    return FieldError{"centre", "a points table gives its centres; the method is for images"};
  return std::nullopt;
}

namespace {

// What one calibration works on: the cameras with their dots, the views, the placements, and
// one observation per dot (in the order of the cameras' dots).
struct Work {
  Calibration c;
  std::vector<Observation> obs;
  std::vector<std::pair<std::size_t, std::size_t>> dot_of;  // observation → (camera, dot)
  std::vector<Image> backgrounds;                           // per camera, for its figure
  std::string parameters;
  bool from_images = false;  // views of a manifest, not a points table
};

std::string figure_path(const std::string& out, const std::string& camera) {
  const std::filesystem::path p(out);
  return (p.parent_path() / (p.stem().string() + "_" + camera + "_residuals.png")).string();
}

std::string view_label(const std::string& camera, double height_m) {
  return "camera '" + camera + "', view at height " + format_number(height_m) + " m";
}

std::size_t camera_index(Work& w, const std::string& name, int width, int height,
                         const std::string& label, const std::string& input) {
  for (std::size_t k = 0; k < w.c.cameras.size(); ++k) {
    const CalibratedCamera& cam = w.c.cameras[k];
    if (cam.name != name) continue;
    if (cam.model.width_px() != width || cam.model.height_px() != height) {
      throw UserError(label + ": the image is " + std::to_string(width) + "x" +
                          std::to_string(height) + " px, camera '" + name + "' is " +
                          std::to_string(cam.model.width_px()) + "x" +
                          std::to_string(cam.model.height_px()) + " px in its other views",
                      input);
    }
    return k;
  }
  // A placeholder model of the right size until the fit replaces it.
  CameraIntrinsics in;
  in.width_px = width;
  in.height_px = height;
  w.c.cameras.push_back({name, CameraModel(PinholeCamera(in, Pose{})), std::nullopt, {}});
  w.backgrounds.emplace_back();
  return w.c.cameras.size() - 1;
}

void add_placements(Work& w, std::vector<double> heights, double reference_m) {
  std::sort(heights.begin(), heights.end());
  heights.erase(std::unique(heights.begin(), heights.end()), heights.end());
  w.c.placement_heights_m = heights;
  w.c.placements.resize(heights.size());
  for (std::size_t p = 0; p < heights.size(); ++p)
    w.c.placements[p].fixed = heights[p] == reference_m;
}

std::size_t placement_of(const Work& w, double height_m) {
  const auto& h = w.c.placement_heights_m;
  return static_cast<std::size_t>(std::find(h.begin(), h.end(), height_m) - h.begin());
}

struct MeasuredView {
  Image image;
  DotDetection detection;
  PlateIndexing indexing;
};

void measure_view(MeasuredView& m, const ManifestView& v, const PlateLayout& plate,
                  CentreMethod centre, const std::string& manifest) {
  DotDetectionOptions o;
  o.polarity = plate.polarity;
  o.centre = centre;
  m.detection = detect_dots(m.image, o);
  IndexingResult r = index_plate(m.detection, plate);
  const std::string label =
      view_label(v.camera, v.height_m) + " (" + v.image.filename().string() + ")";
  if (!r.indexing) {
    const std::string hint = m.detection.accepted() < 4
                                 ? " (are the dots " + std::string(enum_to_string(plate.polarity)) +
                                       "? key 'plate.dots')"
                                 : "";
    throw UserError(label + ": " + r.problem + hint, manifest);
  }
  // Grid dots beyond the plate's rows and columns: the manifest describes another plate, or
  // its markers are not where it says.
  const std::size_t grid = r.indexing->dots.size() + r.indexing->off_plate;
  if (r.indexing->off_plate > std::max<std::size_t>(2, grid / 50)) {
    throw UserError(label + ": " + std::to_string(r.indexing->off_plate) + " of " +
                        std::to_string(grid) + " grid dots lie off the plate's " +
                        std::to_string(plate.rows) + " x " + std::to_string(plate.columns) +
                        " dots placed by its markers: check plate.rows, plate.columns and "
                        "plate.markers",
                    manifest);
  }
  if (r.indexing->dots.size() < kMinDotsPerView) {
    throw UserError(label + ": " + std::to_string(r.indexing->dots.size()) +
                        " dots indexed, too few to fit (at least " +
                        std::to_string(kMinDotsPerView) + ")",
                    manifest);
  }
  m.indexing = std::move(*r.indexing);
}

Work from_manifest(const CalibRunOptions& o, const Manifest& m) {
  Work w;
  w.from_images = true;
  w.parameters = m.text;
  std::vector<double> heights;
  for (const auto& v : m.views) heights.push_back(v.height_m);
  add_placements(w, heights, m.reference_height_m);
  if (!o.refine_placements) {
    for (auto& p : w.c.placements) p.fixed = true;
  }
  std::vector<MeasuredView> measured(m.views.size());
  // Every image first, so that a view of the wrong size is named as such before any detection.
  FirstError read_errors;
#pragma omp parallel for schedule(dynamic, 1)
  for (std::size_t k = 0; k < m.views.size(); ++k)
    read_errors.run(k, [&] { measured[k].image = read_image(m.views[k].image); });
  read_errors.rethrow();
  for (std::size_t k = 0; k < m.views.size(); ++k) {
    camera_index(w, m.views[k].camera, measured[k].image.width(), measured[k].image.height(),
                 view_label(m.views[k].camera, m.views[k].height_m), m.path.string());
  }
  Progress progress("calib", m.views.size(), "views");
  FirstError errors;
#pragma omp parallel for schedule(dynamic, 1)
  for (std::size_t k = 0; k < m.views.size(); ++k) {
    errors.run(k, [&] {
      measure_view(measured[k], m.views[k], m.plate, o.centre, m.path.string());
      progress.advance();
    });
  }
  errors.rethrow();
  progress.finish();
  for (std::size_t k = 0; k < m.views.size(); ++k) {
    const ManifestView& v = m.views[k];
    MeasuredView& mv = measured[k];
    const std::size_t cam = camera_index(w, v.camera, mv.image.width(), mv.image.height(),
                                         view_label(v.camera, v.height_m), m.path.string());
    if (v.height_m == m.reference_height_m || w.backgrounds[cam].empty())
      w.backgrounds[cam] = std::move(mv.image);
    CalibratedView view;
    view.camera = v.camera;
    view.height_m = v.height_m;
    const std::filesystem::path folder =
        m.path.parent_path().empty() ? std::filesystem::path(".") : m.path.parent_path();
    view.image = std::filesystem::relative(v.image, folder).generic_string();
    view.found = mv.detection.accepted();
    view.extra = mv.indexing.unindexed;
    view.missing = mv.indexing.holes;
    w.c.views.push_back(view);
    const std::size_t placement = placement_of(w, v.height_m);
    for (const IndexedDot& d : mv.indexing.dots) {
      CalibratedDot dot;
      dot.view = k;
      dot.row = d.row;
      dot.column = d.column;
      dot.pixel = mv.detection.blobs[d.blob].centre_px;
      dot.nominal = m.plate.dot_position(d.row, d.column, v.height_m);
      dot.world = dot.nominal;
      w.dot_of.push_back({cam, w.c.cameras[cam].dots.size()});
      w.c.cameras[cam].dots.push_back(dot);
      w.obs.push_back({cam, placement, dot.nominal, dot.pixel, true});
    }
  }
  // Each placement turns about its origin dot.
  for (std::size_t p = 0; p < w.c.placements.size(); ++p)
    w.c.placements[p].pivot =
        m.plate.dot_position(m.plate.origin[0], m.plate.origin[1], w.c.placement_heights_m[p]);
  return w;
}

Work from_points(const CalibRunOptions& o) {
  const CsvTable t = read_csv(o.points_csv, {"camera", "u", "v", "x", "y", "z"});
  Work w;
  w.parameters = "points = \"" + o.points_csv + "\"";
  std::vector<double> heights;
  for (std::size_t r = 0; r < t.rows.size(); ++r) heights.push_back(t.number(r, 4));
  // Points of a table are where the table says: no placement is refined.
  add_placements(w, heights, NAN);
  for (auto& p : w.c.placements) p.fixed = true;
  std::map<std::pair<std::string, double>, std::size_t> view_of;
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    const std::string& name = t.rows[r][0];
    const std::string at = o.points_csv + ":" + std::to_string(t.lines[r]);
    if (!is_camera_name(name))
      throw UserError("column 'camera': '" + name + "' is not a camera name (" +
                          std::string(kCameraNameRule) + ")",
                      at);
    const std::size_t cam = camera_index(w, name, o.image_size[0], o.image_size[1], name, at);
    const Eigen::Vector3d world(t.number(r, 3), t.number(r, 4), t.number(r, 5));
    const auto [it, added] = view_of.try_emplace({name, world.y()}, w.c.views.size());
    if (added) {
      CalibratedView view;
      view.camera = name;
      view.height_m = world.y();
      w.c.views.push_back(view);
    }
    ++w.c.views[it->second].found;
    CalibratedDot dot;
    dot.view = it->second;
    dot.pixel = {t.number(r, 1), t.number(r, 2)};
    // No camera has pixels a million away from its image.
    if (dot.pixel.cwiseAbs().maxCoeff() > 1e6)
      throw UserError("u, v = " + format_number(dot.pixel.x()) + ", " +
                          format_number(dot.pixel.y()) + " px is no pixel of a camera",
                      at);
    dot.nominal = dot.world = world;
    w.dot_of.push_back({cam, w.c.cameras[cam].dots.size()});
    w.c.cameras[cam].dots.push_back(dot);
    w.obs.push_back({cam, placement_of(w, world.y()), world, dot.pixel, true});
  }
  return w;
}

// A view whose dots the fit rejects is not what the manifest says it is: another camera's
// image, or one taken at another height.
void check_views_agree(const Work& w, const std::string& input) {
  std::vector<std::size_t> used(w.c.views.size(), 0);
  for (const CalibratedCamera& cam : w.c.cameras) {
    for (const CalibratedDot& d : cam.dots) used[d.view] += d.used;
  }
  for (std::size_t k = 0; k < w.c.views.size(); ++k) {
    const CalibratedView& v = w.c.views[k];
    if (!w.from_images || used[k] >= std::max<std::size_t>(kMinDotsPerView, v.found / 2)) continue;
    throw UserError(view_label(v.camera, v.height_m) + " (" + v.image + "): only " +
                        std::to_string(used[k]) + " of its " + std::to_string(v.found) +
                        " dots agree with the camera's other views: is it this camera's "
                        "image, at this height?",
                    input);
  }
}

// The pinhole bundle adjustment: DLT starts, each camera alone with the plates as given, then
// (with refinement) all cameras and the plate placements together.
void fit_pinholes(Work& w, const CalibRunOptions& o, const std::string& input) {
  std::vector<PinholeCamera> start;
  for (std::size_t cam = 0; cam < w.c.cameras.size(); ++cam) {
    std::vector<Eigen::Vector3d> world;
    std::vector<Eigen::Vector2d> pixels;
    std::set<double> heights;
    for (const Observation& ob : w.obs) {
      if (ob.camera != cam) continue;
      world.push_back(ob.nominal);
      pixels.push_back(ob.pixel);
      heights.insert(ob.nominal.y());
    }
    const CalibratedCamera& c = w.c.cameras[cam];
    if (heights.size() < 2) {
      const std::string need = o.model == CameraModelKind::pinhole
                                   ? "the pinhole fit needs two or more"
                                   : "refining the plates needs two or more (or --fixed-plates)";
      throw UserError("camera '" + c.name + "': dots at " + std::to_string(heights.size()) +
                          " height only; " + need,
                      input);
    }
    auto dlt = dlt_camera(world, pixels, c.model.width_px(), c.model.height_px());
    if (!dlt) throw UserError("camera '" + c.name + "': the dots do not determine a camera", input);
    start.push_back(std::move(*dlt));
  }
  BundleOptions bo;
  bo.refine_placements = false;
  BundleResult r = bundle_adjust(w.obs, start, w.c.placements, bo);
  if (o.refine_placements && std::any_of(w.c.placements.begin(), w.c.placements.end(),
                                         [](const PlacementPose& p) { return !p.fixed; })) {
    bo.refine_placements = true;
    r = bundle_adjust(w.obs, r.cameras, r.placements, bo);
  }
  w.c.placements = r.placements;
  for (std::size_t cam = 0; cam < w.c.cameras.size(); ++cam)
    w.c.cameras[cam].pinhole = r.cameras[cam];
}

void fit(Work& w, const CalibRunOptions& o, const std::string& input) {
  const bool pinhole = o.model == CameraModelKind::pinhole;
  const bool refine = std::any_of(w.c.placements.begin(), w.c.placements.end(),
                                  [](const PlacementPose& p) { return !p.fixed; });
  if (pinhole || refine) fit_pinholes(w, o, input);
  for (std::size_t k = 0; k < w.obs.size(); ++k) {
    const auto [cam, dot] = w.dot_of[k];
    CalibratedDot& d = w.c.cameras[cam].dots[dot];
    d.world = w.c.placements[w.obs[k].placement].apply(d.nominal);
    d.used = w.obs[k].used;
  }
  check_views_agree(w, input);
  for (CalibratedCamera& cam : w.c.cameras) {
    if (pinhole) {
      cam.model = CameraModel(*cam.pinhole);
      continue;
    }
    std::vector<Eigen::Vector3d> world;
    std::vector<Eigen::Vector2d> pixels;
    std::vector<std::size_t> index;
    for (std::size_t k = 0; k < cam.dots.size(); ++k) {
      if (!cam.dots[k].used) continue;
      world.push_back(cam.dots[k].world);
      pixels.push_back(cam.dots[k].pixel);
      index.push_back(k);
    }
    // The plates a camera saw, by nominal height: refined (tilted) plates give every dot a
    // height of its own, but they are still only so many planes.
    std::set<double> planes;
    for (std::size_t k : index) planes.insert(cam.dots[k].nominal.y());
    if (w.from_images && planes.size() < static_cast<std::size_t>(o.height_order + 1)) {
      throw UserError("camera '" + cam.name + "': views at " + std::to_string(planes.size()) +
                          " heights; a polynomial of height order " +
                          std::to_string(o.height_order) + " needs " +
                          std::to_string(o.height_order + 1),
                      input);
    }
    PolynomialFitOptions po;
    po.height_order = o.height_order;
    const PolynomialFit f =
        fit_polynomial(world, pixels, cam.model.width_px(), cam.model.height_px(), po);
    if (!f.camera) throw UserError("camera '" + cam.name + "': " + f.problem, input);
    for (std::size_t k = 0; k < index.size(); ++k) cam.dots[index[k]].used = f.used[k];
    cam.model = CameraModel(*f.camera);
  }
  for (CalibratedCamera& cam : w.c.cameras) {
    for (CalibratedDot& d : cam.dots) {
      const auto p = cam.model.project(d.world);
      d.residual_px = p ? Eigen::Vector2d(*p - d.pixel) : Eigen::Vector2d::Constant(NAN);
      CalibratedView& v = w.c.views[d.view];
      if (!d.used || !p) continue;
      ++v.used;
      v.rms_px += d.residual_px.squaredNorm();
      v.max_px = std::max(v.max_px, d.residual_px.norm());
    }
  }
  for (CalibratedView& v : w.c.views) {
    v.rms_px = v.used ? std::sqrt(v.rms_px / static_cast<double>(v.used)) : 0.0;
    v.rejected = v.found - std::min(v.found, v.used);
  }
  check_views_agree(w, input);
  for (const PlacementPose& p : w.c.placements) {
    if (!p.fixed && std::isnan(p.height_sigma_m())) {
      throw UserError(
          "these views leave the plate placements undetermined (a plate's height "
          "cannot be told from a camera's focal length): use --fixed-plates",
          input);
    }
  }
}

}  // namespace

CalibSummary run_calib(const CalibRunOptions& o) {
  if (auto error = o.validate()) throw FieldUserError(*error);
  const auto start = std::chrono::steady_clock::now();
  const std::string input = o.manifest.empty() ? o.points_csv : o.manifest;
  // Outputs are checked before any work: the file and the figures of the cameras, once known.
  if (auto error = check_output_files({{o.manifest, "manifest"}, {o.points_csv, "points_csv"}},
                                      {{o.out, "out"}}))
    throw FieldUserError(*error);
  std::vector<NamedPath> inputs{{o.manifest, "manifest"}, {o.points_csv, "points_csv"}};
  std::optional<Manifest> manifest;
  if (!o.manifest.empty()) {
    manifest = read_manifest(o.manifest);
    for (const auto& v : manifest->views) inputs.push_back({v.image, "manifest"});
    if (auto error = check_output_files(inputs, {{o.out, "out"}})) throw FieldUserError(*error);
  }
  Work w = manifest ? from_manifest(o, *manifest) : from_points(o);
  CalibSummary summary;
  std::vector<NamedPath> outputs{{o.out, "out"}};
  if (o.figures) {
    for (const auto& cam : w.c.cameras) {
      summary.figures.push_back(figure_path(o.out, cam.name));
      outputs.push_back({summary.figures.back(), "out"});
    }
  }
  if (auto error = check_output_files(inputs, outputs)) throw FieldUserError(*error);
  fit(w, o, input);
  w.c.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  OutputSet set;
  H5Writer h5(o.out);
  h5.write_provenance(w.parameters);
  write_calibration(h5, w.c);
  set.add([&] { h5.finish(); }, [&] { h5.publish(); });
  std::vector<std::unique_ptr<AtomicTextFile>> pngs;
  for (std::size_t k = 0; k < summary.figures.size(); ++k) {
    const auto bytes = residual_figure_png(w.c.cameras[k], w.c.views, w.backgrounds[k]);
    pngs.push_back(std::make_unique<AtomicTextFile>(summary.figures[k], std::ios::binary));
    pngs.back()->stream().write(reinterpret_cast<const char*>(bytes.data()),
                                static_cast<std::streamsize>(bytes.size()));
    AtomicTextFile* f = pngs.back().get();
    set.add([f] { f->finish(); }, [f] { f->publish(); });
  }
  set.commit();
  summary.calibration = std::move(w.c);
  return summary;
}

std::string calibration_table(const Calibration& c) {
  std::ostringstream out;
  char line[256];
  std::snprintf(line, sizeof line, "%-12s %-10s %9s %6s %5s %8s %6s %7s %8s %8s\n", "camera",
                "model", "height_mm", "found", "used", "rejected", "extra", "missing", "rms_px",
                "max_px");
  out << line;
  for (const CalibratedView& v : c.views) {
    std::string model = "?";
    for (const auto& cam : c.cameras) {
      if (cam.name == v.camera) model = std::string(enum_to_string(cam.model.kind()));
    }
    std::snprintf(line, sizeof line, "%-12s %-10s %9.2f %6zu %5zu %8zu %6zu %7zu %8.3f %8.3f\n",
                  v.camera.c_str(), model.c_str(), v.height_m * 1e3, v.found, v.used, v.rejected,
                  v.extra, v.missing, v.rms_px, v.max_px);
    out << line;
  }
  const bool refined = std::any_of(c.placements.begin(), c.placements.end(),
                                   [](const PlacementPose& p) { return p.height_sigma_m() > 0.0; });
  if (!refined) return out.str();
  out << "\nplate placements (origin dot; the reference is fixed):\n";
  std::snprintf(line, sizeof line, "%9s %11s %9s %9s %9s %9s\n", "height_mm", "refined_mm",
                "sigma_mm", "dx_mm", "dz_mm", "tilt_mrad");
  out << line;
  for (std::size_t p = 0; p < c.placements.size(); ++p) {
    const PlacementPose& pose = c.placements[p];
    const Eigen::Vector3d at = pose.apply(pose.pivot);
    const double tilt = std::hypot(pose.rotation.x(), pose.rotation.z());
    std::snprintf(line, sizeof line, "%9.2f %11.3f %9.3f %9.3f %9.3f %9.3f\n",
                  c.placement_heights_m[p] * 1e3, at.y() * 1e3, pose.height_sigma_m() * 1e3,
                  (at.x() - pose.pivot.x()) * 1e3, (at.z() - pose.pivot.z()) * 1e3, tilt * 1e3);
    out << line;
  }
  return out.str();
}

std::size_t run_calib_project(const CalibProjectOptions& o) {
  if (o.calibration.empty()) throw FieldUserError({"calibration", "no calibration file given"});
  if (o.camera.empty()) throw FieldUserError({"camera", "no camera named"});
  if (auto error = check_output_files(
          {{o.calibration, "calibration"}, {o.points_csv, "points_csv"}}, {{o.out_csv, "out_csv"}}))
    throw FieldUserError(*error);
  const auto cameras = read_calibration_models(o.calibration);
  const NamedCameraModel* camera = nullptr;
  std::string names;
  for (const auto& c : cameras) {
    if (c.name == o.camera) camera = &c;
    names += (names.empty() ? "" : ", ") + c.name;
  }
  if (!camera)
    throw FieldUserError(
        {"camera", "'" + o.camera + "' is not in the calibration (" + names + ")"});
  const CsvTable t = read_csv(o.points_csv, {"x", "y", "z"});
  AtomicTextFile out(o.out_csv);
  out.stream() << "u,v\n";
  char line[96];
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    const auto p = camera->model.project({t.number(r, 0), t.number(r, 1), t.number(r, 2)});
    if (p) {
      std::snprintf(line, sizeof line, "%.6f,%.6f\n", p->x(), p->y());
      out.stream() << line;
    } else {
      out.stream() << "nan,nan\n";
    }
  }
  out.commit();
  return t.rows.size();
}

}  // namespace chutelab::calib
