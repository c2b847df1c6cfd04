// Resampling onto a common grid and the metrics of one comparison (compare.hpp).
#include "chutelab/validate/compare.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>

#include "chutelab/core/error.hpp"

namespace chutelab::validate {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct Weight {
  std::size_t index;
  double weight;
};

// The source columns that make one target column along one axis, with their weights: along an
// axis where the target is at least as coarse as the source, the source centres inside the
// target column, equally; where it is finer (or holds no source centre), linear interpolation
// between the two neighbours of its centre. Empty outside the source.
std::vector<Weight> axis_weights(const std::vector<double>& src, double centre, double lo,
                                 double hi, bool coarser) {
  std::vector<Weight> w;
  if (coarser) {
    const auto a = std::lower_bound(src.begin(), src.end(), lo);
    const auto b = std::lower_bound(src.begin(), src.end(), hi);
    for (auto it = a; it < b; ++it) w.push_back({static_cast<std::size_t>(it - src.begin()), 1.0});
    if (!w.empty()) return w;
  }
  if (src.size() == 1) {
    if (std::abs(centre - src[0]) <= 1e-12) w.push_back({0, 1.0});
    return w;
  }
  if (centre < src.front() - 1e-12 || centre > src.back() + 1e-12) return w;
  std::size_t i =
      static_cast<std::size_t>(std::upper_bound(src.begin(), src.end(), centre) - src.begin());
  i = std::min(i == 0 ? 0 : i - 1, src.size() - 2);
  const double f = std::clamp((centre - src[i]) / (src[i + 1] - src[i]), 0.0, 1.0);
  w.push_back({i, 1.0 - f});
  w.push_back({i + 1, f});
  return w;
}

std::string range_text(const std::vector<double>& c) {
  char s[64];
  std::snprintf(s, sizeof s, "%.3g to %.3g m", c.front(), c.back());
  return s;
}

}  // namespace

std::vector<double> column_edges(const std::vector<double>& c, double single_width) {
  if (c.empty()) return {};
  if (c.size() == 1) return {c[0] - 0.5 * single_width, c[0] + 0.5 * single_width};
  std::vector<double> e(c.size() + 1);
  for (std::size_t i = 1; i < c.size(); ++i) e[i] = 0.5 * (c[i - 1] + c[i]);
  e.front() = c.front() - 0.5 * (c[1] - c[0]);
  e.back() = c.back() + 0.5 * (c.back() - c[c.size() - 2]);
  return e;
}

ColumnField resample(const ColumnField& source, const ColumnGrid& target) {
  ColumnField out;
  out.grid = target;
  const std::size_t tz = target.z.size(), tx = target.x.size(), sx = source.grid.x.size();
  const bool has_sigma = !source.sigma.empty();
  out.value.assign(tz * tx, kNaN);
  if (has_sigma) out.sigma.assign(tz * tx, kNaN);
  if (target.size() == 0) return out;
  const auto ez = column_edges(target.z, target.dz), ex = column_edges(target.x, target.dx);
  const bool coarser_z = target.dz >= source.grid.dz - 1e-12;
  const bool coarser_x = target.dx >= source.grid.dx - 1e-12;
  std::vector<std::vector<Weight>> wx(tx);
  for (std::size_t ix = 0; ix < tx; ++ix) {
    wx[ix] = axis_weights(source.grid.x, target.x[ix], ex[ix], ex[ix + 1], coarser_x);
  }
  for (std::size_t iz = 0; iz < tz; ++iz) {
    const auto wz = axis_weights(source.grid.z, target.z[iz], ez[iz], ez[iz + 1], coarser_z);
    for (std::size_t ix = 0; ix < tx; ++ix) {
      double all = 0.0, wet = 0.0, sum = 0.0, ssum = 0.0;
      for (const Weight& a : wz) {
        for (const Weight& b : wx[ix]) {
          const double w = a.weight * b.weight;
          const std::size_t i = a.index * sx + b.index;
          all += w;
          if (!std::isfinite(source.value[i])) continue;
          wet += w;
          sum += w * source.value[i];
          if (has_sigma) ssum += w * source.sigma[i];
        }
      }
      // Wet when at least half of what it averages is: a column mostly dry stays masked.
      if (all > 0.0 && wet >= 0.5 * all && wet > 0.0) {
        out.value[iz * tx + ix] = sum / wet;
        if (has_sigma) out.sigma[iz * tx + ix] = ssum / wet;
      }
    }
  }
  return out;
}

