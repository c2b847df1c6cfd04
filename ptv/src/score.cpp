#include "chutelab/ptv/score.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <unordered_map>

#include "chutelab/core/error.hpp"
#include "chutelab/core/hdf5.hpp"

namespace chutelab::ptv {

double PtvScore::found_fraction() const {
  return true_particles ? static_cast<double>(found) / static_cast<double>(true_particles) : 0.0;
}
double PtvScore::ghost_fraction() const {
  return reconstructions ? static_cast<double>(ghosts) / static_cast<double>(reconstructions) : 0.0;
}
double PtvScore::track_fraction() const {
  return true_tracks ? static_cast<double>(tracks_recovered) / static_cast<double>(true_tracks)
                     : 0.0;
}

namespace {

struct TruthFrame {
  std::vector<std::int64_t> id;
  std::vector<Eigen::Vector3d> position;
  std::vector<std::uint8_t> seen;     // by every camera
  std::vector<std::uint8_t> overlap;  // closer than a diameter to another tracer
  std::vector<std::int32_t> by_z;     // indices in order of z, for window searches

  // Calls f(index, distance) for every tracer within tol of p.
  template <class F>
  void for_each_within(const Eigen::Vector3d& p, double tol, F&& f) const {
    auto it = std::lower_bound(by_z.begin(), by_z.end(), p.z() - tol,
                               [&](std::int32_t a, double v) { return position[a].z() < v; });
    for (; it != by_z.end() && position[*it].z() <= p.z() + tol; ++it) {
      const double d = (position[*it] - p).norm();
      if (d <= tol) f(*it, d);
    }
  }
};

TruthFrame read_truth_frame(const H5Reader& in, std::size_t f, std::size_t cams,
                            double min_fraction, double diameter) {
  const std::string g = "frames/" + six_digits(f) + "/";
  const auto id = in.read<std::int64_t>(g + "id", {kAnyExtent});
  const auto n = static_cast<std::int64_t>(id.size());
  const auto tracer = in.read<std::uint8_t>(g + "tracer", {n});
  const auto pos = in.read<double>(g + "position", {n, 3});
  const auto nc = static_cast<std::int64_t>(cams);
  const auto visible = in.read<std::uint8_t>(g + "visible", {nc, n});
  // Truth written before visible_fraction existed: every owned ray counts.
  const auto fraction = in.exists(g + "visible_fraction")
                            ? in.read<float>(g + "visible_fraction", {nc, n})
                            : std::vector<float>(static_cast<std::size_t>(nc * n), 1.0f);
  TruthFrame t;
  for (std::int64_t b = 0; b < n; ++b) {
    if (!tracer[b]) continue;
    bool all = true;
    for (std::size_t c = 0; c < cams; ++c)
      all = all && visible[c * n + b] && fraction[c * n + b] >= min_fraction;
    t.id.push_back(id[b]);
    t.position.emplace_back(pos[3 * b], pos[3 * b + 1], pos[3 * b + 2]);
    t.seen.push_back(all ? 1 : 0);
  }
  // Two tracers that overlap (an analytic scene's beads passing through each other) are one
  // image in every camera and have no identity to keep.
  t.by_z.resize(t.id.size());
  for (std::size_t i = 0; i < t.by_z.size(); ++i) t.by_z[i] = static_cast<std::int32_t>(i);
  std::sort(t.by_z.begin(), t.by_z.end(),
            [&](std::int32_t a, std::int32_t b) { return t.position[a].z() < t.position[b].z(); });
  t.overlap.assign(t.id.size(), 0);
  for (std::size_t i = 0; i < t.id.size(); ++i) {
    t.for_each_within(t.position[i], diameter, [&](std::int32_t j, double d) {
      if (static_cast<std::size_t>(j) != i && d < diameter) t.overlap[i] = 1;
    });
  }
  return t;
}

// Pairs (reconstruction, tracer) within tolerance, nearest first, each once: for each
// reconstruction the index of its tracer (or −1).
std::vector<std::int32_t> match_nearest(const std::vector<Eigen::Vector3d>& rec,
                                        const TruthFrame& truth, double tol) {
  struct Pair {
    double d;
    std::int32_t r, t;
  };
  std::vector<Pair> pairs;
  for (std::size_t r = 0; r < rec.size(); ++r) {
    truth.for_each_within(rec[r], tol, [&](std::int32_t t, double d) {
      pairs.push_back({d, static_cast<std::int32_t>(r), t});
    });
  }
  std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) { return a.d < b.d; });
  std::vector<std::int32_t> match(rec.size(), -1);
  std::vector<std::uint8_t> taken(truth.position.size(), 0);
  for (const Pair& p : pairs) {
    if (match[p.r] >= 0 || taken[p.t]) continue;
    match[p.r] = p.t;
    taken[p.t] = 1;
  }
  return match;
}

}  // namespace

