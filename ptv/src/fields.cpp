#include "chutelab/ptv/fields.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>

namespace chutelab::ptv {

std::optional<FieldError> FieldOptions::validate() const {
  const auto positive = [](double v) { return v > 0.0 && std::isfinite(v); };
  if (!positive(chute_length_m))
    return field_error("chute_length_m", chute_length_m, "must be > 0");
  if (!positive(chute_width_m)) return field_error("chute_width_m", chute_width_m, "must be > 0");
  for (int k = 0; k < 2; ++k) {
    if (columns[k] < 1 || columns[k] > 100000)
      return field_error("columns", columns[k], "must be in [1, 100000] per axis");
  }
  for (int k = 0; k < 3; ++k) {
    if (cells[k] < 1 || cells[k] > 100000)
      return field_error("cells", cells[k], "must be in [1, 100000] per axis");
  }
  if (static_cast<double>(cells[0]) * cells[1] * cells[2] > 1e9)
    return field_error("cells", static_cast<double>(cells[0]) * cells[1] * cells[2],
                       "cells are too many: at most 1e9");
  if (!positive(max_height_m)) return field_error("max_height_m", max_height_m, "must be > 0");
  if (!(filter_width_m >= 0.0 && std::isfinite(filter_width_m)))
    return field_error("filter_width_m", filter_width_m, "must be ≥ 0 (0: no filter)");
  if (!positive(bead_diameter_m))
    return field_error("bead_diameter_m", bead_diameter_m, "must be > 0");
  if (smoothing_points < 3 || smoothing_points % 2 == 0 || smoothing_points > 101)
    return field_error("smoothing_points", smoothing_points, "must be odd, in [3, 101]");
  if (smoothing_order < 1 || smoothing_order >= smoothing_points || smoothing_order > 4)
    return field_error("smoothing_order", smoothing_order,
                       "must be in [1, 4] and below the window's points");
  if (min_tracks < 1) return field_error("min_tracks", min_tracks, "must be ≥ 1");
  return std::nullopt;
}

namespace {

int bin(double v, double lo, double hi, int n) {
  const double f = (v - lo) / (hi - lo);
  if (!(f >= 0.0 && f < 1.0)) return -1;
  return std::min(n - 1, static_cast<int>(f * n));
}

std::vector<double> centres(double lo, double hi, int n) {
  std::vector<double> c(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) c[i] = lo + (i + 0.5) * (hi - lo) / n;
  return c;
}

// Gaussian of standard deviation `sigma` (in cells) over the values of one line, skipping
// masked cells and renormalising (normalised convolution).
void gaussian_along(std::vector<double>& v, const std::vector<std::uint8_t>& masked,
                    std::size_t first, std::size_t stride, int n, double sigma) {
  if (sigma <= 0.0) return;
  const int reach = static_cast<int>(std::min<double>(n, std::ceil(3.0 * sigma)));
  std::vector<double> out(static_cast<std::size_t>(n), std::nan(""));
  for (int i = 0; i < n; ++i) {
    if (masked[first + i * stride]) continue;
    double sum = 0.0, weight = 0.0;
    for (int k = std::max(0, i - reach); k <= std::min(n - 1, i + reach); ++k) {
      const std::size_t at = first + k * stride;
      if (masked[at]) continue;
      const double w = std::exp(-0.5 * (k - i) * (k - i) / (sigma * sigma));
      sum += w * v[at];
      weight += w;
    }
    out[i] = sum / weight;
  }
  for (int i = 0; i < n; ++i) v[first + i * stride] = out[i];
}

}  // namespace

SurfaceFields surface_fields(const TrackSet& set, const FieldOptions& o) {
  SurfaceFields f;
  const double z0 = 0.0, z1 = o.chute_length_m, x0 = -0.5 * o.chute_width_m,
               x1 = 0.5 * o.chute_width_m;
  const int vz = o.columns[0], vx = o.columns[1];
  const int hz = o.cells[0], hx = o.cells[1], hy = o.cells[2];
  f.velocity_z_m = centres(z0, z1, vz);
  f.velocity_x_m = centres(x0, x1, vx);
  f.height_z_m = centres(z0, z1, hz);
  f.height_x_m = centres(x0, x1, hx);
  const std::size_t nv = static_cast<std::size_t>(vz) * vx, nh = static_cast<std::size_t>(hz) * hx;
  std::vector<Eigen::Vector3d> sum(nv, Eigen::Vector3d::Zero()), sum2(nv, Eigen::Vector3d::Zero());
  f.velocity_points.assign(nv, 0);
  f.velocity_tracks.assign(nv, 0);
  std::vector<std::int32_t> histogram(nh * hy, 0);
  f.height_tracks.assign(nh, 0);
  std::vector<std::int64_t> last_v(nv, -1), last_h(nh, -1);
  for (std::size_t t = 0; t < set.tracks.size(); ++t) {
    // From the triangulated positions: the filter of §4.5 is this one, not on top of the
    // tracks' own smoothing.
    const Track& tr = set.tracks[t];
    const SmoothedTrack s = smooth_track(tr.triangulated.empty() ? tr.position : tr.triangulated,
                                         tr.flag, set.fps, o.smoothing_points, o.smoothing_order);
    for (std::size_t i = 0; i < s.position.size(); ++i) {
      const Eigen::Vector3d& p = s.position[i];
      const int iz = bin(p.z(), z0, z1, vz), ix = bin(p.x(), x0, x1, vx);
      if (iz >= 0 && ix >= 0 && s.velocity[i].allFinite()) {
        const std::size_t c = static_cast<std::size_t>(iz) * vx + ix;
        sum[c] += s.velocity[i];
        sum2[c] += s.velocity[i].cwiseProduct(s.velocity[i]);
        ++f.velocity_points[c];
        if (last_v[c] != static_cast<std::int64_t>(t)) {
          ++f.velocity_tracks[c];
          last_v[c] = static_cast<std::int64_t>(t);
        }
      }
      const int jz = bin(p.z(), z0, z1, hz), jx = bin(p.x(), x0, x1, hx),
                jy = bin(p.y(), 0.0, o.max_height_m, hy);
      if (jz >= 0 && jx >= 0 && jy >= 0) {
        const std::size_t c = static_cast<std::size_t>(jz) * hx + jx;
        ++histogram[c * hy + jy];
        if (last_h[c] != static_cast<std::int64_t>(t)) {
          ++f.height_tracks[c];
          last_h[c] = static_cast<std::int64_t>(t);
        }
      }
    }
  }
  f.velocity.assign(3 * nv, std::nan(""));
  f.velocity_sigma.assign(3 * nv, std::nan(""));
  for (std::size_t c = 0; c < nv; ++c) {
    const double n = f.velocity_points[c];
    if (f.velocity_tracks[c] < o.min_tracks) continue;
    for (int a = 0; a < 3; ++a) {
      const double mean = sum[c][a] / n;
      const double var = std::max(0.0, sum2[c][a] / n - mean * mean);
      f.velocity[3 * c + a] = mean;
      // Points of one track are not independent: the tracks are the samples.
      f.velocity_sigma[3 * c + a] = std::sqrt(var / f.velocity_tracks[c]);
    }
  }
  // Bed height: the fullest height bin of each column, after smoothing its histogram.
  const double cell_y = o.max_height_m / hy;
  const double sigma_bins = o.bead_diameter_m / 6.0 / cell_y;
  const int reach = static_cast<int>(std::min<double>(hy, std::ceil(3.0 * sigma_bins)));
  f.bed_height_raw.assign(nh, std::nan(""));
  f.bed_height_sigma.assign(nh, std::nan(""));
  f.masked.assign(nh, 1);
  std::vector<double> smooth(static_cast<std::size_t>(hy));
  for (std::size_t c = 0; c < nh; ++c) {
    if (f.height_tracks[c] < o.min_tracks) continue;
    const std::int32_t* h = histogram.data() + c * hy;
    int best = 0;
    for (int y = 0; y < hy; ++y) {
      double s = 0.0;
      for (int k = std::max(0, y - reach); k <= std::min(hy - 1, y + reach); ++k)
        s += h[k] * std::exp(-0.5 * (k - y) * (k - y) / (sigma_bins * sigma_bins));
      smooth[y] = s;
      if (s > smooth[best]) best = y;
    }
    const double peak = (best + 0.5) * cell_y;
    // Spread about the peak, within half a diameter (the top layer), over √tracks.
    double n = 0.0, s2 = 0.0;
    for (int y = 0; y < hy; ++y) {
      const double at = (y + 0.5) * cell_y;
      if (std::abs(at - peak) > 0.5 * o.bead_diameter_m) continue;
      n += h[y];
      s2 += h[y] * (at - peak) * (at - peak);
    }
    f.bed_height_raw[c] = peak;
    f.bed_height_sigma[c] = n > 0 ? std::sqrt(s2 / n / f.height_tracks[c]) : std::nan("");
    f.masked[c] = 0;
  }
  f.bed_height = f.bed_height_raw;
  // FWHM → σ, in cells along z.
  const double sigma_cells =
      o.filter_width_m / (2.0 * std::sqrt(2.0 * std::numbers::ln2)) / (o.chute_length_m / hz);
  for (int ix = 0; ix < hx; ++ix)
    gaussian_along(f.bed_height, f.masked, static_cast<std::size_t>(ix),
                   static_cast<std::size_t>(hx), hz, sigma_cells);
  return f;
}

void write_fields(H5Writer& out, const SurfaceFields& f, const FieldOptions& o) {
  out.set_attribute("/", "format", std::string(kFieldsFormat));
  const std::size_t vz = f.velocity_z_m.size(), vx = f.velocity_x_m.size();
  const std::size_t hz = f.height_z_m.size(), hx = f.height_x_m.size();
  out.write<double>("velocity/z", f.velocity_z_m, {vz}, {"m", "column centres along the chute"});
  out.write<double>("velocity/x", f.velocity_x_m, {vx}, {"m", "column centres across the chute"});
  out.write<double>("velocity/mean", f.velocity, {vz, vx, 3},
                    {"m/s", "surface velocity vx, vy, vz per column (NaN: too few tracks)"});
  out.write<double>("velocity/sigma", f.velocity_sigma, {vz, vx, 3},
                    {"m/s", "standard error of the mean (track spread over √tracks)"});
  out.write<std::int32_t>("velocity/points", f.velocity_points, {vz, vx},
                          {"", "track points averaged per column"});
  out.write<std::int32_t>("velocity/tracks", f.velocity_tracks, {vz, vx},
                          {"", "tracks through each column"});
  out.write<double>("bed_height/z", f.height_z_m, {hz}, {"m", "column centres along the chute"});
  out.write<double>("bed_height/x", f.height_x_m, {hx}, {"m", "column centres across the chute"});
  out.write<double>("bed_height/raw", f.bed_height_raw, {hz, hx},
                    {"m", "height of maximum track density per column (NaN: masked)"});
  out.write<double>("bed_height/filtered", f.bed_height, {hz, hx},
                    {"m", "after the Gaussian filter along the chute (NaN: masked)"});
  out.write<double>("bed_height/sigma", f.bed_height_sigma, {hz, hx},
                    {"m", "uncertainty: spread of track heights about the peak over √tracks"});
  out.write<std::int32_t>("bed_height/tracks", f.height_tracks, {hz, hx},
                          {"", "tracks through each column"});
  out.write<std::uint8_t>("bed_height/masked", f.masked, {hz, hx},
                          {"", "1: fewer tracks than min_tracks"});
  out.set_attribute("bed_height", "filter_fwhm_m", o.filter_width_m);
  out.set_attribute("bed_height", "cells_in_height", static_cast<std::int64_t>(o.cells[2]));
  out.set_attribute("bed_height", "max_height_m", o.max_height_m);
  out.set_attribute("/", "chute_length_m", o.chute_length_m);
  out.set_attribute("/", "chute_width_m", o.chute_width_m);
  if (o.inclination_rad) out.set_attribute("/", "inclination_rad", *o.inclination_rad);
  if (o.omega_rad_s) out.set_attribute("/", "omega_rad_s", *o.omega_rad_s);
  out.set_attribute("/", "bead_diameter_m", o.bead_diameter_m);
}

}  // namespace chutelab::ptv
