#include "chutelab/core/camera_io.hpp"

#include <Eigen/LU>
#include <cmath>

#include "chutelab/core/error.hpp"

namespace chutelab {

void write_pinhole_camera(H5Writer& out, const std::string& group, const PinholeCamera& camera) {
  const CameraIntrinsics& in = camera.intrinsics();
  out.write<double>(group + "/intrinsics",
                    std::vector<double>{in.focal_length_m, in.pixel_pitch_m, in.cx_px, in.cy_px,
                                        in.k1, in.k2, in.k3, in.p1, in.p2},
                    {9},
                    {"", "focal length (m), pixel pitch (m), cx, cy (px), k1, k2, k3, p1, p2"});
  std::vector<double> rot(9), tr(3);
  for (int i = 0; i < 3; ++i) {
    tr[i] = camera.pose().cam_from_world_translation[i];
    for (int j = 0; j < 3; ++j) rot[3 * i + j] = camera.pose().cam_from_world_rotation(i, j);
  }
  out.write<double>(group + "/cam_from_world_rotation", rot, {3, 3},
                    {"1", "x_cam = R x_world + t"});
  out.write<double>(group + "/cam_from_world_translation", tr, {3}, {"m", "x_cam = R x_world + t"});
  out.set_attribute(group, "width_px", static_cast<std::int64_t>(in.width_px));
  out.set_attribute(group, "height_px", static_cast<std::int64_t>(in.height_px));
}

namespace {

int image_extent(const H5Reader& in, const std::string& group, const char* key) {
  const std::int64_t v = in.attribute_int(group, key);
  if (v < 0 || v > 1000000)
    throw UserError(
        group + " attribute " + key + " = " + std::to_string(v) + " is not an image size",
        in.path().string());
  return static_cast<int>(v);
}

void require_finite(const H5Reader& in, const std::string& name, const std::vector<double>& v) {
  for (double x : v) {
    if (!std::isfinite(x))
      throw UserError("dataset '" + name + "' holds a non-finite value", in.path().string());
  }
}

}  // namespace

PinholeCamera read_pinhole_camera(const H5Reader& in, const std::string& group) {
  const auto k = in.read<double>(group + "/intrinsics", {9});
  const auto rot = in.read<double>(group + "/cam_from_world_rotation", {3, 3});
  const auto tr = in.read<double>(group + "/cam_from_world_translation", {3});
  require_finite(in, group + "/intrinsics", k);
  require_finite(in, group + "/cam_from_world_rotation", rot);
  require_finite(in, group + "/cam_from_world_translation", tr);
  CameraIntrinsics c;
  c.focal_length_m = k[0];
  c.pixel_pitch_m = k[1];
  c.cx_px = k[2];
  c.cy_px = k[3];
  c.k1 = k[4], c.k2 = k[5], c.k3 = k[6], c.p1 = k[7], c.p2 = k[8];
  if (!(c.focal_length_m > 0.0 && c.pixel_pitch_m > 0.0))
    throw UserError(group + "/intrinsics: focal length and pixel pitch must be positive",
                    in.path().string());
  c.width_px = image_extent(in, group, "width_px");
  c.height_px = image_extent(in, group, "height_px");
  Pose pose;
  for (int i = 0; i < 3; ++i) {
    pose.cam_from_world_translation[i] = tr[static_cast<std::size_t>(i)];
    for (int j = 0; j < 3; ++j)
      pose.cam_from_world_rotation(i, j) = rot[static_cast<std::size_t>(3 * i + j)];
  }
  const double orthogonality =
      (pose.cam_from_world_rotation * pose.cam_from_world_rotation.transpose() -
       Eigen::Matrix3d::Identity())
          .norm();
  if (orthogonality > 1e-6 || pose.cam_from_world_rotation.determinant() < 0.0)
    throw UserError(group + "/cam_from_world_rotation is not a rotation", in.path().string());
  return PinholeCamera(c, pose);
}

void write_polynomial_camera(H5Writer& out, const std::string& group,
                             const PolynomialCamera& camera) {
  const PolynomialCameraModel& m = camera.model();
  const std::size_t t = camera.terms().size();
  std::vector<double> coefficients(2 * t);
  std::vector<std::int32_t> exponents(3 * t);
  for (std::size_t k = 0; k < t; ++k) {
    coefficients[k] = m.coefficients(0, static_cast<Eigen::Index>(k));
    coefficients[t + k] = m.coefficients(1, static_cast<Eigen::Index>(k));
    exponents[3 * k] = camera.terms()[k].x;
    exponents[3 * k + 1] = camera.terms()[k].y;
    exponents[3 * k + 2] = camera.terms()[k].z;
  }
  out.write<double>(group + "/coefficients", coefficients, {2, t},
                    {"px", "u (row 0) and v (row 1): one coefficient per term"});
  out.write<std::int32_t>(group + "/exponents", exponents, {t, 3},
                          {"", "powers of normalised x, y, z in each term"});
  out.write<double>(group + "/centre",
                    std::vector<double>{m.centre.x(), m.centre.y(), m.centre.z()}, {3},
                    {"m", "normalisation: (world - centre) / scale"});
  out.write<double>(group + "/scale", std::vector<double>{m.scale.x(), m.scale.y(), m.scale.z()},
                    {3}, {"m", "normalisation: (world - centre) / scale"});
  out.set_attribute(group, "height_order", static_cast<std::int64_t>(m.height_order));
  out.set_attribute(group, "width_px", static_cast<std::int64_t>(m.width_px));
  out.set_attribute(group, "height_px", static_cast<std::int64_t>(m.height_px));
}

PolynomialCamera read_polynomial_camera(const H5Reader& in, const std::string& group) {
  PolynomialCameraModel m;
  const std::int64_t order = in.attribute_int(group, "height_order");
  if (order != 2 && order != 3)
    throw UserError(group + " attribute height_order = " + std::to_string(order) + " is not 2 or 3",
                    in.path().string());
  m.height_order = static_cast<int>(order);
  const auto terms = soloff_terms(m.height_order);
  const auto t = static_cast<std::int64_t>(terms.size());
  const auto coefficients = in.read<double>(group + "/coefficients", {2, t});
  const auto exponents = in.read<std::int32_t>(group + "/exponents", {t, 3});
  const auto centre = in.read<double>(group + "/centre", {3});
  const auto scale = in.read<double>(group + "/scale", {3});
  require_finite(in, group + "/coefficients", coefficients);
  require_finite(in, group + "/centre", centre);
  require_finite(in, group + "/scale", scale);
  for (std::size_t k = 0; k < terms.size(); ++k) {
    if (exponents[3 * k] != terms[k].x || exponents[3 * k + 1] != terms[k].y ||
        exponents[3 * k + 2] != terms[k].z)
      throw UserError(
          group + "/exponents are not the terms of height order " + std::to_string(order),
          in.path().string());
  }
  for (int a = 0; a < 3; ++a) {
    m.centre[a] = centre[static_cast<std::size_t>(a)];
    m.scale[a] = scale[static_cast<std::size_t>(a)];
    if (!(m.scale[a] > 0.0)) throw UserError(group + "/scale must be positive", in.path().string());
  }
  m.coefficients.resize(2, t);
  for (std::int64_t k = 0; k < t; ++k) {
    m.coefficients(0, k) = coefficients[static_cast<std::size_t>(k)];
    m.coefficients(1, k) = coefficients[static_cast<std::size_t>(t + k)];
  }
  m.width_px = image_extent(in, group, "width_px");
  m.height_px = image_extent(in, group, "height_px");
  return PolynomialCamera(std::move(m));
}

}  // namespace chutelab