PtvScore score_tracks(const std::filesystem::path& truth_path, const TrackSet& set,
                      const ScoreOptions& o) {
  H5Reader in(truth_path);
  if (!in.has_attribute("/", "format") ||
      in.attribute_string("/", "format") != "chutelab-synth-ptv 1")
    throw UserError("is not the truth of chutelab synth ptv", truth_path.string());
  const std::size_t cams = in.members("cameras").size();
  const auto times = in.read<double>("frames/time", {kAnyExtent});
  if (times.size() != static_cast<std::size_t>(set.frames))
    throw UserError("holds " + std::to_string(times.size()) + " frames but the tracks " +
                        std::to_string(set.frames),
                    truth_path.string());
  PtvScore s;
  s.frames = times.size();
  double sum2 = 0.0, sum2_axis[3] = {0.0, 0.0, 0.0}, sum_axis[3] = {0.0, 0.0, 0.0};
  // Per true id: frames seen; per (kept track, id): frames matched.
  std::vector<double> errors;
  // Per true id: the frames it is seen in; per (kept track, id): the frames it is matched in.
  std::unordered_map<std::int64_t, std::vector<int>> seen_frames;
  std::map<std::pair<std::int32_t, std::int64_t>, std::vector<int>> track_id_frames;
  for (std::size_t f = 0; f < s.frames; ++f) {
    const TruthFrame t = read_truth_frame(in, f, cams, o.min_visible_fraction, o.bead_diameter_m);
    const auto q0 = static_cast<std::size_t>(set.particle_offset[f]),
               q1 = static_cast<std::size_t>(set.particle_offset[f + 1]);
    const std::vector<Eigen::Vector3d> rec(set.particle_position.begin() + q0,
                                           set.particle_position.begin() + q1);
    const std::vector<std::int32_t> match = match_nearest(rec, t, o.tolerance_m);
    const std::vector<std::int32_t> identity = match_nearest(rec, t, o.track_tolerance_m);
    for (std::size_t i = 0; i < t.id.size(); ++i) {
      if (t.seen[i]) {
        ++s.true_particles;
        if (!t.overlap[i]) seen_frames[t.id[i]].push_back(static_cast<int>(f));
      }
    }
    s.reconstructions += rec.size();
    for (std::size_t r = 0; r < rec.size(); ++r) {
      if (match[r] >= 0 && t.seen[static_cast<std::size_t>(match[r])]) {
        const std::size_t i = static_cast<std::size_t>(match[r]);
        ++s.found;
        const Eigen::Vector3d e = rec[r] - t.position[i];
        sum2 += e.squaredNorm();
        errors.push_back(e.norm());
        for (int a = 0; a < 3; ++a) {
          sum2_axis[a] += e[a] * e[a];
          sum_axis[a] += e[a];
        }
      }
      if (identity[r] < 0) {
        // A ghost is near no tracer at all; one near a tracer that another reconstruction
        // took is a duplicate, not counted as found but not invented either.
        bool near_any = false;
        t.for_each_within(rec[r], o.track_tolerance_m,
                          [&](std::int32_t, double) { near_any = true; });
        if (!near_any) ++s.ghosts;
      }
      const std::int32_t track = set.particle_track[q0 + r];
      if (track < 0) continue;
      ++s.track_points;
      if (identity[r] < 0 || t.overlap[static_cast<std::size_t>(identity[r])]) continue;
      ++s.track_points_on_truth;
      track_id_frames[{track, t.id[static_cast<std::size_t>(identity[r])]}].push_back(
          static_cast<int>(f));
    }
  }
  if (s.found) {
    std::sort(errors.begin(), errors.end());
    const double q[3] = {0.5, 0.9, 0.98};
    for (int k = 0; k < 3; ++k)
      s.error_percentile_m[k] = errors[static_cast<std::size_t>(q[k] * (errors.size() - 1))];
    s.rms_error_m = std::sqrt(sum2 / static_cast<double>(s.found));
    for (int a = 0; a < 3; ++a) {
      s.rms_error_xyz_m[a] = std::sqrt(sum2_axis[a] / s.found);
      s.mean_error_xyz_m[a] = sum_axis[a] / s.found;
    }
  }
  // Tracks: which ids each kept track holds; swapped if more than one (ignoring single stray
  // points, which a duplicate or a neighbour within tolerance can give).
  s.kept_tracks = set.tracks.size();
  std::map<std::int32_t, int> ids_per_track;
  for (const auto& [key, frames] : track_id_frames) {
    if (frames.size() >= 2) ++ids_per_track[key.first];
  }
  std::vector<std::uint8_t> swapped(set.tracks.size(), 0);
  for (const auto& [track, n] : ids_per_track) {
    if (n > 1) {
      swapped[static_cast<std::size_t>(track)] = 1;
      ++s.swapped_tracks;
    }
  }
  std::unordered_map<std::int64_t, std::vector<const std::vector<int>*>> held;  // by clean tracks
  for (const auto& [key, frames] : track_id_frames) {
    if (!swapped[static_cast<std::size_t>(key.first)]) held[key.second].push_back(&frames);
  }
  // A true track is a run of consecutive frames in which its tracer is seen: occlusion (a bead
  // passing over it) ends one.
  for (const auto& [id, frames] : seen_frames) {
    for (std::size_t a = 0; a < frames.size();) {
      std::size_t b = a + 1;
      while (b < frames.size() && frames[b] == frames[b - 1] + 1) ++b;
      const int n = static_cast<int>(b - a);
      const int first = frames[a], last = frames[b - 1];
      a = b;
      if (n < o.min_track_frames) continue;
      ++s.true_tracks;
      const int need =
          std::max(o.min_track_frames, static_cast<int>(std::ceil(o.track_coverage * n - 1e-9)));
      int most = 0;
      for (const std::vector<int>* m : held[id]) {
        most = std::max(most, static_cast<int>(std::count_if(m->begin(), m->end(), [&](int f) {
                          return f >= first && f <= last;
                        })));
      }
      if (most >= need) ++s.tracks_recovered;
    }
  }
  return s;
}

