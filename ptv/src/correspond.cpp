#include "chutelab/ptv/correspond.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "chutelab/core/triangulation.hpp"
#include "point_index.hpp"

namespace chutelab::ptv {

void Particles3D::clear() {
  position.clear();
  residual_px.clear();
  image.clear();
}

void Particles3D::push_back(const Eigen::Vector3d& p, double residual,
                            std::span<const std::int32_t> images) {
  CHUTELAB_ASSERT(static_cast<int>(images.size()) == cameras);
  position.push_back(p);
  residual_px.push_back(static_cast<float>(residual));
  image.insert(image.end(), images.begin(), images.end());
}

ImageGrid::ImageGrid(const Particles2D& particles, int width, int height, double cell_px)
    : cell_(cell_px),
      nx_(std::max(1, static_cast<int>(std::ceil(width / cell_px)))),
      ny_(std::max(1, static_cast<int>(std::ceil(height / cell_px)))),
      particles_(&particles) {
  // Counting sort of the particles by cell.
  const std::size_t n = particles.size();
  std::vector<std::int32_t> cell(n);
  start_.assign(static_cast<std::size_t>(nx_) * ny_ + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const int cx = std::clamp(static_cast<int>(particles.x[i] / cell_), 0, nx_ - 1);
    const int cy = std::clamp(static_cast<int>(particles.y[i] / cell_), 0, ny_ - 1);
    cell[i] = cy * nx_ + cx;
    ++start_[cell[i] + 1];
  }
  for (std::size_t c = 1; c < start_.size(); ++c) start_[c] += start_[c - 1];
  index_.resize(n);
  std::vector<std::int32_t> fill(start_.begin(), start_.end() - 1);
  for (std::size_t i = 0; i < n; ++i) index_[fill[cell[i]]++] = static_cast<std::int32_t>(i);
}

HeightCrossings::HeightCrossings(const CameraModel& camera, double y)
    : camera_(&camera),
      y_(y),
      nx_(static_cast<int>(std::ceil(camera.width_px() / kCellPx)) + 1),
      ny_(static_cast<int>(std::ceil(camera.height_px() / kCellPx)) + 1) {
  xz_.resize(static_cast<std::size_t>(nx_) * ny_);
  for (int j = 0; j < ny_; ++j) {
    for (int i = 0; i < nx_; ++i) {
      const auto w = camera.point_at_height({i * kCellPx, j * kCellPx}, y);
      xz_[static_cast<std::size_t>(j) * nx_ + i] =
          w ? Eigen::Vector2d(w->x(), w->z()) : Eigen::Vector2d::Constant(NAN);
    }
  }
}

std::optional<Eigen::Vector3d> HeightCrossings::at(const Eigen::Vector2d& pixel) const {
  // Bilinear between the four nodes round the pixel; Newton from the volume's centre where one
  // of them has no crossing or the pixel is off the grid.
  const double u = pixel.x() / kCellPx, v = pixel.y() / kCellPx;
  const int i = static_cast<int>(std::floor(u)), j = static_cast<int>(std::floor(v));
  if (!(i >= 0 && j >= 0 && i + 1 < nx_ && j + 1 < ny_)) return camera_->point_at_height(pixel, y_);
  const double fu = u - i, fv = v - j;
  const auto node = [&](int a, int b) { return xz_[static_cast<std::size_t>(b) * nx_ + a]; };
  const Eigen::Vector2d start = (1 - fv) * ((1 - fu) * node(i, j) + fu * node(i + 1, j)) +
                                fv * ((1 - fu) * node(i, j + 1) + fu * node(i + 1, j + 1));
  if (!start.allFinite()) return camera_->point_at_height(pixel, y_);
  return Eigen::Vector3d(start.x(), y_, start.y());
}

Correspondence::Correspondence(std::vector<const CameraModel*> cameras,
                               CorrespondenceOptions options)
    : cameras_(std::move(cameras)), options_(options) {
  CHUTELAB_ASSERT(cameras_.size() >= 2);
  for (const CameraModel* c : cameras_) {
    low_.emplace_back(*c, options_.volume.low_m);
    high_.emplace_back(*c, options_.volume.high_m);
  }
}

namespace {

constexpr int kCurveSamples = 5;  // the epipolar curve over 20 mm bends by far less than a band

// Candidate sets, structure of arrays: set k's image in camera c is images[k·cameras + c] (−1:
// not seen). One flat array, not a vector per set: a frame has hundreds of sets, and their
// allocations were a tenth of the matching time.
struct Candidates {
  int cameras = 0;
  std::vector<std::int32_t> images;
  std::vector<Eigen::Vector3d> position;
  std::vector<double> rms;
  std::size_t size() const { return rms.size(); }
  void clear() {
    images.clear();
    position.clear();
    rms.clear();
  }
  void push_back(std::span<const std::int32_t> set, const Eigen::Vector3d& p, double r) {
    images.insert(images.end(), set.begin(), set.end());
    position.push_back(p);
    rms.push_back(r);
  }
  std::span<const std::int32_t> images_of(std::size_t k) const {
    return std::span<const std::int32_t>(images).subspan(k * static_cast<std::size_t>(cameras),
                                                         static_cast<std::size_t>(cameras));
  }
};

// The epipolar curve in camera `to` of image p of camera `from`: the images of points along its
// line of sight (the chord between the volume's lowest and highest heights).
struct Curve {
  Eigen::Vector3d low, high;
  Eigen::Vector2d px[kCurveSamples];
  Eigen::Vector2d box_min, box_max;
};

bool epipolar_polyline(const HeightCrossings& from_low, const HeightCrossings& from_high,
                       const Eigen::Vector2d& p, const CameraModel& to, double band, Curve& c) {
  const auto low = from_low.at(p);
  const auto high = from_high.at(p);
  if (!low || !high) return false;
  c.low = *low;
  c.high = *high;
  c.box_min.setConstant(INFINITY);
  c.box_max.setConstant(-INFINITY);
  for (int k = 0; k < kCurveSamples; ++k) {
    const double t = static_cast<double>(k) / (kCurveSamples - 1);
    const auto q = to.project(c.low + t * (c.high - c.low));
    if (!q) return false;
    c.px[k] = *q;
    c.box_min = c.box_min.cwiseMin(*q);
    c.box_max = c.box_max.cwiseMax(*q);
  }
  c.box_min.array() -= band;
  c.box_max.array() += band;
  return true;
}

// Distance from q to the polyline and the chord parameter t ∈ [0, 1] of the closest point.
double distance_to_curve(const Curve& c, const Eigen::Vector2d& q, double& t_best) {
  double best = INFINITY;
  for (int k = 0; k + 1 < kCurveSamples; ++k) {
    const Eigen::Vector2d a = c.px[k], d = c.px[k + 1] - a;
    const double len2 = d.squaredNorm();
    const double s = len2 > 0.0 ? std::clamp((q - a).dot(d) / len2, 0.0, 1.0) : 0.0;
    const double dist = (a + s * d - q).norm();
    if (dist < best) {
      best = dist;
      t_best = (k + s) / (kCurveSamples - 1);
    }
  }
  return best;
}

}  // namespace

Particles3D Correspondence::match(std::span<const Particles2D> images,
                                  CorrespondenceStats* stats) const {
  const int nc = static_cast<int>(cameras_.size());
  CHUTELAB_ASSERT(static_cast<int>(images.size()) == nc);
  const CorrespondenceOptions& o = options_;
  const double band = o.epipolar_band_px;
  std::vector<ImageGrid> grids;
  for (int c = 0; c < nc; ++c)
    grids.emplace_back(images[c], cameras_[c]->width_px(), cameras_[c]->height_px(),
                       std::max(2.0, 4.0 * band));
  std::vector<std::vector<std::uint8_t>> used(static_cast<std::size_t>(nc));
  for (int c = 0; c < nc; ++c) used[c].assign(images[c].size(), 0);

  CorrespondenceStats st;
  Particles3D out;
  out.cameras = nc;
  // A point of the volume: a little outside the heights is allowed for the pair's own error.
  const double margin = 0.25 * (o.volume.high_m - o.volume.low_m) + 1e-3;
  const auto in_volume = [&](const Eigen::Vector3d& x) {
    return x.y() >= o.volume.low_m - margin && x.y() <= o.volume.high_m + margin;
  };

  // Candidate sets seen by the cameras in `members` (at least two), built from the pairs of
  // images of members.front() and members.back() that lie on each other's epipolar curves,
  // then completed with the nearest images around the pair's point in the other members.
  const auto collect = [&](const std::vector<int>& members, Candidates& found) {
    const int a = members.front(), b = members.back();
    Curve curve;
    std::vector<const CameraModel*> cams;
    for (int c : members) cams.push_back(cameras_[c]);
    std::vector<Eigen::Vector2d> pixels(members.size());
    std::vector<std::int32_t> set(nc, -1);
    for (std::size_t p = 0; p < images[a].size(); ++p) {
      if (used[a][p]) continue;
      const Eigen::Vector2d pa = images[a].at(p);
      if (!epipolar_polyline(low_[a], high_[a], pa, *cameras_[b], band, curve)) continue;
      grids[b].for_each_in(
          curve.box_min.x(), curve.box_min.y(), curve.box_max.x(), curve.box_max.y(),
          [&](std::int32_t q) {
            if (used[b][q]) return;
            double t = 0.0;
            if (distance_to_curve(curve, images[b].at(q), t) > band) return;
            const Eigen::Vector3d guess = curve.low + t * (curve.high - curve.low);
            // Every other member must hold an image near the guess's projection; all such
            // images are tried (there is rarely more than one).
            std::fill(set.begin(), set.end(), -1);
            set[a] = static_cast<std::int32_t>(p);
            set[b] = q;
            const auto complete = [&](auto&& self, std::size_t m) -> void {
              if (m + 1 == members.size()) {
                for (std::size_t k = 0; k < members.size(); ++k)
                  pixels[k] = images[members[k]].at(set[members[k]]);
                const auto tri = refine_triangulation(cams, pixels, guess);
                if (!tri || !(tri->rms_px <= o.max_residual_px) || !in_volume(tri->world)) return;
                found.push_back(set, tri->world, tri->rms_px);
                return;
              }
              const int c = members[m];
              const auto at = cameras_[c]->project(guess);
              if (!at) return;
              const double r = 2.0 * band;
              grids[c].for_each_in(at->x() - r, at->y() - r, at->x() + r, at->y() + r,
                                   [&](std::int32_t k) {
                                     if (used[c][k]) return;
                                     if ((images[c].at(k) - *at).norm() > r) return;
                                     set[c] = k;
                                     self(self, m + 1);
                                     set[c] = -1;
                                   });
            };
            complete(complete, 1);
          });
    }
  };

  // The sets in order of residual; each image once; ambiguous ones refused.
  const auto select = [&](const Candidates& found) {
    const std::size_t n = found.size();
    std::vector<std::int32_t> order(n);  // by residual
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(),
              [&](std::int32_t x, std::int32_t y) { return found.rms[x] < found.rms[y]; });
    st.candidates += n;
    // The sets holding each image, as ranks in `order`: image i of camera c has the ranks
    // holders[first[c][i] … first[c][i + 1]).
    std::vector<std::vector<std::int32_t>> first(static_cast<std::size_t>(nc));
    for (int c = 0; c < nc; ++c) first[c].assign(images[c].size() + 1, 0);
    for (std::size_t k = 0; k < n; ++k) {
      const auto set = found.images_of(k);
      for (int c = 0; c < nc; ++c) {
        if (set[c] >= 0) ++first[c][set[c] + 1];
      }
    }
    std::vector<std::int32_t> base(static_cast<std::size_t>(nc) + 1, 0);
    for (int c = 0; c < nc; ++c) {
      std::partial_sum(first[c].begin(), first[c].end(), first[c].begin());
      base[c + 1] = base[c] + first[c].back();
    }
    std::vector<std::int32_t> holders(static_cast<std::size_t>(base[nc]));
    {
      std::vector<std::vector<std::int32_t>> fill(first);
      for (std::size_t r = 0; r < n; ++r) {
        const auto set = found.images_of(static_cast<std::size_t>(order[r]));
        for (int c = 0; c < nc; ++c) {
          if (set[c] >= 0) holders[base[c] + fill[c][set[c]]++] = static_cast<std::int32_t>(r);
        }
      }
    }
    const auto alive = [&](std::span<const std::int32_t> set) {
      for (int c = 0; c < nc; ++c) {
        if (set[c] >= 0 && used[c][set[c]]) return false;
      }
      return true;
    };
    for (std::size_t r = 0; r < n; ++r) {
      const std::size_t k = static_cast<std::size_t>(order[r]);
      const auto set = found.images_of(k);
      if (!alive(set)) continue;
      bool ambiguous = false;
      const double bound = o.ambiguity_ratio * std::max(found.rms[k], o.ambiguity_floor_px);
      for (int c = 0; c < nc && !ambiguous; ++c) {
        if (set[c] < 0) continue;
        for (std::int32_t h = first[c][set[c]]; h < first[c][set[c] + 1]; ++h) {
          const std::size_t j = static_cast<std::size_t>(holders[base[c] + h]);
          const std::size_t other = static_cast<std::size_t>(order[j]);
          if (j != r && alive(found.images_of(other)) && found.rms[other] < bound) {
            ambiguous = true;
            break;
          }
        }
      }
      if (ambiguous) {
        ++st.ambiguous;
        continue;
      }
      for (int c = 0; c < nc; ++c) {
        if (set[c] >= 0) used[c][set[c]] = 1;
      }
      out.push_back(found.position[k], found.rms[k], set);
    }
  };

