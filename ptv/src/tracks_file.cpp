#include "chutelab/ptv/tracks_file.hpp"

#include <algorithm>
#include <cmath>

#include "chutelab/core/error.hpp"

namespace chutelab::ptv {

std::size_t TrackSet::points() const {
  std::size_t n = 0;
  for (const Track& t : tracks) n += t.size();
  return n;
}

void write_tracks(H5Writer& out, const TrackSet& s) {
  out.set_attribute("/", "format", std::string(kTracksFormat));
  const std::size_t nt = s.tracks.size(), np = s.points(), nf = static_cast<std::size_t>(s.frames),
                    nc = s.cameras.size();
  std::string names;
  for (std::size_t c = 0; c < nc; ++c) names += (c ? "," : "") + s.cameras[c];
  out.create_group("frames");
  out.set_attribute("frames", "fps", s.fps);
  out.set_attribute("frames", "count", s.frames);
  out.set_attribute("frames", "cameras", names);
  std::vector<double> time(nf);
  for (std::size_t f = 0; f < nf; ++f) time[f] = static_cast<double>(f) / s.fps;
  out.write<double>("frames/time", time, {nf}, {"s", "time of each frame from the first"});
  out.write<std::int32_t>("frames/images", s.images_per_frame, {nf, nc},
                          {"", "particle images detected per frame and camera"});
  out.write<std::int32_t>("frames/particles", s.particles_per_frame, {nf},
                          {"", "particles triangulated per frame (recovered ones included)"});
  out.write<std::int32_t>("frames/recovered", s.recovered_per_frame, {nf},
                          {"", "particles found at the tracks' predictions per frame"});
  std::vector<std::int64_t> first(nt), offset(nt);
  std::vector<std::int32_t> length(nt), track(np);
  std::vector<std::int64_t> frame(np);
  std::vector<double> position(3 * np), triangulated(3 * np);
  std::vector<float> residual(np);
  std::vector<std::uint8_t> flag(np);
  std::size_t k = 0;
  for (std::size_t t = 0; t < nt; ++t) {
    const Track& tr = s.tracks[t];
    CHUTELAB_ASSERT(tr.triangulated.empty() || tr.triangulated.size() == tr.size());
    first[t] = tr.first_frame;
    offset[t] = static_cast<std::int64_t>(k);
    length[t] = static_cast<std::int32_t>(tr.size());
    for (std::size_t i = 0; i < tr.size(); ++i, ++k) {
      track[k] = static_cast<std::int32_t>(t);
      frame[k] = tr.first_frame + static_cast<std::int64_t>(i);
      const Eigen::Vector3d& raw = tr.triangulated.empty() ? tr.position[i] : tr.triangulated[i];
      for (int a = 0; a < 3; ++a) {
        position[3 * k + a] = tr.position[i][a];
        triangulated[3 * k + a] = raw[a];
      }
      residual[k] = tr.residual_px[i];
      flag[k] = tr.flag[i];
    }
  }
  out.write<std::int64_t>("tracks/first_frame", first, {nt}, {"", "frame of each track's start"});
  out.write<std::int32_t>("tracks/length", length, {nt}, {"", "positions of each track"});
  out.write<std::int64_t>("tracks/offset", offset, {nt},
                          {"", "index of each track's first point in points/"});
  out.write<std::int32_t>("points/track", track, {np}, {"", "track of each point"});
  out.write<std::int64_t>("points/frame", frame, {np}, {"", "frame of each point, from 0"});
  out.write<double>("points/position", position, {np, 3},
                    {"m", "x, y, z, chute frame: the track's estimate (--position-smoothing)"});
  out.write<double>("points/triangulated", triangulated, {np, 3},
                    {"m", "x, y, z, chute frame, as triangulated (bridged: the prediction)"});
  out.write<float>("points/residual", residual, {np},
                   {"px", "RMS reprojection residual of the triangulation (NaN: bridged)"});
  const std::size_t nq = s.particle_position.size();
  CHUTELAB_ASSERT(s.particle_triangulated.empty() || s.particle_triangulated.size() == nq);
  std::vector<double> qpos(3 * nq), qraw(3 * nq);
  for (std::size_t i = 0; i < nq; ++i) {
    const Eigen::Vector3d& raw =
        s.particle_triangulated.empty() ? s.particle_position[i] : s.particle_triangulated[i];
    for (int a = 0; a < 3; ++a) {
      qpos[3 * i + a] = s.particle_position[i][a];
      qraw[3 * i + a] = raw[a];
    }
  }
  out.write<std::int64_t>(
      "particles/frame_offset", s.particle_offset, {nf + 1},
      {"", "frame f's particles are rows frame_offset[f] to frame_offset[f+1]"});
  out.write<double>("particles/position", qpos, {nq, 3},
                    {"m", "every particle, x, y, z, chute frame: its track's where it has one"});
  out.write<double>("particles/triangulated", qraw, {nq, 3},
                    {"m", "every particle, x, y, z, chute frame, as triangulated"});
  out.write<float>("particles/residual", s.particle_residual, {nq},
                   {"px", "RMS reprojection residual of the triangulation"});
  out.write<std::uint8_t>("particles/recovered", s.particle_recovered, {nq},
                          {"", "1: found at a track's prediction"});
  out.write<std::int32_t>("particles/track", s.particle_track, {nq},
                          {"", "the kept track it belongs to (-1: none)"});
  out.write<std::uint8_t>("points/flag", flag, {np},
                          {"",
                           "0 measured, 1 bridged (interpolated gap), 2 recovered at a "
                           "prediction"});
}

TrackSet read_tracks(const std::filesystem::path& path) {
  H5Reader in(path);
  const std::string format =
      in.has_attribute("/", "format") ? in.attribute_string("/", "format") : std::string();
  if (format != kTracksFormat && format != kTracksFormatV1)
    throw UserError(
        "this is not a PTV tracks file (no format '" + std::string(kTracksFormat) + "')",
        path.string());
  TrackSet s;
  s.fps = in.attribute_double("frames", "fps");
  s.frames = in.attribute_int("frames", "count");
  const std::string names = in.attribute_string("frames", "cameras");
  for (std::size_t a = 0; a <= names.size();) {
    const std::size_t b = std::min(names.find(',', a), names.size());
    if (b > a) s.cameras.push_back(names.substr(a, b - a));
    a = b + 1;
  }
  if (!(s.fps > 0.0 && std::isfinite(s.fps)) || s.frames < 0)
    throw UserError("holds an invalid frame rate or frame count", path.string());
  const auto nf = s.frames;
  const auto nc = static_cast<std::int64_t>(s.cameras.size());
  s.images_per_frame = in.read<std::int32_t>("frames/images", {nf, nc});
  s.particles_per_frame = in.read<std::int32_t>("frames/particles", {nf});
  s.recovered_per_frame = in.read<std::int32_t>("frames/recovered", {nf});
  s.particle_offset = in.read<std::int64_t>("particles/frame_offset", {nf + 1});
  const auto qpos = in.read<double>("particles/position", {kAnyExtent, 3});
  const auto nq = static_cast<std::int64_t>(qpos.size() / 3);
  if (s.particle_offset.front() != 0 || s.particle_offset.back() != nq ||
      !std::is_sorted(s.particle_offset.begin(), s.particle_offset.end()))
    throw UserError("particles/frame_offset does not index particles/position", path.string());
  // Files written before the tracks were smoothed hold the triangulated positions alone.
  const auto qraw = in.exists("particles/triangulated")
                        ? in.read<double>("particles/triangulated", {nq, 3})
                        : qpos;
  for (std::int64_t i = 0; i < nq; ++i) {
    s.particle_position.emplace_back(qpos[3 * i], qpos[3 * i + 1], qpos[3 * i + 2]);
    s.particle_triangulated.emplace_back(qraw[3 * i], qraw[3 * i + 1], qraw[3 * i + 2]);
  }
  s.particle_residual = in.read<float>("particles/residual", {nq});
  s.particle_recovered = in.read<std::uint8_t>("particles/recovered", {nq});
  s.particle_track = in.read<std::int32_t>("particles/track", {nq});
  const auto first = in.read<std::int64_t>("tracks/first_frame", {kAnyExtent});
  const auto nt = static_cast<std::int64_t>(first.size());
  const auto length = in.read<std::int32_t>("tracks/length", {nt});
  const auto offset = in.read<std::int64_t>("tracks/offset", {nt});
  const auto position = in.read<double>("points/position", {kAnyExtent, 3});
  const auto np = static_cast<std::int64_t>(position.size() / 3);
  const auto raw =
      in.exists("points/triangulated") ? in.read<double>("points/triangulated", {np, 3}) : position;
  const auto residual = in.read<float>("points/residual", {np});
  const auto flag = in.read<std::uint8_t>("points/flag", {np});
  s.tracks.resize(static_cast<std::size_t>(nt));
  for (std::int64_t t = 0; t < nt; ++t) {
    const std::int64_t o = offset[t], n = length[t];
    // Compared without sums, which a damaged offset could overflow.
    if (o < 0 || n < 2 || o > np - n || first[t] < 0 || first[t] > nf - n)
      throw UserError("track " + std::to_string(t) + " lies outside the file's points or frames",
                      path.string());
    Track& tr = s.tracks[static_cast<std::size_t>(t)];
    tr.first_frame = first[t];
    for (std::int64_t i = o; i < o + n; ++i) {
      tr.position.emplace_back(position[3 * i], position[3 * i + 1], position[3 * i + 2]);
      tr.triangulated.emplace_back(raw[3 * i], raw[3 * i + 1], raw[3 * i + 2]);
      if (!tr.position.back().allFinite() || !tr.triangulated.back().allFinite() ||
          flag[i] > kRecovered)
        throw UserError("point " + std::to_string(i) +
                            " has a position that is not a number or "
                            "an unknown flag",
                        path.string());
      tr.residual_px.push_back(residual[i]);
      tr.flag.push_back(flag[i]);
      tr.particle.push_back(-1);
    }
  }
  // Each track point's particle, from the particles' track column.
  for (std::int64_t f = 0; f < nf; ++f) {
    for (std::int64_t q = s.particle_offset[f]; q < s.particle_offset[f + 1]; ++q) {
      const std::int32_t t = s.particle_track[q];
      if (t < 0) continue;
      if (t >= nt || f < first[t] || f >= first[t] + length[t])
        throw UserError("particle " + std::to_string(q) +
                            " names a track that does not cover "
                            "its frame",
                        path.string());
      s.tracks[t].particle[f - first[t]] = static_cast<std::int32_t>(q - s.particle_offset[f]);
    }
  }
  return s;
}

}  // namespace chutelab::ptv
