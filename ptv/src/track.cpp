#include "chutelab/ptv/track.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "point_index.hpp"

namespace chutelab::ptv {

namespace {

constexpr int kFitPoints = 5;  // positions in a prediction's straight-line fit

}  // namespace

Tracker::Tracker(TrackingOptions options, double fps) : o_(options), dt_(1.0 / fps) {}

Eigen::Vector3d Tracker::predict(std::span<const Eigen::Vector3d> points, int ahead) {
  const std::size_t n = points.size();
  CHUTELAB_ASSERT(n > 0);
  const std::size_t m = std::min<std::size_t>(n, kFitPoints);
  if (m == 1) return points.back();
  // x(t) = α + β t over t = 0 … m − 1, evaluated at t = m − 1 + ahead.
  const double tm = 0.5 * static_cast<double>(m - 1);
  double stt = 0.0;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero(), sxt = Eigen::Vector3d::Zero();
  for (std::size_t k = 0; k < m; ++k) mean += points[n - m + k];
  mean /= static_cast<double>(m);
  for (std::size_t k = 0; k < m; ++k) {
    const double t = static_cast<double>(k) - tm;
    stt += t * t;
    sxt += t * (points[n - m + k] - mean);
  }
  return mean + sxt / stt * (static_cast<double>(m - 1) - tm + ahead);
}

void Tracker::add_frame(Particles3D frame, const Recovery& recover) {
  Frame f;
  f.recovered.assign(frame.size(), 0);
  f.particles = std::move(frame);
  frames_.push_back(std::move(f));
  if (frames_.size() == 2) {
    link_next();
    frames_.pop_front();
    ++next_frame_;
  }
  if (!recover) return;
  // Predictions into the frame just added, for tracks that know their velocity.
  std::vector<Eigen::Vector3d> predicted;
  for (const Active& a : active_) {
    if (a.track.size() < 3) continue;
    const std::int64_t here = next_frame_ + static_cast<std::int64_t>(frames_.size()) - 1;
    const std::int64_t last = a.track.first_frame + static_cast<std::int64_t>(a.track.size()) - 1;
    const int ahead = static_cast<int>(here - last);
    predicted.push_back(predict(a.track.position, ahead));
  }
  Frame& last = frames_.back();
  recover(predicted, last.particles, last.recovered);
  last.recovered.resize(last.particles.size(), 1);
}

void Tracker::link_next() {
  const Frame& f = frames_.front();
  const Frame* look = frames_.size() > 1 ? &frames_[1] : nullptr;
  const std::int64_t frame = next_frame_;
  const double link_radius = std::max(o_.min_search_m, o_.max_acceleration_m_s2 * dt_ * dt_);
  const double new_radius = o_.max_speed_m_s * dt_;
  const PointIndex here(f.particles.position, std::max(link_radius, new_radius));
  std::optional<PointIndex> next;
  if (look) next.emplace(look->particles.position, std::max(link_radius, new_radius));

  struct Link {
    double cost;
    std::int32_t track, particle;
  };
  std::vector<Link> links;
  std::vector<Eigen::Vector3d> points;
  for (std::size_t t = 0; t < active_.size(); ++t) {
    const Track& tr = active_[t].track;
    const std::int64_t last = tr.first_frame + static_cast<std::int64_t>(tr.size()) - 1;
    const int ahead = static_cast<int>(frame - last);
    const bool knows_velocity = tr.size() >= 2;
    const Eigen::Vector3d pred = predict(tr.position, ahead);
    const double radius = knows_velocity ? link_radius * ahead : new_radius * ahead;
    here.for_each_near(pred, radius, [&](std::int32_t i, double d) {
      double cost = d;
      if (next) {
        // The fourth frame: how well does the candidate, appended to the track, predict a
        // particle of the frame after?
        points.assign(
            tr.position.end() -
                std::min<std::ptrdiff_t>(static_cast<std::ptrdiff_t>(tr.size()), kFitPoints - 1),
            tr.position.end());
        // Bridged frames between the track's end and the candidate, on the straight line.
        for (int g = 1; g < ahead; ++g)
          points.push_back(tr.position.back() +
                           (f.particles.position[i] - tr.position.back()) * g / ahead);
        points.push_back(f.particles.position[i]);
        const Eigen::Vector3d pred2 = predict(points, 1);
        double best = std::numeric_limits<double>::infinity();
        next->for_each_near(pred2, link_radius,
                            [&](std::int32_t, double d2) { best = std::min(best, d2); });
        cost = std::isfinite(best) ? best : d + link_radius;
        if (!knows_velocity) cost += d;  // a first link prefers the nearer particle
      }
      links.push_back({cost, static_cast<std::int32_t>(t), i});
    });
  }
  std::sort(links.begin(), links.end(), [](const Link& a, const Link& b) {
    return a.cost < b.cost || (a.cost == b.cost && a.track < b.track);
  });
  std::vector<std::uint8_t> particle_taken(f.particles.size(), 0), track_taken(active_.size(), 0);
  for (const Link& l : links) {
    if (particle_taken[l.particle] || track_taken[l.track]) continue;
    particle_taken[l.particle] = track_taken[l.track] = 1;
    Track& tr = active_[l.track].track;
    const std::int64_t last = tr.first_frame + static_cast<std::int64_t>(tr.size()) - 1;
    const Eigen::Vector3d from = tr.position.back(), to = f.particles.position[l.particle];
    const int ahead = static_cast<int>(frame - last);
    for (int g = 1; g < ahead; ++g) {
      tr.position.push_back(from + (to - from) * g / ahead);
      tr.residual_px.push_back(std::numeric_limits<float>::quiet_NaN());
      tr.flag.push_back(kBridged);
      tr.particle.push_back(-1);
    }
    tr.position.push_back(to);
    tr.residual_px.push_back(f.particles.residual_px[l.particle]);
    tr.flag.push_back(f.recovered[l.particle] ? kRecovered : kMeasured);
    tr.particle.push_back(l.particle);
    active_[l.track].gap = 0;
  }
  // Tracks left without a particle wait up to max_gap frames; the rest end here.
  std::vector<Active> still;
  still.reserve(active_.size() + f.particles.size());
  for (std::size_t t = 0; t < active_.size(); ++t) {
    if (!track_taken[t] && ++active_[t].gap > o_.max_gap) {
      close(active_[t]);
      continue;
    }
    still.push_back(std::move(active_[t]));
  }
  for (std::size_t i = 0; i < f.particles.size(); ++i) {
    if (particle_taken[i]) continue;
    Active a;
    a.track.first_frame = frame;
    a.track.position.push_back(f.particles.position[i]);
    a.track.residual_px.push_back(f.particles.residual_px[i]);
    a.track.flag.push_back(f.recovered[i] ? kRecovered : kMeasured);
    a.track.particle.push_back(static_cast<std::int32_t>(i));
    still.push_back(std::move(a));
  }
  active_ = std::move(still);
}

void Tracker::close(Active& a) {
  if (static_cast<int>(a.track.size()) >= o_.min_length) {
    finished_.push_back(std::move(a.track));
  } else {
    ++dropped_short_;
  }
}

void Tracker::finish() {
  while (!frames_.empty()) {
    link_next();
    frames_.pop_front();
    ++next_frame_;
  }
  for (Active& a : active_) close(a);
  active_.clear();
}

std::vector<Track> Tracker::take_finished() {
  std::vector<Track> out = std::move(finished_);
  finished_.clear();
  return out;
}

}  // namespace chutelab::ptv