  std::vector<int> all(static_cast<std::size_t>(nc));
  for (int c = 0; c < nc; ++c) all[c] = c;
  Candidates found;
  found.cameras = nc;
  collect(all, found);
  select(found);
  st.triplets = out.size();
  if (o.pairs && nc > 2) {
    found.clear();
    for (int a = 0; a < nc; ++a) {
      for (int b = a + 1; b < nc; ++b) collect({a, b}, found);
    }
    select(found);
    st.pairs = out.size() - st.triplets;
  }
  if (stats) *stats = st;
  return out;
}

}  // namespace chutelab::ptv

namespace chutelab::ptv {

void recover_at_predictions(const Correspondence& corr, std::span<const Particles2D> images,
                            std::span<const Eigen::Vector3d> predicted, double radius_m,
                            double image_radius_px, Particles3D& frame,
                            std::vector<std::uint8_t>& recovered) {
  CHUTELAB_ASSERT(radius_m > 0.0);  // the index's cell size
  const std::span<const CameraModel* const> cams = corr.cameras();
  const int nc = static_cast<int>(cams.size());
  std::vector<ImageGrid> grids;
  std::vector<std::vector<std::uint8_t>> shared(static_cast<std::size_t>(nc));
  for (int c = 0; c < nc; ++c) {
    grids.emplace_back(images[c], cams[c]->width_px(), cams[c]->height_px(), 4.0);
    shared[c].assign(images[c].size(), 0);
  }
  for (std::size_t i = 0; i < frame.size(); ++i) {
    for (int c = 0; c < nc; ++c) {
      const std::int32_t k = frame.image[i * nc + c];
      if (k >= 0) shared[c][k] = 1;
    }
  }
  const std::size_t existing = frame.size();
  // Is a prediction covered by a particle within the radius? The frame's own particles through
  // an index; those recovered here, and those triangulated again (their cell may have changed),
  // one by one: there are few.
  const PointIndex index(frame.position, radius_m);
  std::vector<std::size_t> moved;
  const auto covered = [&](const Eigen::Vector3d& pred) {
    bool near = false;
    index.for_each_near(pred, radius_m, [&](std::int32_t, double) { near = true; });
    for (std::size_t i = existing; i < frame.size() && !near; ++i)
      near = (frame.position[i] - pred).norm() <= radius_m;
    for (std::size_t k = 0; k < moved.size() && !near; ++k)
      near = (frame.position[moved[k]] - pred).norm() <= radius_m;
    return near;
  };
  std::vector<std::int32_t> set(static_cast<std::size_t>(nc));
  std::vector<Eigen::Vector2d> px;
  std::vector<const CameraModel*> used_cams;
  for (const Eigen::Vector3d& pred : predicted) {
    if (covered(pred)) continue;
    bool all = true;
    for (int c = 0; c < nc && all; ++c) {
      const auto at = cams[c]->project(pred);
      set[c] = -1;
      if (!at) {
        all = false;
        break;
      }
      double best = image_radius_px;
      const double r = image_radius_px;
      grids[c].for_each_in(at->x() - r, at->y() - r, at->x() + r, at->y() + r, [&](std::int32_t k) {
        const double d = (images[c].at(k) - *at).norm();
        if (d <= best) {
          best = d;
          set[c] = k;
        }
      });
      all = set[c] >= 0;
    }
    if (!all) continue;
    const auto attempt = [&](bool own_only) -> std::optional<Triangulated> {
      px.clear();
      used_cams.clear();
      for (int c = 0; c < nc; ++c) {
        if (own_only && shared[c][set[c]]) continue;
        px.push_back(images[c].at(set[c]));
        used_cams.push_back(cams[c]);
      }
      if (used_cams.size() < 2) return std::nullopt;
      auto t = refine_triangulation(used_cams, px, pred);
      if (!t || !(t->rms_px <= corr.options().max_residual_px) ||
          (t->world - pred).norm() > radius_m)
        return std::nullopt;
      return t;
    };
    // A shared image is a merged one, its centre between two tracers: leave it out where two
    // cameras of the tracer's own remain.
    int own = 0, shared_here = 0;
    for (int c = 0; c < nc; ++c) (shared[c][set[c]] ? shared_here : own) += 1;
    auto t = shared_here > 0 && own >= 2 ? attempt(true) : attempt(false);
    if (!t) continue;
    // The particle that already held a shared image had its centre from a merged image too:
    // it is triangulated again without it.
    for (int c = 0; c < nc; ++c) {
      if (!shared[c][set[c]]) continue;
      for (std::size_t i = 0; i < frame.size(); ++i) {
        if (frame.image[i * nc + c] != set[c]) continue;
        px.clear();
        used_cams.clear();
        for (int k = 0; k < nc; ++k) {
          const std::int32_t im = frame.image[i * nc + k];
          if (k == c || im < 0) continue;
          px.push_back(images[k].at(im));
          used_cams.push_back(cams[k]);
        }
        if (used_cams.size() < 2) continue;
        const auto again = refine_triangulation(used_cams, px, frame.position[i]);
        if (again && again->rms_px <= corr.options().max_residual_px) {
          if (i < existing) moved.push_back(i);
          frame.position[i] = again->world;
          frame.residual_px[i] = static_cast<float>(again->rms_px);
        }
      }
    }
    frame.push_back(t->world, t->rms_px, set);
    for (int c = 0; c < nc; ++c) shared[c][set[c]] = 1;
  }
  recovered.resize(existing, 0);
  recovered.resize(frame.size(), 1);
}

}  // namespace chutelab::ptv