namespace {

double footprint_average(const ColumnField& f, const std::vector<double>& data, double z, double x,
                         double side) {
  double sum = 0.0;
  std::size_t n = 0;
  const std::size_t nx = f.grid.x.size();
  for (std::size_t iz = 0; iz < f.grid.z.size(); ++iz) {
    if (std::abs(f.grid.z[iz] - z) > 0.5 * side) continue;
    for (std::size_t ix = 0; ix < nx; ++ix) {
      if (std::abs(f.grid.x[ix] - x) > 0.5 * side) continue;
      const std::size_t i = iz * nx + ix;
      if (std::isfinite(f.value[i]) && std::isfinite(data[i])) {
        sum += data[i];
        ++n;
      }
    }
  }
  return n ? sum / static_cast<double>(n) : kNaN;
}

}  // namespace

double footprint_mean(const ColumnField& f, double z, double x, double side) {
  return footprint_average(f, f.value, z, x, side);
}

double footprint_sigma(const ColumnField& f, double z, double x, double side) {
  return f.sigma.empty() ? kNaN : footprint_average(f, f.sigma, z, x, side);
}

std::size_t crop_to_chute(ColumnField& f, double length, double width) {
  const auto keep = [](const std::vector<double>& c, double lo, double hi) {
    std::vector<std::size_t> k;
    for (std::size_t i = 0; i < c.size(); ++i) {
      if (c[i] >= lo - 1e-9 && c[i] <= hi + 1e-9) k.push_back(i);
    }
    return k;
  };
  const auto kz = keep(f.grid.z, 0.0, length), kx = keep(f.grid.x, -0.5 * width, 0.5 * width);
  const std::size_t before = f.value.size(), nx = f.grid.x.size();
  ColumnField c;
  c.grid.dz = f.grid.dz;
  c.grid.dx = f.grid.dx;
  for (std::size_t i : kz) c.grid.z.push_back(f.grid.z[i]);
  for (std::size_t i : kx) c.grid.x.push_back(f.grid.x[i]);
  for (std::size_t iz : kz) {
    for (std::size_t ix : kx) {
      c.value.push_back(f.value[iz * nx + ix]);
      if (!f.sigma.empty()) c.sigma.push_back(f.sigma[iz * nx + ix]);
    }
  }
  f = std::move(c);
  return before - f.value.size();
}

std::vector<double> cross_section_mean(const ColumnField& f) {
  const std::size_t nx = f.grid.x.size();
  std::vector<double> m(f.grid.z.size(), kNaN);
  for (std::size_t iz = 0; iz < m.size(); ++iz) {
    double sum = 0.0;
    std::size_t n = 0;
    for (std::size_t ix = 0; ix < nx; ++ix) {
      const double v = f.value[iz * nx + ix];
      if (std::isfinite(v)) {
        sum += v;
        ++n;
      }
    }
    if (n) m[iz] = sum / static_cast<double>(n);
  }
  return m;
}

