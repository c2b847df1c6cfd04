// chutelab calib: camera calibration from plate images or a table of dots, and `calib project`
// to check one (issue #11; docs/calibration.md).
#include <array>
#include <cstdio>
#include <iostream>
#include <memory>

#include "chutelab/calib/run.hpp"
#include "chutelab/core/field_error.hpp"
#include "chutelab/core/run_context.hpp"
#include "commands.hpp"
#include "extents.hpp"

namespace chutelab::app {
namespace {

// Which flag sets which option field (the library names only fields).
constexpr FieldInput kCalibFlags[] = {
    {"input", "MANIFEST or --points"},
    {"manifest", "manifest"},
    {"points_csv", "--points"},
    {"out", "--out"},
    {"height_order", "--height-order"},
    {"image_size", "--image-size"},
    {"centre", "--centre"},
};
constexpr FieldInput kProjectFlags[] = {
    {"calibration", "calibration"},
    {"camera", "--camera"},
    {"points_csv", "--points"},
    {"out_csv", "--csv"},
};

struct CalibFlags {
  calib::CalibRunOptions o;
  calib::CalibProjectOptions project;
  std::string model = "polynomial", centre = "centroid";
  std::string image_size;
  bool fixed_plates = false, no_figures = false;
};

}  // namespace

Action add_calib_command(CLI::App& sub) {
  auto f = std::make_shared<CalibFlags>();
  sub.add_option("manifest", f->o.manifest, "Calibration manifest (TOML, docs/calibration.md)");
  sub.add_option("--points", f->o.points_csv,
                 "Instead of a manifest: a CSV camera,u,v,x,y,z of dots with known world "
                 "coordinates (px, m)");
  sub.add_option("--out", f->o.out,
                 "Calibration file (HDF5); CALIB_CAMERA_residuals.png beside it");
  sub.add_option("--model", f->model, "polynomial (3rd order, the thesis' §4.3) or pinhole")
      ->capture_default_str();
  sub.add_option("--height-order", f->o.height_order,
                 "Polynomial order in the height above the base: 2 (Soloff, 19 terms) or 3")
      ->capture_default_str();
  sub.add_flag("--fixed-plates", f->fixed_plates,
               "Take the manifest's plate heights and positions as exact (no refinement)");
  sub.add_option("--centre", f->centre, "Dot centres: centroid (contrast-weighted) or ellipse")
      ->capture_default_str();
  sub.add_option("--image-size", f->image_size,
                 "With --points: the image size, WIDTHxHEIGHT px (default: unknown)");
  sub.add_flag("--no-figures", f->no_figures, "Do not write the residual figures");

  CLI::App* project =
      sub.add_subcommand("project", "Map world points to pixels through a fitted camera");
  project->add_option("calibration", f->project.calibration, "Calibration file (HDF5)")->required();
  project->add_option("--camera", f->project.camera, "Camera name in the file")->required();
  project->add_option("--points", f->project.points_csv, "CSV x,y,z (m, chute frame)")->required();
  project->add_option("--csv", f->project.out_csv, "Output CSV u,v (px), rows in the same order")
      ->required();

  return [f, project] {
    if (project->parsed()) {
      std::size_t n = 0;
      with_field_inputs(kProjectFlags, [&] { n = calib::run_calib_project(f->project); });
      if (!run_context().quiet)
        std::fprintf(stderr, "calib project: %zu points to %s\n", n, f->project.out_csv.c_str());
      return;
    }
    calib::CalibRunOptions o = f->o;
    o.model = parse_enum<CameraModelKind>(f->model, "--model");
    o.centre = parse_enum<calib::CentreMethod>(f->centre, "--centre");
    o.refine_placements = !f->fixed_plates;
    o.figures = !f->no_figures;
    if (!f->image_size.empty())
      o.image_size =
          parse_extents<2>(f->image_size, "--image-size", "WIDTHxHEIGHT in px", "1024x128");
    calib::CalibSummary s;
    with_field_inputs(kCalibFlags, [&] { s = calib::run_calib(o); });
    std::cout << calib::calibration_table(s.calibration) << std::flush;
    if (!run_context().quiet) {
      std::fprintf(stderr, "calib: %zu cameras, %zu views in %.2f s: %s%s\n",
                   s.calibration.cameras.size(), s.calibration.views.size(), s.calibration.seconds,
                   o.out.c_str(), s.figures.empty() ? "" : " and its residual figures");
    }
  };
}

}  // namespace chutelab::app
