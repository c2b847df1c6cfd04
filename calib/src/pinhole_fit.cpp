#include "chutelab/calib/pinhole_fit.hpp"

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <glog/logging.h>

#include <Eigen/Geometry>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>

#include "chutelab/calib/robust.hpp"

namespace chutelab::calib {

namespace {

// Camera parameter block: angle-axis (3), translation (3), f, cx, cy (px), k1, k2, k3, p1, p2.
constexpr int kCameraParameters = 14;
using CameraBlock = std::array<double, kCameraParameters>;

CameraBlock to_block(const PinholeCamera& c) {
  CameraBlock b{};
  const Eigen::Matrix3d r = c.pose().cam_from_world_rotation;  // column-major, as ceres wants
  ceres::RotationMatrixToAngleAxis(r.data(), b.data());
  for (int a = 0; a < 3; ++a) b[3 + a] = c.pose().cam_from_world_translation[a];
  const CameraIntrinsics& in = c.intrinsics();
  b[6] = in.focal_px();
  b[7] = in.cx_px;
  b[8] = in.cy_px;
  b[9] = in.k1, b[10] = in.k2, b[11] = in.k3, b[12] = in.p1, b[13] = in.p2;
  return b;
}

// The pinhole projection of camera.cpp on a parameter block, for automatic differentiation;
// tests compare it with PinholeCamera::project.
template <class T>
void project_block(const T* cam, const T* world, T* uv) {
  T p[3];
  ceres::AngleAxisRotatePoint(cam, world, p);
  for (int a = 0; a < 3; ++a) p[a] += cam[3 + a];
  const T x = p[0] / p[2], y = p[1] / p[2], r2 = x * x + y * y;
  const T& k1 = cam[9];
  const T& k2 = cam[10];
  const T& k3 = cam[11];
  const T& p1 = cam[12];
  const T& p2 = cam[13];
  const T radial = T(1.0) + r2 * (k1 + r2 * (k2 + r2 * k3));
  const T xd = x * radial + T(2.0) * p1 * x * y + p2 * (r2 + T(2.0) * x * x);
  const T yd = y * radial + p1 * (r2 + T(2.0) * y * y) + T(2.0) * p2 * x * y;
  uv[0] = cam[6] * xd + cam[7];
  uv[1] = cam[6] * yd + cam[8];
}

template <class T>
void place(const T* pose, const Eigen::Vector3d& pivot, const Eigen::Vector3d& nominal, T* world) {
  const T local[3] = {T(nominal.x() - pivot.x()), T(nominal.y() - pivot.y()),
                      T(nominal.z() - pivot.z())};
  ceres::AngleAxisRotatePoint(pose, local, world);
  for (int a = 0; a < 3; ++a) world[a] += T(pivot[a]) + pose[3 + a];
}

struct ReprojectionError {
  Eigen::Vector3d nominal, pivot;
  Eigen::Vector2d pixel;