std::string score_text(const PtvScore& s) {
  char buf[1024];
  std::snprintf(
      buf, sizeof buf,
      "frames %zu\n"
      "true particles (tracers each camera sees half of or more) %zu, found %zu (%.2f %%), "
      "position error RMS %.3f mm (x %.3f, y %.3f, z %.3f; bias %.3f, %.3f, %.3f), "
      "50/90/98th percentiles %.3f/%.3f/%.3f mm\n"
      "reconstructions %zu, ghosts %zu (%.2f %%)\n"
      "true tracks %zu, recovered %zu (%.2f %%); kept tracks %zu, with an identity "
      "swap %zu; track points on a tracer %zu of %zu\n",
      s.frames, s.true_particles, s.found, 100.0 * s.found_fraction(), s.rms_error_m * 1e3,
      s.rms_error_xyz_m[0] * 1e3, s.rms_error_xyz_m[1] * 1e3, s.rms_error_xyz_m[2] * 1e3,
      s.mean_error_xyz_m[0] * 1e3, s.mean_error_xyz_m[1] * 1e3, s.mean_error_xyz_m[2] * 1e3,
      s.error_percentile_m[0] * 1e3, s.error_percentile_m[1] * 1e3, s.error_percentile_m[2] * 1e3,
      s.reconstructions, s.ghosts, 100.0 * s.ghost_fraction(), s.true_tracks, s.tracks_recovered,
      100.0 * s.track_fraction(), s.kept_tracks, s.swapped_tracks, s.track_points_on_truth,
      s.track_points);
  return buf;
}

}  // namespace chutelab::ptv
