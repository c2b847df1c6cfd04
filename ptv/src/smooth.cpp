#include "chutelab/ptv/smooth.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <utility>

#include "chutelab/core/error.hpp"
#include "chutelab/ptv/track.hpp"

namespace chutelab::ptv {

namespace {

struct Window {
  int lo = 0;          // first point
  double reach = 1.0;  // the tricube's half width, frames
};

// The window of point i: it keeps its length at the ends of the track, shifted inwards.
Window window_of(int i, int n, int window) {
  const int lo = std::clamp(i - window / 2, 0, n - window);
  return {lo, std::max(i - lo, lo + window - 1 - i) + 1.0};
}

// The weighted design of point i's fit: row k is √w(t)·(1, t, …, t^p) for t = lo + k − i, with
// the tricube weight w (so the normal equations weigh by it), 0 for a bridged point.
int fill_design(int i, Window win, int p, std::span<const std::uint8_t> flag, Eigen::MatrixXd& a,
                Eigen::VectorXd& w) {
  int measured = 0;
  for (int k = 0; k < a.rows(); ++k) {
    const double t = win.lo + k - i;
    const double u = std::abs(t) / win.reach;
    w(k) = flag[win.lo + k] == kBridged ? 0.0 : std::sqrt(std::pow(1.0 - u * u * u, 3.0));
    measured += w(k) > 0.0 ? 1 : 0;
    double tp = 1.0;
    for (int j = 0; j <= p; ++j, tp *= t) a(k, j) = w(k) * tp;
  }
  return measured;
}

SmoothedTrack unsmoothed(std::span<const Eigen::Vector3d> position) {
  SmoothedTrack s;
  s.position.assign(position.begin(), position.end());
  s.velocity.assign(position.size(),
                    Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN()));
  return s;
}

// The fits of a window without a bridged point are linear filters of its positions that depend
// only on the window's length, the order and the point's offset in the window, not on the track:
// rows 0 and 1 (value and slope) of each offset's filter, solved once per thread and shape.
const std::vector<Eigen::MatrixXd>& full_window_filters(int window, int p) {
  thread_local std::map<std::pair<int, int>, std::vector<Eigen::MatrixXd>> cache;
  const auto found = cache.find({window, p});
  if (found != cache.end()) return found->second;
  // Built whole before it enters the cache: an exception halfway leaves no partial entry.
  std::vector<Eigen::MatrixXd> filters;
  const std::vector<std::uint8_t> measured(static_cast<std::size_t>(window), 0);
  Eigen::MatrixXd a(window, p + 1);
  Eigen::VectorXd w(window);
  for (int offset = 0; offset < window; ++offset) {
    fill_design(offset, window_of(offset, window, window), p, measured, a, w);
    filters.push_back(a.colPivHouseholderQr().solve(Eigen::MatrixXd(w.asDiagonal())).topRows(2));
  }
  return cache.emplace(std::make_pair(window, p), std::move(filters)).first->second;
}

// The fit of every point. With `cached`, a window without a bridged point costs two dot
// products with its offset's filter (full_window_filters); windows holding a bridged point, and
// every window without `cached`, are solved afresh.
SmoothedTrack smooth(std::span<const Eigen::Vector3d> position, std::span<const std::uint8_t> flag,
                     double fps, int points, int order, bool cached) {
  CHUTELAB_ASSERT(position.size() == flag.size() && points >= 2 && order >= 1);
  const int n = static_cast<int>(position.size());
  SmoothedTrack s = unsmoothed(position);
  if (n < 2) return s;  // one position has no velocity
  const int window = std::min(points, n), p = std::min(order, window - 1);
  const std::vector<Eigen::MatrixXd>* filters = cached ? &full_window_filters(window, p) : nullptr;
  // bridged_before[i]: bridged points among the first i.
  std::vector<int> bridged_before(static_cast<std::size_t>(n) + 1, 0);
  for (int i = 0; i < n; ++i) bridged_before[i + 1] = bridged_before[i] + (flag[i] == kBridged);
  Eigen::MatrixXd a(window, p + 1), b(window, 3);
  Eigen::VectorXd w(window);
  for (int i = 0; i < n; ++i) {
    const Window win = window_of(i, n, window);
    if (filters && bridged_before[win.lo + window] == bridged_before[win.lo]) {
      const Eigen::MatrixXd& f = (*filters)[static_cast<std::size_t>(i - win.lo)];
      Eigen::Vector3d value = Eigen::Vector3d::Zero(), slope = Eigen::Vector3d::Zero();
      for (int k = 0; k < window; ++k) {
        value += f(0, k) * position[win.lo + k];
        slope += f(1, k) * position[win.lo + k];
      }
      s.position[i] = value;
      s.velocity[i] = slope * fps;  // d/dt = fps · d/d(frame)
      continue;
    }
    const int measured = fill_design(i, win, p, flag, a, w);
    if (measured < p + 1) continue;
    for (int k = 0; k < window; ++k) b.row(k) = w(k) * position[win.lo + k].transpose();
    const Eigen::MatrixXd c = a.colPivHouseholderQr().solve(b);
    s.position[i] = c.row(0).transpose();
    s.velocity[i] = c.row(1).transpose() * fps;
  }
  return s;
}

}  // namespace

SmoothedTrack smooth_track_reference(std::span<const Eigen::Vector3d> position,
                                     std::span<const std::uint8_t> flag, double fps, int points,
                                     int order) {
  return smooth(position, flag, fps, points, order, false);
}

SmoothedTrack smooth_track(std::span<const Eigen::Vector3d> position,
                           std::span<const std::uint8_t> flag, double fps, int points, int order) {
  return smooth(position, flag, fps, points, order, true);
}

}  // namespace chutelab::ptv
