#include "chutelab/calib/calibration_file.hpp"

#include <cstdio>

#include "chutelab/core/camera_io.hpp"
#include "chutelab/core/error.hpp"

namespace chutelab::calib {

namespace {

constexpr const char* kFormat = "chutelab-calibration 1";

void write_dots(H5Writer& out, const std::string& g, const std::vector<CalibratedDot>& dots) {
  const std::size_t n = dots.size();
  std::vector<double> pixel(2 * n), residual(2 * n), nominal(3 * n), world(3 * n);
  std::vector<std::int32_t> view(n), row(n), column(n);
  std::vector<std::uint8_t> used(n);
  for (std::size_t k = 0; k < n; ++k) {
    const CalibratedDot& d = dots[k];
    for (int a = 0; a < 2; ++a)
      pixel[2 * k + a] = d.pixel[a], residual[2 * k + a] = d.residual_px[a];
    for (int a = 0; a < 3; ++a) nominal[3 * k + a] = d.nominal[a], world[3 * k + a] = d.world[a];
    view[k] = static_cast<std::int32_t>(d.view);
    row[k] = d.row;
    column[k] = d.column;
    used[k] = d.used ? 1 : 0;
  }
  out.write<double>(g + "/pixel", pixel, {n, 2}, {"px", "measured dot centre"});
  out.write<double>(g + "/nominal", nominal, {n, 3},
                    {"m", "dot centre where the manifest puts it"});
  out.write<double>(g + "/world", world, {n, 3}, {"m", "dot centre with its placement refined"});
  out.write<double>(g + "/residual", residual, {n, 2}, {"px", "model image minus measured centre"});
  out.write<std::int32_t>(g + "/view", view, {n}, {"", "index of the view (views/NNNNNN)"});
  out.write<std::int32_t>(g + "/row", row, {n}, {"", "plate row (-1: a point of a table)"});
  out.write<std::int32_t>(g + "/column", column, {n},
                          {"", "plate column (-1: a point of a table)"});
  out.write<std::uint8_t>(g + "/used", used, {n}, {"", "1: in the final fit; 0: an outlier"});
}

}  // namespace

void write_calibration(H5Writer& out, const Calibration& c) {
  out.set_attribute("/", "format", std::string(kFormat));
  for (const CalibratedCamera& cam : c.cameras) {
    const std::string g = "cameras/" + cam.name;
    out.create_group(g);
    out.set_attribute(g, "model", std::string(enum_to_string(cam.model.kind())));
    out.set_attribute(g, "width_px", static_cast<std::int64_t>(cam.model.width_px()));
    out.set_attribute(g, "height_px", static_cast<std::int64_t>(cam.model.height_px()));
    if (cam.pinhole) write_pinhole_camera(out, g + "/pinhole", *cam.pinhole);
    if (const PolynomialCamera* p = cam.model.polynomial())
      write_polynomial_camera(out, g + "/polynomial", *p);
    write_dots(out, g + "/dots", cam.dots);
  }
  for (std::size_t v = 0; v < c.views.size(); ++v) {
    const CalibratedView& view = c.views[v];
    const std::string g = "views/" + six_digits(v);
    out.create_group(g);
    out.set_attribute(g, "camera", view.camera);
    out.set_attribute(g, "height_m", view.height_m);
    out.set_attribute(g, "image", view.image);
    out.set_attribute(g, "found", static_cast<std::int64_t>(view.found));
    out.set_attribute(g, "used", static_cast<std::int64_t>(view.used));
    out.set_attribute(g, "rejected", static_cast<std::int64_t>(view.rejected));
    out.set_attribute(g, "extra", static_cast<std::int64_t>(view.extra));
    out.set_attribute(g, "missing", static_cast<std::int64_t>(view.missing));
    out.set_attribute(g, "rms_px", view.rms_px);
    out.set_attribute(g, "max_px", view.max_px);
  }
  const std::size_t h = c.placements.size();
  std::vector<double> pivot(3 * h), rotation(3 * h), translation(3 * h);
  std::vector<std::uint8_t> fixed(h);
  std::vector<double> height(h), height_sigma(h);
  for (std::size_t p = 0; p < h; ++p) {
    height[p] = c.placements[p].apply(c.placements[p].pivot).y();
    height_sigma[p] = c.placements[p].height_sigma_m();
    for (int a = 0; a < 3; ++a) {
      pivot[3 * p + a] = c.placements[p].pivot[a];
      rotation[3 * p + a] = c.placements[p].rotation[a];
      translation[3 * p + a] = c.placements[p].translation[a];
    }
    fixed[p] = c.placements[p].fixed ? 1 : 0;
  }
  out.write<double>("placements/height", c.placement_heights_m, {h},
                    {"m", "nominal plate height of each placement"});
  out.write<double>("placements/pivot", pivot, {h, 3},
                    {"m", "the placement's origin dot, nominal"});
  out.write<double>("placements/rotation", rotation, {h, 3},
                    {"rad", "angle-axis: world = R (nominal - pivot) + pivot + translation"});
  out.write<double>("placements/translation", translation, {h, 3},
                    {"m", "world = R (nominal - pivot) + pivot + translation"});
  out.write<double>("placements/refined_height", height, {h},
                    {"m", "refined height of each placement's origin dot"});
  out.write<double>("placements/refined_height_sigma", height_sigma, {h},
                    {"m", "standard uncertainty of refined_height (0: fixed)"});
  out.write<std::uint8_t>("placements/fixed", fixed, {h},
                          {"", "1: the reference placement, or placements not refined"});
  out.set_attribute("/", "fit_seconds", c.seconds);
}

std::vector<NamedCameraModel> read_calibration_models(const std::filesystem::path& path) {
  const H5Reader in(path);
  if (!in.has_attribute("/", "format") || in.attribute_string("/", "format") != kFormat)
    throw UserError("not a chutelab calibration (format '" + std::string(kFormat) + "')",
                    path.string());
  std::vector<NamedCameraModel> cameras;
  for (const std::string& name : in.members("cameras")) {
    const std::string g = "cameras/" + name;
    const std::string model = in.attribute_string(g, "model");
    const auto kind = enum_from_string<CameraModelKind>(model);
    if (!kind)
      throw UserError(
          g + " model '" + model + "' is not one of: " + enum_choices<CameraModelKind>(),
          path.string());
    if (*kind == CameraModelKind::pinhole) {
      cameras.push_back({name, CameraModel(read_pinhole_camera(in, g + "/pinhole"))});
    } else {
      cameras.push_back({name, CameraModel(read_polynomial_camera(in, g + "/polynomial"))});
    }
  }
  if (cameras.empty()) throw UserError("no cameras in the calibration", path.string());
  return cameras;
}

}  // namespace chutelab::calib