Metrics compare_points(const std::vector<PointPair>& points) {
  Metrics m;
  double sum = 0.0, sum2 = 0.0, ref = 0.0, sig = 0.0;
  std::size_t with_sigma = 0, within = 0;
  for (const PointPair& p : points) {
    const bool has_m = std::isfinite(p.measured), has_r = std::isfinite(p.reference);
    if (has_m && !has_r) ++m.measured_only;
    if (!has_m && has_r) ++m.reference_only;
    if (!has_m || !has_r) continue;
    const double d = p.measured - p.reference;
    ++m.compared;
    sum += d;
    sum2 += d * d;
    ref += p.reference;
    if (std::abs(d) >= m.max_abs) {
      m.max_abs = std::abs(d);
      m.max_z = p.z;
      m.max_x = p.x;
    }
    double var = 0.0;
    bool any = false;
    for (double s : {p.sigma_measured, p.sigma_reference}) {
      if (std::isfinite(s)) {
        var += s * s;
        any = true;
      }
    }
    if (any) {
      ++with_sigma;
      sig += std::sqrt(var);
      if (std::abs(d) <= 2.0 * std::sqrt(var)) ++within;
    }
  }
  const double n = static_cast<double>(m.compared);
  m.bias = m.compared ? sum / n : kNaN;
  m.rms = m.compared ? std::sqrt(sum2 / n) : kNaN;
  m.reference_mean = m.compared ? ref / n : kNaN;
  if (!m.compared) m.max_abs = m.max_z = m.max_x = kNaN;
  m.mean_sigma = with_sigma ? sig / static_cast<double>(with_sigma) : kNaN;
  m.within_2sigma =
      with_sigma ? static_cast<double>(within) / static_cast<double>(with_sigma) : kNaN;
  return m;
}

Metrics compare(const ColumnField& measured, const ColumnField& reference) {
  CHUTELAB_ASSERT(measured.grid.z == reference.grid.z && measured.grid.x == reference.grid.x);
  const std::size_t nx = measured.grid.x.size();
  const auto sigma = [](const ColumnField& f, std::size_t i) {
    return f.sigma.empty() ? kNaN : f.sigma[i];
  };
  std::vector<PointPair> points(measured.value.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    points[i] = {measured.value[i],   reference.value[i],      sigma(measured, i),
                 sigma(reference, i), measured.grid.z[i / nx], measured.grid.x[i % nx]};
  }
  return compare_points(points);
}

void require_overlap(const ColumnGrid& a, const std::string& a_name, const std::string& a_path,
                     const ColumnGrid& b, const std::string& b_name) {
  const auto apart = [](const std::vector<double>& p, const std::vector<double>& q) {
    return p.empty() || q.empty() || p.back() < q.front() || q.back() < p.front();
  };
  if (apart(a.z, b.z)) {
    throw UserError("the " + a_name + " grid (z " + range_text(a.z) + ") does not overlap the " +
                        b_name + " grid (z " + range_text(b.z) + ")",
                    a_path);
  }
  if (apart(a.x, b.x)) {
    throw UserError("the " + a_name + " grid (x " + range_text(a.x) + ") does not overlap the " +
                        b_name + " grid (x " + range_text(b.x) + ")",
                    a_path);
  }
}

void require_same_chute(const ChuteDescription& a, const std::string& a_name,
                        const ChuteDescription& b, const std::string& b_name,
                        const std::string& b_path) {
  const auto check = [&](const std::optional<double>& p, const std::optional<double>& q,
                         double tolerance, double scale, const char* what, const char* unit) {
    if (!p || !q || std::abs(*p - *q) <= tolerance) return;
    char s[256];
    std::snprintf(s, sizeof s, "describes another chute than the %s: %s %.4g %s against %.4g %s",
                  a_name.c_str(), what, *q * scale, unit, *p * scale, unit);
    throw UserError(std::string(s) + " (" + b_name + ")", b_path);
  };
  constexpr double kDeg = 180.0 / std::numbers::pi;
  check(a.length_m, b.length_m, 1e-3, 1.0, "length", "m");
  check(a.width_m, b.width_m, 1e-3, 1.0, "width", "m");
  check(a.inclination_rad, b.inclination_rad, 0.1 / kDeg, kDeg, "inclination", "deg");
  check(a.omega_rad_s, b.omega_rad_s, 0.01, 30.0 / std::numbers::pi, "rotation", "rpm");
}

}  // namespace chutelab::validate
