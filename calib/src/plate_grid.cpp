#include "chutelab/calib/plate_grid.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <deque>
#include <map>

#include "chutelab/calib/robust.hpp"

namespace chutelab::calib {

namespace {

// A step of the walk may miss its prediction by this fraction of a pitch: far more than lens
// distortion changes from one dot to the next, far less than half a pitch.
constexpr double kStepTolerance = 0.3;

struct Lattice {
  std::vector<std::size_t> blob;       // accepted blobs
  std::vector<Eigen::Vector2d> point;  // their centres
  std::vector<std::array<int, 2>> ij;  // lattice coordinates (i along a, j along b)
  std::vector<bool> placed;
  double pitch_px = 0.0;
};

std::optional<std::size_t> nearest(const Lattice& l, const Eigen::Vector2d& p, double radius) {
  std::optional<std::size_t> best;
  double best_d = radius;
  for (std::size_t k = 0; k < l.point.size(); ++k) {
    const double d = (l.point[k] - p).norm();
    if (d < best_d) best_d = d, best = k;
  }
  return best;
}

double median_neighbour_distance(const Lattice& l) {
  std::vector<double> d;
  for (std::size_t a = 0; a < l.point.size(); ++a) {
    double best = INFINITY;
    for (std::size_t b = 0; b < l.point.size(); ++b) {
      if (a != b) best = std::min(best, (l.point[a] - l.point[b]).norm());
    }
    d.push_back(best);
  }
  return median(std::move(d));
}

// The two lattice steps at a dot: to its nearest neighbour, and to the neighbour most nearly
// perpendicular to that, ordered so that det[a, b] > 0 in image coordinates.
std::optional<std::array<Eigen::Vector2d, 2>> local_basis(const Lattice& l, std::size_t k) {
  std::vector<Eigen::Vector2d> steps;
  for (std::size_t m = 0; m < l.point.size(); ++m) {
    const Eigen::Vector2d s = l.point[m] - l.point[k];
    if (m != k && s.norm() > 0.7 * l.pitch_px && s.norm() < 1.3 * l.pitch_px) steps.push_back(s);
  }
  if (steps.size() < 2) return std::nullopt;
  const Eigen::Vector2d a = *std::min_element(
      steps.begin(), steps.end(), [](const auto& x, const auto& y) { return x.norm() < y.norm(); });
  const Eigen::Vector2d* b = nullptr;
  double best = 0.5;  // |cos| of at most 60° off perpendicular
  for (const auto& s : steps) {
    const double c = std::abs(s.dot(a)) / (s.norm() * a.norm());
    if (c < best) best = c, b = &s;
  }
  if (!b) return std::nullopt;
  const double det = a.x() * b->y() - a.y() * b->x();
  return std::array<Eigen::Vector2d, 2>{a, det > 0 ? *b : -*b};
}

// Walks the lattice from a seed, breadth first, each step predicted from the step that reached
// the dot. Returns how many dots it placed; a dot reached twice at different coordinates counts
// as a conflict.
std::size_t walk(Lattice& l, std::size_t seed, const std::array<Eigen::Vector2d, 2>& basis,
                 std::size_t& conflicts) {
  std::fill(l.placed.begin(), l.placed.end(), false);
  conflicts = 0;
  std::map<std::array<int, 2>, std::size_t> occupied{{{0, 0}, seed}};
  std::vector<std::array<Eigen::Vector2d, 2>> steps(l.point.size(), basis);
  std::deque<std::size_t> queue{seed};
  l.placed[seed] = true;
  l.ij[seed] = {0, 0};
  std::size_t count = 1;
  while (!queue.empty()) {
    const std::size_t k = queue.front();
    queue.pop_front();
    for (int axis = 0; axis < 2; ++axis) {
      for (int sign : {1, -1}) {
        // One step, or two across a missing dot.
        for (int length : {1, 2}) {
          const Eigen::Vector2d step = sign * length * steps[k][axis];
          const auto m = nearest(l, l.point[k] + step, kStepTolerance * steps[k][axis].norm());
          if (!m) continue;
          std::array<int, 2> ij = l.ij[k];
          ij[axis] += sign * length;
          if (l.placed[*m]) {
            conflicts += l.ij[*m] != ij;
          } else if (occupied.count(ij)) {
            ++conflicts;  // a second blob where a dot already is
          } else {
            occupied[ij] = *m;
            l.placed[*m] = true;
            l.ij[*m] = ij;
            steps[*m] = steps[k];
            steps[*m][axis] = sign * (l.point[*m] - l.point[k]) / length;
            queue.push_back(*m);
            ++count;
          }
          break;
        }
      }
    }
  }
  return count;
}

// (i, j) → (column, row): i along the image step a, j along b, both oriented like the plate's
// columns and rows, up to one of four rotations.
std::array<int, 2> rotate(const std::array<int, 2>& ij, int quarter_turns) {
  std::array<int, 2> v = ij;
  for (int q = 0; q < quarter_turns; ++q) v = {-v[1], v[0]};
  return v;
}

struct Placement {
  int turns = 0;
  std::array<int, 2> shift{};  // (column, row) of lattice point (0, 0)
  std::size_t on_plate = 0;    // lattice dots that land on the plate
};

}  // namespace

IndexingResult index_plate(const DotDetection& detection, const PlateLayout& plate) {
  Lattice l;
  std::vector<double> areas;
  for (std::size_t k = 0; k < detection.blobs.size(); ++k) {
    if (detection.blobs[k].rejection != BlobRejection::none) continue;
    l.blob.push_back(k);
    l.point.push_back(detection.blobs[k].centre_px);
    areas.push_back(detection.blobs[k].area_px);
  }
  const std::size_t n = l.point.size();
  if (n < 4) return {std::nullopt, std::to_string(n) + " dots found: too few to index"};
  l.ij.resize(n);
  l.placed.resize(n);
  l.pitch_px = median_neighbour_distance(l);

  // Markers by size: their area over a dot's is (D_marker / D_dot)²; the cut is the geometric
  // mean of that and 1, against the median (a plain dot: markers are few).
  const double dot_area = median(areas);
  const double cut = dot_area * plate.marker_diameter_m / plate.dot_diameter_m;
  std::vector<bool> is_marker(n);
  for (std::size_t k = 0; k < n; ++k) is_marker[k] = areas[k] > cut;

  // The seed: the dot nearest the centroid of all, with a regular neighbourhood; then the walk
  // that reaches the most dots with the fewest conflicts, over a few seeds.
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& p : l.point) mean += p;
  mean /= static_cast<double>(n);
  std::vector<std::size_t> order(n);
  for (std::size_t k = 0; k < n; ++k) order[k] = k;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return (l.point[a] - mean).squaredNorm() < (l.point[b] - mean).squaredNorm();
  });
  std::size_t best_count = 0, best_seed = n;
  std::array<Eigen::Vector2d, 2> best_basis{};
  for (std::size_t s = 0, tried = 0; s < n && tried < 5; ++s) {
    const auto basis = local_basis(l, order[s]);
    if (!basis) continue;
    ++tried;
    std::size_t conflicts = 0;
    const std::size_t count = walk(l, order[s], *basis, conflicts);
    if (conflicts == 0 && count > best_count)
      best_count = count, best_seed = order[s], best_basis = *basis;
    if (best_count > 0.9 * static_cast<double>(n)) break;
  }
  if (best_seed == n)
    return {std::nullopt, "the " + std::to_string(n) + " dots found do not form a square grid"};
  std::size_t conflicts = 0;
  walk(l, best_seed, best_basis, conflicts);

  // Place the lattice on the plate by its markers.
  std::map<std::array<int, 2>, std::size_t> at;  // lattice point → dot
  std::vector<std::size_t> markers;
  for (std::size_t k = 0; k < n; ++k) {
    if (!l.placed[k]) continue;
    at[l.ij[k]] = k;
    if (is_marker[k]) markers.push_back(k);
  }
  if (markers.empty()) {
    return {std::nullopt, "no marker-sized dot among the " + std::to_string(best_count) +
                              " dots of the grid: markers not found"};
  }
  std::vector<Placement> valid;
  for (int turns = 0; turns < 4; ++turns) {
    for (const auto& pm : plate.markers) {
      const auto r0 = rotate(l.ij[markers.front()], turns);
      Placement p{turns, {pm[1] - r0[0], pm[0] - r0[1]}, 0};
      bool consistent = true;
      for (std::size_t m : markers) {
        const auto c = rotate(l.ij[m], turns);
        const int column = c[0] + p.shift[0], row = c[1] + p.shift[1];
        if (!plate.is_marker(row, column)) consistent = false;
      }
      // No marker of the plate may fall on a dot seen as plain.
      for (const auto& other : plate.markers) {
        for (const auto& [ij, k] : at) {
          const auto c = rotate(ij, turns);
          if (c[0] + p.shift[0] == other[1] && c[1] + p.shift[1] == other[0] && !is_marker[k])
            consistent = false;
        }
      }
      if (!consistent) continue;
      for (const auto& [ij, k] : at) {
        const auto c = rotate(ij, turns);
        const int column = c[0] + p.shift[0], row = c[1] + p.shift[1];
        p.on_plate += row >= 0 && row < plate.rows && column >= 0 && column < plate.columns;
      }
      valid.push_back(p);
    }
  }
  if (valid.empty()) {
    return {std::nullopt, std::to_string(markers.size()) +
                              " marker-sized dots found, in no arrangement of the manifest's " +
                              std::to_string(plate.markers.size()) + " markers: markers not found"};
  }
  std::sort(valid.begin(), valid.end(),
            [](const Placement& a, const Placement& b) { return a.on_plate > b.on_plate; });
  if (valid.size() > 1 && valid[1].on_plate == valid[0].on_plate &&
      (valid[1].turns != valid[0].turns || valid[1].shift != valid[0].shift)) {
    return {std::nullopt, "the " + std::to_string(markers.size()) +
                              " markers seen fit the plate in more than one place: markers "
                              "ambiguous"};
  }
  const Placement& p = valid.front();
  PlateIndexing out;
  out.pitch_px = l.pitch_px;
  out.markers_found = markers.size();
  int min_c = plate.columns, max_c = -1, min_r = plate.rows, max_r = -1;
  for (std::size_t k = 0; k < n; ++k) {
    if (!l.placed[k]) {
      ++out.unindexed;
      continue;
    }
    const auto c = rotate(l.ij[k], p.turns);
    const int column = c[0] + p.shift[0], row = c[1] + p.shift[1];
    if (row < 0 || row >= plate.rows || column < 0 || column >= plate.columns) {
      ++out.unindexed;
      ++out.off_plate;
      continue;
    }
    out.dots.push_back({l.blob[k], row, column, plate.is_marker(row, column)});
    min_c = std::min(min_c, column), max_c = std::max(max_c, column);
    min_r = std::min(min_r, row), max_r = std::max(max_r, row);
  }
  if (!out.dots.empty()) {
    const std::size_t extent = static_cast<std::size_t>((max_c - min_c + 1) * (max_r - min_r + 1));
    out.holes = extent > out.dots.size() ? extent - out.dots.size() : 0;
  }
  return {out, ""};
}

}  // namespace chutelab::calib