  template <class T>
  bool operator()(const T* cam, const T* pose, T* residual) const {
    T world[3], uv[2];
    place(pose, pivot, nominal, world);
    project_block(cam, world, uv);
    residual[0] = uv[0] - T(pixel.x());
    residual[1] = uv[1] - T(pixel.y());
    return true;
  }
};

std::vector<int> fixed_intrinsics(const BundleOptions& o) {
  std::vector<int> fixed;
  if (!o.radial_k3) fixed.push_back(11);
  return fixed;
}

// The placements' covariances, (JᵀJ)⁻¹ σ² with σ² the residuals' variance per degree of freedom.
void estimate_covariances(ceres::Problem& problem, const ceres::Solver::Summary& summary,
                          std::vector<std::array<double, 6>>& poses,
                          std::vector<PlacementPose>& placements, const BundleOptions& o) {
  if (!o.refine_placements) return;
  std::vector<std::pair<const double*, const double*>> blocks;
  for (std::size_t p = 0; p < poses.size(); ++p) {
    if (!placements[p].fixed && problem.HasParameterBlock(poses[p].data()))
      blocks.push_back({poses[p].data(), poses[p].data()});
  }
  if (blocks.empty()) return;
  // Ceres reports a rank-deficient Jacobian through glog on stderr; the one line a user reads
  // is our error below.
  FLAGS_minloglevel = google::GLOG_FATAL;
  ceres::Covariance::Options co;
  // Sparse QR of the Jacobian: the gauge is fixed by the reference placement, so it has full
  // rank. (Ceres' dense SVD path corrupts the heap with Debian's Eigen 3.4 here.)
  co.algorithm_type = ceres::SPARSE_QR;
  co.num_threads = 1;
  ceres::Covariance covariance(co);
  if (!covariance.Compute(blocks, &problem)) {
    // The views leave the placements undetermined (one camera looking straight down cannot
    // tell a plate's height from its focal length): say so rather than report them exact.
    for (std::size_t p = 0; p < poses.size(); ++p) {
      if (!placements[p].fixed) placements[p].covariance.setConstant(NAN);
    }
    return;
  }
  const double dof =
      std::max(1, summary.num_residuals_reduced - summary.num_effective_parameters_reduced);
  const double variance = 2.0 * summary.final_cost / dof;
  for (std::size_t p = 0; p < poses.size(); ++p) {
    if (placements[p].fixed || !problem.HasParameterBlock(poses[p].data())) continue;
    Eigen::Matrix<double, 6, 6, Eigen::RowMajor> c;
    covariance.GetCovarianceBlock(poses[p].data(), poses[p].data(), c.data());
    placements[p].covariance = variance * c;
  }
}

}  // namespace

Eigen::Vector3d PlacementPose::apply(const Eigen::Vector3d& nominal) const {
  std::array<double, 6> pose{};
  for (int a = 0; a < 3; ++a) pose[a] = rotation[a], pose[3 + a] = translation[a];
  Eigen::Vector3d world;
  place(pose.data(), pivot, nominal, world.data());
  return world;
}

Eigen::Vector2d project_with_parameters(const PinholeCamera& camera, const Eigen::Vector3d& world) {
  const CameraBlock b = to_block(camera);
  Eigen::Vector2d uv;
  project_block(b.data(), world.data(), uv.data());
  return uv;
}

double PlacementPose::height_sigma_m() const {
  return std::sqrt(std::max(0.0, covariance(4, 4)));
}

PinholeCamera pinhole_from_parameters(const double* b, int width_px, int height_px) {
  CameraIntrinsics in;
  in.pixel_pitch_m = 1.0;
  in.focal_length_m = b[6];
  in.cx_px = b[7];
  in.cy_px = b[8];
  in.k1 = b[9], in.k2 = b[10], in.k3 = b[11], in.p1 = b[12], in.p2 = b[13];
  in.width_px = width_px;
  in.height_px = height_px;
  Pose pose;
  ceres::AngleAxisToRotationMatrix(b, pose.cam_from_world_rotation.data());
  pose.cam_from_world_translation = {b[3], b[4], b[5]};
  return PinholeCamera(in, pose);
}

std::optional<PinholeCamera> dlt_camera(const std::vector<Eigen::Vector3d>& world,
                                        const std::vector<Eigen::Vector2d>& pixels, int width_px,
                                        int height_px) {
  const std::size_t n = world.size();
  if (n < 6 || pixels.size() != n) return std::nullopt;
  // Hartley's normalisation: centroid to the origin, mean distance √3 (world) and √2 (image).
  Eigen::Vector3d cw = Eigen::Vector3d::Zero();
  Eigen::Vector2d ci = Eigen::Vector2d::Zero();
  for (std::size_t k = 0; k < n; ++k) cw += world[k], ci += pixels[k];
  cw /= static_cast<double>(n);
  ci /= static_cast<double>(n);
  double sw = 0, si = 0;
  for (std::size_t k = 0; k < n; ++k) sw += (world[k] - cw).norm(), si += (pixels[k] - ci).norm();
  sw = std::sqrt(3.0) * static_cast<double>(n) / sw;
  si = std::sqrt(2.0) * static_cast<double>(n) / si;
  Eigen::MatrixXd a(2 * n, 12);
  a.setZero();
  for (std::size_t k = 0; k < n; ++k) {
    const Eigen::Vector3d x = sw * (world[k] - cw);
    const Eigen::Vector2d u = si * (pixels[k] - ci);
    const Eigen::Vector4d xh(x.x(), x.y(), x.z(), 1.0);
    const auto r0 = static_cast<Eigen::Index>(2 * k), r1 = r0 + 1;
    a.block<1, 4>(r0, 4) = -xh.transpose();
    a.block<1, 4>(r0, 8) = u.y() * xh.transpose();
    a.block<1, 4>(r1, 0) = xh.transpose();
    a.block<1, 4>(r1, 8) = -u.x() * xh.transpose();
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(a, Eigen::ComputeFullV);
  const Eigen::VectorXd p = svd.matrixV().col(11);
  Eigen::Matrix<double, 3, 4> pn;
  pn << p.segment<4>(0).transpose(), p.segment<4>(4).transpose(), p.segment<4>(8).transpose();
  Eigen::Matrix3d t_image = Eigen::Matrix3d::Identity();
  t_image.topLeftCorner<2, 2>() *= si;
  t_image.topRightCorner<2, 1>() = -si * ci;
  Eigen::Matrix4d t_world = Eigen::Matrix4d::Identity();
  t_world.topLeftCorner<3, 3>() *= sw;
  t_world.topRightCorner<3, 1>() = -sw * cw;
  Eigen::Matrix<double, 3, 4> proj = t_image.inverse() * pn * t_world;
  Eigen::Matrix3d m = proj.leftCols<3>();
  if (m.determinant() < 0.0) proj = -proj, m = -m;  // so that the scale λ of P is positive
  if (std::abs(m.determinant()) < 1e-300) return std::nullopt;
  // M = K R by the QR decomposition of M⁻¹ = Rᵀ K⁻¹.
  const Eigen::HouseholderQR<Eigen::Matrix3d> qr(m.inverse());
  Eigen::Matrix3d rot = qr.householderQ().transpose();
  Eigen::Matrix3d k = qr.matrixQR().triangularView<Eigen::Upper>().toDenseMatrix().inverse();
  for (int a = 0; a < 3; ++a) {
    if (k(a, a) < 0.0) k.col(a) *= -1.0, rot.row(a) *= -1.0;
  }
  const double lambda = k(2, 2);
  k /= lambda;
  if (rot.determinant() < 0.0) return std::nullopt;
  CameraIntrinsics in;
  in.pixel_pitch_m = 1.0;
  in.focal_length_m = 0.5 * (k(0, 0) + k(1, 1));
  in.cx_px = k(0, 2);
  in.cy_px = k(1, 2);
  in.width_px = width_px;
  in.height_px = height_px;
  Pose pose;
  pose.cam_from_world_rotation = rot;
  pose.cam_from_world_translation = k.inverse() * proj.col(3) / lambda;
  if (!std::isfinite(in.focal_length_m) || !(in.focal_length_m > 0.0)) return std::nullopt;
  return PinholeCamera(in, pose);
}

BundleResult bundle_adjust(std::vector<Observation>& obs, const std::vector<PinholeCamera>& start,
                           std::vector<PlacementPose> placements, const BundleOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<CameraBlock> cams;
  for (const auto& c : start) cams.push_back(to_block(c));
  std::vector<std::array<double, 6>> poses(placements.size());
  for (std::size_t p = 0; p < placements.size(); ++p) {
    for (int a = 0; a < 3; ++a)
      poses[p][a] = placements[p].rotation[a], poses[p][3 + a] = placements[p].translation[a];
  }
  BundleResult result;
  // Two solves: a robust one (Huber at 1 px, a placement error's size) and, after dropping
  // residuals beyond outlier_sigmas robust σ, one at the noise's own scale.
  double huber_px = 1.0;
  for (int round = 0; round < 2; ++round) {
    ceres::Problem problem;
    std::vector<bool> camera_used(cams.size()), pose_used(poses.size());
    for (const Observation& ob : obs) {
      if (!ob.used) continue;
      auto* cost = new ceres::AutoDiffCostFunction<ReprojectionError, 2, kCameraParameters, 6>(
          new ReprojectionError{ob.nominal, placements[ob.placement].pivot, ob.pixel});
      problem.AddResidualBlock(cost, new ceres::HuberLoss(huber_px), cams[ob.camera].data(),
                               poses[ob.placement].data());
      camera_used[ob.camera] = true;
      pose_used[ob.placement] = true;
    }
    for (std::size_t p = 0; p < poses.size(); ++p) {
      if (pose_used[p] && (placements[p].fixed || !o.refine_placements))
        problem.SetParameterBlockConstant(poses[p].data());
    }
    const auto fixed = fixed_intrinsics(o);
    for (std::size_t c = 0; c < cams.size(); ++c) {
      if (camera_used[c] && !fixed.empty())
        problem.SetManifold(cams[c].data(), new ceres::SubsetManifold(kCameraParameters, fixed));
    }
    ceres::Solver::Options so;
    so.logging_type = ceres::SILENT;
    so.linear_solver_type = ceres::DENSE_QR;
    so.max_num_iterations = 200;
    so.function_tolerance = 1e-12;
    so.parameter_tolerance = 1e-12;
    so.num_threads = 1;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    // Robust σ per axis of the used residuals, then the outliers beyond it.
    std::vector<double> components;
    std::vector<Eigen::Vector2d> residuals(obs.size());
    for (std::size_t k = 0; k < obs.size(); ++k) {
      std::array<double, 3> world{};
      place(poses[obs[k].placement].data(), placements[obs[k].placement].pivot, obs[k].nominal,
            world.data());
      Eigen::Vector2d uv;
      project_block(cams[obs[k].camera].data(), world.data(), uv.data());
      residuals[k] = uv - obs[k].pixel;
      if (obs[k].used)
        components.push_back(residuals[k].x()), components.push_back(residuals[k].y());
    }
    const double sigma = robust_sigma(components);
    if (round == 1) {
      estimate_covariances(problem, summary, poses, placements, o);
      break;
    }
    for (std::size_t k = 0; k < obs.size(); ++k) {
      if (obs[k].used &&
          residuals[k].norm() > std::max(o.outlier_sigmas * sigma, kOutlierFloorPx)) {
        obs[k].used = false;
        ++result.outliers;
      }
    }
    huber_px = std::max(3.0 * sigma, 1e-6);
  }
  for (std::size_t c = 0; c < cams.size(); ++c) {
    result.cameras.push_back(pinhole_from_parameters(cams[c].data(), start[c].intrinsics().width_px,
                                                     start[c].intrinsics().height_px));
  }
  for (std::size_t p = 0; p < placements.size(); ++p) {
    for (int a = 0; a < 3; ++a)
      placements[p].rotation[a] = poses[p][a], placements[p].translation[a] = poses[p][3 + a];
  }
  result.placements = std::move(placements);
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

}  // namespace chutelab::calib
