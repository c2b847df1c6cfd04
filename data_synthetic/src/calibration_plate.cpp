#include "chutelab/data_synthetic/calibration_plate.hpp"

#include <cmath>

namespace chutelab::synth {

PlateLayout default_plate_layout(int rows, int columns) {
  PlateLayout p;
  p.rows = rows;
  p.columns = columns;
  p.marker_diameter_m = 0.006;
  p.origin = {rows / 2, columns / 2 - 1};
  p.markers = {p.origin, {p.origin[0], p.origin[1] + 2}, {p.origin[0] - 1, p.origin[1]}};
  p.origin_z_m = 0.45;
  return p;
}

std::vector<PlateDot> plate_dots(const CalibrationPlate& plate, double height_m,
                                 const Eigen::Vector3d& offset) {
  const PlateLayout& p = plate.layout;
  std::vector<PlateDot> dots;
  for (int r = 0; r < p.rows; ++r) {
    for (int c = 0; c < p.columns; ++c) {
      PlateDot d;
      d.row = r;
      d.column = c;
      d.marker = p.is_marker(r, c);
      d.diameter_m = d.marker ? p.marker_diameter_m : p.dot_diameter_m;
      d.centre = p.dot_position(r, c, height_m) + offset;
      dots.push_back(d);
    }
  }
  return dots;
}

Image render_plate(const RayTable& rays, const CalibrationPlate& plate, double height_m,
                   const Eigen::Vector3d& offset, const RenderOptions& o) {
  const PlateLayout& p = plate.layout;
  const PinholeCamera& cam = rays.camera();
  const int w = cam.intrinsics().width_px, h = cam.intrinsics().height_px,
            ss = rays.supersampling();
  const Eigen::Vector3d eye = cam.pose().centre();
  const double plane_y = height_m + offset.y();
  // Plate coordinates of the origin dot; the plate spans the dot grid plus a margin.
  const double x0 = offset.x(), z0 = p.origin_z_m + offset.z();
  const double half_w = 0.5 * plate.width_m;
  const double z_first = z0 - p.origin[1] * p.pitch_m,
               z_last = z_first + (p.columns - 1) * p.pitch_m;
  const double margin_z = 0.5 * (plate.length_m - (z_last - z_first));
  std::vector<float> value(static_cast<std::size_t>(w) * h);
#pragma omp parallel for schedule(static)
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      double acc = 0.0;
      for (int sy = 0; sy < ss; ++sy) {
        for (int sx = 0; sx < ss; ++sx) {
          const Eigen::Vector3d d = rays.direction(x, y, sx, sy).cast<double>();
          if (std::abs(d.y()) < 1e-12 || (plane_y - eye.y()) / d.y() <= 0.0) {
            acc += plate.background_rgb;
            continue;
          }
          const Eigen::Vector3d q = eye + (plane_y - eye.y()) / d.y() * d;  // on the plate's plane
          const double u = q.x() - x0, v = q.z() - z0;
          if (std::abs(u) > half_w || q.z() < z_first - margin_z || q.z() > z_last + margin_z) {
            acc += plate.background_rgb;
            continue;
          }
          // The nearest grid point is the only dot (or marker) this point can lie in; rows
          // count towards −x (row 0 nearest the left wall).
          const int dr = static_cast<int>(std::lround(-u / p.pitch_m));
          const int dc = static_cast<int>(std::lround(v / p.pitch_m));
          const int r = dr + p.origin[0], c = dc + p.origin[1];
          double shade = plate.plate_rgb;
          if (r >= 0 && r < p.rows && c >= 0 && c < p.columns) {
            const double radius =
                0.5 * (p.is_marker(r, c) ? p.marker_diameter_m : p.dot_diameter_m);
            const double du = u + dr * p.pitch_m, dv = v - dc * p.pitch_m;
            if (du * du + dv * dv <= radius * radius) shade = plate.dot_rgb;
          }
          acc += shade;
        }
      }
      value[static_cast<std::size_t>(y) * w + x] = static_cast<float>(acc / (ss * ss));
    }
  }
  std::vector<float> rgb(value.size() * 3);
  for (std::size_t k = 0; k < value.size(); ++k)
    rgb[3 * k] = rgb[3 * k + 1] = rgb[3 * k + 2] = value[k];
  return expose(rays, rgb, o);
}

}  // namespace chutelab::synth
