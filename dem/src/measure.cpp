#include "chutelab/dem/measure.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>

#include "chutelab/core/error.hpp"
#include "chutelab/core/outputs.hpp"
#include "chutelab/core/progress.hpp"
#include "chutelab/core/run_context.hpp"

namespace chutelab::dem {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Bins make_bins(double lo, double hi, double width) {
  Bins b;
  b.lo = lo;
  b.width = width;
  b.count = std::max(1, static_cast<int>(std::ceil((hi - lo) / width - 1e-9)));
  return b;
}

// Bins across the chute, symmetric about the centreline (a column straddles x = 0 or has it as
// an edge, as the thesis' centreline profiles do).
Bins symmetric_bins(double half, double width) {
  Bins b;
  b.width = width;
  b.count = 2 * std::max(1, static_cast<int>(std::ceil(half / width - 1e-9)));
  b.lo = -0.5 * b.count * width;
  return b;
}

// Grids beyond this many cell-species values are a mistake (a cell of a micrometre).
constexpr double kMaxCellValues = 5e7;

// The cumulative mass of a history at time t (the last entry at or before it; 0 before).
// Before the first entry, the first (a restarted run's history starts at its restart).
double cumulative_at(const std::vector<double>& t, const std::vector<double>& m, double at) {
  const auto it = std::upper_bound(t.begin(), t.end(), at + 1e-12);
  if (it == t.begin()) return m.empty() ? 0.0 : m.front();
  return m[static_cast<std::size_t>(it - t.begin()) - 1];
}

double ratio(double a, double b) {
  return b > 0.0 ? a / b : kNaN;
}

}  // namespace

std::optional<FieldError> validate(const MeasureOptions& o) {
  for (const auto& [field, v] : {std::pair{"column_dz_m", o.column_dz_m},
                                 {"column_dx_m", o.column_dx_m},
                                 {"cell_m", o.cell_m},
                                 {"sensor_diameter_m", o.sensor_diameter_m},
                                 {"steady_span_s", o.steady_span_s},
                                 {"steady_tolerance", o.steady_tolerance},
                                 {"landing_bin_m", o.landing_bin_m}}) {
    if (!(v > 0.0 && std::isfinite(v))) return field_error(field, v, "must be finite and > 0");
  }
  if (o.top_count < 1) return field_error("top_count", o.top_count, "must be ≥ 1");
  if (o.window && !(o.window->first < o.window->second)) {
    return FieldError{"window", "must be T0,T1 with T0 < T1"};
  }
  return std::nullopt;
}

double ChuteExtent::width_at(double y) const {
  if (!semi_cylindrical || y >= radius_m) return 2.0 * half_width_m;
  const double h = radius_m - std::max(0.0, y);
  return 2.0 * std::sqrt(std::max(0.0, radius_m * radius_m - h * h));
}

double ChuteExtent::floor_at(double x) const {
  double base = 0.0;
  if (semi_cylindrical) {
    const double u = std::min(std::abs(x), radius_m);
    base = radius_m - std::sqrt(std::max(0.0, radius_m * radius_m - u * u));
  }
  return base + rough_diameter_m;
}

int Bins::index(double v) const {
  const double k = std::floor((v - lo) / width);
  return k >= 0.0 && k < count ? static_cast<int>(k) : -1;
}

MeasureAccumulator::MeasureAccumulator(const MeasureOptions& o, const ChuteExtent& c,
                                       const std::vector<Species>& species)
    : o_(o), chute_(c), species_(species) {
  Measurements& m = m_;
  m.column_z = make_bins(0.0, c.length_m, o.column_dz_m);
  m.column_x = symmetric_bins(c.half_width_m, o.column_dx_m);
  m.cell_z = make_bins(0.0, c.length_m, o.cell_m);
  m.cell_x = symmetric_bins(c.half_width_m, o.cell_m);
  m.cell_y = make_bins(0.0, c.top_m, o.cell_m);
  const double values = 7.0 * (1.0 + static_cast<double>(species.size())) * m.cell_z.count *
                        m.cell_y.count * m.cell_x.count;
  if (values > kMaxCellValues) {
    throw FieldUserError(field_error("cell_m", o.cell_m,
                                     "m makes " + format_number(values / 7.0) +
                                         " cell values; at most " +
                                         format_number(kMaxCellValues / 7.0)));
  }
  if (static_cast<double>(m.column_z.count) * m.column_x.count > 1e7) {
    throw FieldUserError({"column_dz_m", "makes more than 10^7 columns"});
  }
  const auto columns = static_cast<std::size_t>(m.column_z.count * m.column_x.count);
  const auto cells = static_cast<std::size_t>(m.cell_z.count) * m.cell_y.count * m.cell_x.count;
  const auto zy = static_cast<std::size_t>(m.cell_z.count * m.cell_y.count);
  const auto nz = static_cast<std::size_t>(m.cell_z.count);
  for (auto* v : {&sum_com_, &m.column_count, &sum_top_vx_, &sum_top_vy_, &sum_top_vz_,
                  &top_snapshots_, &m.bed_height}) {
    v->assign(columns, 0.0);
  }
  for (double f : o.sensor_from_left) sensor_x_.push_back(c.half_width_m * (1.0 - 2.0 * f));
  sensor_sum_.assign(sensor_x_.size() * static_cast<std::size_t>(m.column_z.count), 0.0);
  sensor_n_ = sensor_sum_;
  for (auto* v : {&sum_theta_x_, &sum_theta_y_, &sum_theta_z_, &sum_cells_}) v->assign(cells, 0.0);
  for (auto* v : {&sum_vz_zy_, &n_zy_, &volume_zy_}) v->assign(zy, 0.0);
  const std::size_t S = species.size();
  for (auto* v : {&species_y_, &species_n_, &species_theta_sum_, &species_theta_n_}) {
    v->assign(S * nz, 0.0);
  }
  // α compares the two mobile species, light over heavy (eq. 5.6).
  std::vector<int> mobile;
  for (std::size_t s = 0; s < S; ++s) {
    if (!species[s].fixed) mobile.push_back(static_cast<int>(s));
  }
  if (mobile.size() == 2) {
    const bool first_light = species[mobile[0]].mass() <= species[mobile[1]].mass();
    m.light = first_light ? mobile[0] : mobile[1];
    m.heavy = first_light ? mobile[1] : mobile[0];
  }
}

void MeasureAccumulator::add(const Snapshot& snap) {
  Measurements& m = m_;
  const std::size_t n = snap.id.size(), S = species_.size();
  const int ncx = m.column_x.count, ncz = m.column_z.count;
  const int nx = m.cell_x.count, ny = m.cell_y.count, nz = m.cell_z.count;
  const auto pos = [&](std::size_t i, int a) { return snap.position[3 * i + a]; };
  const auto vel = [&](std::size_t i, int a) { return snap.velocity[3 * i + a]; };
  // Columns: each mobile particle's column, then per column its mean height and top N.
  std::vector<std::vector<std::size_t>>& in_column = in_column_;
  in_column.resize(static_cast<std::size_t>(ncx * ncz));
  for (auto& list : in_column) list.clear();
  // Cells: count, Σv, Σv² per cell, for the whole mixture and per species.
  const auto cells = static_cast<std::size_t>(nz) * ny * nx;
  std::vector<double>&cn = cn_, &cs = cs_, &cq = cq_, &sn = sn_, &ss = ss_, &sq = sq_;
  cn.assign(cells, 0.0);
  cs.assign(3 * cells, 0.0);
  cq.assign(3 * cells, 0.0);
  sn.assign(S * cells, 0.0);
  ss.assign(3 * S * cells, 0.0);
  sq.assign(3 * S * cells, 0.0);
  const double sensor_cell = o_.sensor_diameter_m / 5.0, half = 0.5 * o_.sensor_diameter_m;
  // Per snapshot: the highest top in each sensor cell, [sensor][column z][5 × 5]; an empty
  // cell reads the floor under it.
  std::vector<double>& sensor_top = sensor_top_;
  sensor_top.resize(sensor_x_.size() * static_cast<std::size_t>(ncz) * 25);
  for (std::size_t k = 0; k < sensor_x_.size(); ++k) {
    for (int b = 0; b < ncz; ++b) {
      for (int c = 0; c < 25; ++c) {
        const double x = sensor_x_[k] - half + (c % 5 + 0.5) * sensor_cell;
        sensor_top[(k * ncz + b) * 25 + c] = chute_.floor_at(x);
      }
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    const Species& sp = species_[static_cast<std::size_t>(snap.species[i])];
    if (sp.fixed) continue;
    const double x = pos(i, 0), y = pos(i, 1), z = pos(i, 2);
    const int kx = m.column_x.index(x), kz = m.column_z.index(z);
    if (kx >= 0 && kz >= 0) in_column[static_cast<std::size_t>(kz * ncx + kx)].push_back(i);
    const int cx = m.cell_x.index(x), cy = m.cell_y.index(y), cz = m.cell_z.index(z);
    if (cz >= 0) {
      const auto s = static_cast<std::size_t>(snap.species[i]);
      species_y_[s * nz + cz] += y;
      species_n_[s * nz + cz] += 1.0;
      if (cy >= 0) {
        const auto zy = static_cast<std::size_t>(cz * ny + cy);
        sum_vz_zy_[zy] += vel(i, 2);
        n_zy_[zy] += 1.0;
        volume_zy_[zy] += sp.volume();
      }
      if (cx >= 0 && cy >= 0) {
        const std::size_t c = (static_cast<std::size_t>(cz) * ny + cy) * nx + cx;
        cn[c] += 1.0;
        sn[s * cells + c] += 1.0;
        for (int a = 0; a < 3; ++a) {
          const double v = vel(i, a);
          cs[3 * c + a] += v;
          cq[3 * c + a] += v * v;
          ss[3 * (s * cells + c) + a] += v;
          sq[3 * (s * cells + c) + a] += v * v;
        }
      }
    }
    // Sensors: 5 × 5 cells of the sensor's span, centred on (x_s, each column z).
    for (std::size_t k = 0; k < sensor_x_.size(); ++k) {
      const double u = x - (sensor_x_[k] - half);
      if (u < 0.0 || u >= o_.sensor_diameter_m) continue;
      const int ix = std::min(4, static_cast<int>(u / sensor_cell));
      const int first = std::max(0, m.column_z.index(z - half));
      for (int b = first; b < ncz; ++b) {
        const double w = z - (m.column_z.centre(b) - half);
        if (w < 0.0) break;
        if (w >= o_.sensor_diameter_m) continue;
        const int iz = std::min(4, static_cast<int>(w / sensor_cell));
        double& top = sensor_top[(k * static_cast<std::size_t>(ncz) + b) * 25 + iz * 5 + ix];
        top = std::max(top, y + sp.radius());
      }
    }
  }
  for (std::size_t k = 0; k < sensor_x_.size(); ++k) {
    for (int b = 0; b < ncz; ++b) {
      double sum = 0.0;
      for (int c = 0; c < 25; ++c) sum += sensor_top[(k * ncz + b) * 25 + c];
      sensor_sum_[k * ncz + b] += sum / 25.0;
      sensor_n_[k * ncz + b] += 1.0;
    }
  }
  // Columns: COM height and the mean state of the topmost N.
  for (std::size_t c = 0; c < in_column.size(); ++c) {
    auto& list = in_column[c];
    if (list.empty()) continue;
    double y_sum = 0.0, d_sum = 0.0;
    for (std::size_t i : list) {
      y_sum += pos(i, 1);
      d_sum += species_[static_cast<std::size_t>(snap.species[i])].diameter_m;
    }
    const double count = static_cast<double>(list.size());
    // 2·COM − d/2 per snapshot (§4.5), with the column's mean diameter, above the floor b:
    // a layer from b to h has its COM at (b + h)/2 and its top centres at h − d/2.
    const double floor = chute_.floor_at(m.column_x.centre(static_cast<int>(c) % ncx));
    sum_com_[c] += 2.0 * y_sum / count - floor - 0.5 * d_sum / count;
    m.column_count[c] += count;
    const std::size_t top = std::min<std::size_t>(list.size(), o_.top_count);
    std::nth_element(list.begin(), list.begin() + static_cast<std::ptrdiff_t>(top - 1), list.end(),
                     [&](std::size_t a, std::size_t b) { return pos(a, 1) > pos(b, 1); });
    double vx = 0.0, vy = 0.0, vz = 0.0;
    for (std::size_t q = 0; q < top; ++q) {
      vx += vel(list[q], 0);
      vy += vel(list[q], 1);
      vz += vel(list[q], 2);
    }
    sum_top_vx_[c] += vx / top;
    sum_top_vy_[c] += vy / top;
    sum_top_vz_[c] += vz / top;
    top_snapshots_[c] += 1.0;
  }
  // Granular temperature of each cell about its own mean (eq. 5.3, 5.4), weighted by its count
  // when averaged in time; cells of one particle have none.
  for (std::size_t c = 0; c < cells; ++c) {
    const double N = cn[c];
    if (N < 2.0) continue;
    double* sums[3] = {&sum_theta_x_[c], &sum_theta_y_[c], &sum_theta_z_[c]};
    for (int a = 0; a < 3; ++a) {
      const double mean = cs[3 * c + a] / N;
      *sums[a] += N * std::max(0.0, cq[3 * c + a] / N - mean * mean);
    }
    sum_cells_[c] += N;
  }
  for (std::size_t s = 0; s < S; ++s) {
    for (std::size_t c = 0; c < cells; ++c) {
      const double N = sn[s * cells + c];
      if (N < 2.0) continue;
      double theta = 0.0;
      for (int a = 0; a < 3; ++a) {
        const double mean = ss[3 * (s * cells + c) + a] / N;
        theta += std::max(0.0, sq[3 * (s * cells + c) + a] / N - mean * mean) / 3.0;  // (5.5)
      }
      const std::size_t z = c / (static_cast<std::size_t>(nx) * ny);
      species_theta_sum_[s * nz + z] += N * theta;
      species_theta_n_[s * nz + z] += N;
    }
  }
  ++m.snapshots;
}

Measurements MeasureAccumulator::finish() const {
  Measurements m = m_;
  const double T = static_cast<double>(m.snapshots);
  for (std::size_t c = 0; c < m.bed_height.size(); ++c) {
    const double k = top_snapshots_[c];
    m.bed_height[c] = ratio(sum_com_[c], k);
    m.column_count[c] = T > 0 ? m.column_count[c] / T : 0.0;
    m.surface_vx.push_back(ratio(sum_top_vx_[c], k));
    m.surface_vy.push_back(ratio(sum_top_vy_[c], k));
    m.surface_vz.push_back(ratio(sum_top_vz_[c], k));
  }
  for (std::size_t k = 0; k < sensor_sum_.size(); ++k) {
    m.sensor_height.push_back(ratio(sensor_sum_[k], sensor_n_[k]));
  }
  m.sensor_x = sensor_x_;
  const int nx = m.cell_x.count, ny = m.cell_y.count, nz = m.cell_z.count;
  for (std::size_t c = 0; c < sum_cells_.size(); ++c) {
    const double N = sum_cells_[c];
    m.theta_x.push_back(ratio(sum_theta_x_[c], N));
    m.theta_y.push_back(ratio(sum_theta_y_[c], N));
    m.theta_z.push_back(ratio(sum_theta_z_[c], N));
    m.theta.push_back(ratio(sum_theta_x_[c] + sum_theta_y_[c] + sum_theta_z_[c], 3.0 * N));
    m.cell_count.push_back(T > 0 ? N / T : 0.0);
  }
  for (int z = 0; z < nz; ++z) {
    double tx = 0.0, ty = 0.0, tz = 0.0, N = 0.0;
    for (int c = z * ny * nx; c < (z + 1) * ny * nx; ++c) {
      tx += sum_theta_x_[static_cast<std::size_t>(c)];
      ty += sum_theta_y_[static_cast<std::size_t>(c)];
      tz += sum_theta_z_[static_cast<std::size_t>(c)];
      N += sum_cells_[static_cast<std::size_t>(c)];
    }
    m.theta_mean.push_back(ratio(tx + ty + tz, 3.0 * N));
    m.anisotropy.push_back(ratio(tz, ty));
    for (int y = 0; y < ny; ++y) {
      const auto zy = static_cast<std::size_t>(z * ny + y);
      m.profile_vz.push_back(ratio(sum_vz_zy_[zy], n_zy_[zy]));
      const double slab = chute_.width_at(m.cell_y.centre(y)) * m.cell_z.width * m.cell_y.width;
      m.profile_solid_fraction.push_back(T > 0 && slab > 0 ? volume_zy_[zy] / (T * slab) : kNaN);
    }
  }
  const std::size_t S = species_.size();
  for (std::size_t s = 0; s < S; ++s) {
    for (int z = 0; z < nz; ++z) {
      m.species_com.push_back(ratio(species_y_[s * nz + z], species_n_[s * nz + z]));
      m.species_theta.push_back(
          ratio(species_theta_sum_[s * nz + z], species_theta_n_[s * nz + z]));
    }
  }
  for (int z = 0; z < nz && m.light >= 0; ++z) {
    const auto l = static_cast<std::size_t>(m.light), d = static_cast<std::size_t>(m.heavy);
    m.alpha.push_back(ratio(species_[l].mass() * m.species_theta[l * nz + z],
                            species_[d].mass() * m.species_theta[d * nz + z]));
    m.com_difference.push_back(m.species_com[l * nz + z] - m.species_com[d * nz + z]);
  }
  return m;
}

FlowHistory read_flow_history(const H5Reader& in) {
  FlowHistory h;
  if (in.exists("chute/inflow/time")) {
    h.fed_t = in.read<double>("chute/inflow/time", {kAnyExtent});
    h.fed_kg = in.read<double>("chute/inflow/mass", {kAnyExtent});
  }
  if (in.exists("chute/outflow/time")) {
    h.drained_t = in.read<double>("chute/outflow/time", {kAnyExtent});
    h.drained_kg = in.read<double>("chute/outflow/mass", {kAnyExtent});
  }
  return h;
}

std::pair<double, double> steady_window(const FlowHistory& h, double t_first, double t_last,
                                        const MeasureOptions& o, bool* steady) {
  *steady = false;
  if (h.fed_t.empty() || h.drained_t.empty()) return {t_first, t_last};
  // Checked on the drain's own times, every step of its history.
  for (double t : h.drained_t) {
    if (t < t_first + o.steady_span_s || t > t_last) continue;
    const double fed =
        cumulative_at(h.fed_t, h.fed_kg, t) - cumulative_at(h.fed_t, h.fed_kg, t - o.steady_span_s);
    const double drained = cumulative_at(h.drained_t, h.drained_kg, t) -
                           cumulative_at(h.drained_t, h.drained_kg, t - o.steady_span_s);
    if (fed > 0.0 && std::abs(drained - fed) <= o.steady_tolerance * fed) {
      *steady = true;
      return {t, t_last};
    }
  }
  return {0.5 * (t_first + t_last), t_last};
}

ChuteExtent read_chute_extent(const H5Reader& in) {
  ChuteExtent c;
  if (!in.exists("chute")) {
    throw UserError("not a chute run: no /chute group (measurements need the chute's extent)",
                    in.path().string());
  }
  c.length_m = in.attribute_double("chute", "length_m");
  c.half_width_m = in.attribute_double("chute", "half_width_m");
  c.top_m = in.attribute_double("chute", "top_m");
  c.semi_cylindrical = in.attribute_string("chute", "shape") == "semi_cylindrical";
  c.radius_m = c.semi_cylindrical ? c.half_width_m : 0.0;
  c.rough_diameter_m = in.attribute_double("chute", "rough_diameter_m");
  return c;
}

namespace {

// The landings of the particles that left past the end within the window (§6.2, Figs. 6.4–6.14:
// P(r) per species).
void add_landings(const H5Reader& in, const MeasureOptions& o, std::size_t species,
                  Measurements& m) {
  if (!in.exists("chute/exits/landing_radius")) return;
  const auto t = in.read<double>("chute/exits/time", {kAnyExtent});
  const auto n = static_cast<std::int64_t>(t.size());
  const auto s = in.read<std::int32_t>("chute/exits/species", {n});
  const auto spilled = in.read<std::int32_t>("chute/exits/spilled", {n});
  const auto r = in.read<double>("chute/exits/landing_radius", {n});
  std::vector<std::size_t> used;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (std::size_t k = 0; k < t.size(); ++k) {
    if (t[k] < m.t0 || t[k] > m.t1 || spilled[k] || !std::isfinite(r[k])) continue;
    used.push_back(k);
    lo = std::min(lo, r[k]);
    hi = std::max(hi, r[k]);
  }
  m.landing_count.assign(species, 0.0);
  if (used.empty()) return;
  const double w = o.landing_bin_m;
  m.landing = make_bins(std::floor(lo / w) * w, std::floor(hi / w) * w + w, w);
  m.landing_density.assign(species * static_cast<std::size_t>(m.landing.count), 0.0);
  for (std::size_t k : used) {
    const auto sp = static_cast<std::size_t>(s[k]);
    const int b = std::clamp(m.landing.index(r[k]), 0, m.landing.count - 1);
    m.landing_density[sp * m.landing.count + b] += 1.0;
    m.landing_count[sp] += 1.0;
  }
  for (std::size_t sp = 0; sp < species; ++sp) {
    for (int b = 0; b < m.landing.count; ++b) {
      double& p = m.landing_density[sp * m.landing.count + b];
      p = m.landing_count[sp] > 0 ? p / (m.landing_count[sp] * w) : kNaN;
    }
  }
}

}  // namespace

Measurements measure_run(const std::filesystem::path& path, const MeasureOptions& o) {
  if (const auto e = validate(o)) throw FieldUserError(*e);
  const RunReader run(path);
  const H5Reader in(path);
  const ChuteExtent chute = read_chute_extent(in);
  if (run.snapshot_count() == 0) throw UserError("the run has no snapshots", path.string());
  const double t_first = run.time(0), t_last = run.time(run.snapshot_count() - 1);
  const FlowHistory history = read_flow_history(in);
  bool steady = false;
  std::pair<double, double> window;
  if (o.window) {
    window = *o.window;
    if (window.second < t_first || window.first > t_last) {
      char text[160];
      std::snprintf(text, sizeof text,
                    "[%.6g, %.6g] s holds no snapshot: the run has %.6g to %.6g s", window.first,
                    window.second, t_first, t_last);
      throw FieldUserError({"window", text});
    }
    // The rates are over the part of the window the run covers.
    window = {std::max(window.first, t_first), std::min(window.second, t_last)};
  } else {
    window = steady_window(history, t_first, t_last, o, &steady);
  }
  MeasureAccumulator acc(o, chute, run.species());
  std::vector<std::size_t> used;
  for (std::size_t k = 0; k < run.snapshot_count(); ++k) {
    const double t = run.time(k);
    if (t >= window.first - 1e-12 && t <= window.second + 1e-12) used.push_back(k);
  }
  Progress progress("measure", used.size(), "snapshots");
  for (std::size_t k : used) {
    acc.add(run.read(k));
    progress.advance(1);
  }
  progress.finish();
  Measurements m = acc.finish();
  m.t0 = window.first;
  m.t1 = window.second;
  m.steady = steady;
  m.window_given = o.window.has_value();
  const double span = window.second - window.first;
  const auto rate = [&](const std::vector<double>& t, const std::vector<double>& kg) {
    if (t.empty() || !(span > 0.0)) return kNaN;
    return (cumulative_at(t, kg, window.second) - cumulative_at(t, kg, window.first)) / span;
  };
  m.fed_kg_s = rate(history.fed_t, history.fed_kg);
  m.drained_kg_s = rate(history.drained_t, history.drained_kg);
  add_landings(in, o, run.species().size(), m);
  return m;
}

void write_measurements(H5Writer& out, const Measurements& m, const std::string& g) {
  out.create_group(g);
  out.set_attribute(g, "t0_s", m.t0);
  out.set_attribute(g, "t1_s", m.t1);
  out.set_attribute(g, "steady", static_cast<std::int64_t>(m.steady ? 1 : 0));
  out.set_attribute(g, "window_given", static_cast<std::int64_t>(m.window_given ? 1 : 0));
  out.set_attribute(g, "snapshots", static_cast<std::int64_t>(m.snapshots));
  out.set_attribute(g, "fed_kg_s", m.fed_kg_s);
  out.set_attribute(g, "drained_kg_s", m.drained_kg_s);
  const auto grid = [&](const std::string& name, const Bins& b) {
    std::vector<double> centres;
    for (int k = 0; k < b.count; ++k) centres.push_back(b.centre(k));
    out.write<double>(g + "/" + name, centres, {centres.size()}, {"m", "bin centres"});
  };
  grid("column_z", m.column_z);
  grid("column_x", m.column_x);
  grid("cell_z", m.cell_z);
  grid("cell_y", m.cell_y);
  grid("cell_x", m.cell_x);
  const std::size_t cz = m.column_z.count, cx = m.column_x.count;
  const std::size_t nz = m.cell_z.count, ny = m.cell_y.count, nx = m.cell_x.count;
  out.write<double>(g + "/bed_height", m.bed_height, {cz, cx},
                    {"m", "2 COM - d/2 per column (sec. 4.5), [column_z][column_x]"});
  out.write<double>(g + "/column_count", m.column_count, {cz, cx},
                    {"1", "mobile particles per column, mean over the snapshots"});
  std::vector<double> v;
  for (std::size_t c = 0; c < m.surface_vx.size(); ++c) {
    v.insert(v.end(), {m.surface_vx[c], m.surface_vy[c], m.surface_vz[c]});
  }
  out.write<double>(g + "/surface_velocity", v, {cz, cx, 3},
                    {"m/s", "mean of the topmost particles per column (sec. 3.3), co-rotating"});
  out.write<double>(g + "/sensor_height", m.sensor_height, {m.sensor_height.size() / cz, cz},
                    {"m", "sensor-like bed height (sec. 3.3), [sensor][column_z]"});
  out.write<double>(g + "/sensor_x", m.sensor_x, {m.sensor_x.size()},
                    {"m", "x of each sensor's centre"});
  out.write<double>(g + "/granular_temperature", m.theta, {nz, ny, nx},
                    {"m2/s2", "theta per cell, eq. 5.5, [cell_z][cell_y][cell_x]"});
  std::vector<double> components;
  for (std::size_t c = 0; c < m.theta.size(); ++c) {
    components.insert(components.end(), {m.theta_x[c], m.theta_y[c], m.theta_z[c]});
  }
  out.write<double>(g + "/granular_temperature_xyz", components, {nz, ny, nx, 3},
                    {"m2/s2", "theta_x, theta_y, theta_z per cell, eq. 5.3"});
  out.write<double>(g + "/cell_count", m.cell_count, {nz, ny, nx},
                    {"1", "mobile particles per cell, mean over the snapshots"});
  out.write<double>(g + "/granular_temperature_along", m.theta_mean, {nz},
                    {"m2/s2", "particle-weighted theta along the chute (sec. 5.5)"});
  out.write<double>(g + "/anisotropy_along", m.anisotropy, {nz},
                    {"1", "theta_z / theta_y along the chute, particle weighted"});
  out.write<double>(g + "/profile_vz", m.profile_vz, {nz, ny},
                    {"m/s", "streamwise velocity by depth (sec. 3.6), [cell_z][cell_y]"});
  out.write<double>(g + "/profile_solid_fraction", m.profile_solid_fraction, {nz, ny},
                    {"1", "solid volume fraction by depth, particle centres (sec. 3.6)"});
  const std::size_t S = m.species_com.size() / std::max<std::size_t>(1, nz);
  out.write<double>(g + "/species_com_height", m.species_com, {S, nz},
                    {"m", "centre-of-mass height per species along the chute (sec. 5.6)"});
  out.write<double>(g + "/species_granular_temperature", m.species_theta, {S, nz},
                    {"m2/s2", "theta per species along the chute, particle weighted"});
  if (!m.landing_density.empty()) {
    grid("landing_radius", m.landing);
    out.write<double>(g + "/landing_density", m.landing_density,
                      {m.landing_count.size(), static_cast<std::size_t>(m.landing.count)},
                      {"1/m", "P(r) per species of the landings on the burden (sec. 6.2)"});
    out.write<double>(g + "/landing_count", m.landing_count, {m.landing_count.size()},
                      {"1", "particles per species that left past the end in the window"});
  }
  if (!m.alpha.empty()) {
    out.write<double>(g + "/alpha", m.alpha, {nz},
                      {"1", "m_l theta_l / (m_d theta_d) along the chute, eq. 5.6"});
    out.set_attribute(g + "/alpha", "light_species", static_cast<std::int64_t>(m.light));
    out.set_attribute(g + "/alpha", "heavy_species", static_cast<std::int64_t>(m.heavy));
    out.write<double>(g + "/com_difference", m.com_difference, {nz},
                      {"m", "COM height of the light species minus the heavy's (sec. 5.6, 6.4)"});
  }
}

std::string summarize(const Measurements& m) {
  char line[256];
  std::string s;
  std::snprintf(line, sizeof line, "measure: %s window %.3g-%.3g s, %zu snapshots",
                m.window_given ? "the given"
                : m.steady     ? "steady"
                               : "NOT steady (the second half of the run):",
                m.t0, m.t1, m.snapshots);
  s += line;
  if (std::isfinite(m.fed_kg_s)) {
    std::snprintf(line, sizeof line, "; fed %.4g kg/s, drained %.4g kg/s", m.fed_kg_s,
                  m.drained_kg_s);
    s += line;
  }
  s += "\n";
  // Bed height and surface speed on the centreline at a few stations, as the thesis plots them.
  const int cx = m.column_x.index(0.0);
  for (double z : {0.2, 0.4, 0.6, 0.8}) {
    const int cz = m.column_z.index(z);
    if (cz < 0 || cx < 0) continue;
    const auto c = static_cast<std::size_t>(cz * m.column_x.count + cx);
    std::snprintf(
        line, sizeof line,
        "measure: z = %.1f m: bed height %.4g m, surface velocity (%.3g, %.3g, %.3g) m/s\n", z,
        m.bed_height[c], m.surface_vx[c], m.surface_vy[c], m.surface_vz[c]);
    s += line;
  }
  return s;
}

namespace {

// The chute and species of the run, so that a measurements file describes its chute on its own
// (chutelab validate checks that its inputs describe the same chute).
void copy_run_description(const H5Reader& in, H5Writer& out) {
  // And what made the run, beside what made these measurements.
  for (const char* key : {"chutelab_version", "command_line", "created_utc", "parameters"}) {
    if (in.has_attribute("/", key)) {
      out.set_attribute("/", std::string("run_") + key, in.attribute("/", key));
    }
  }
  out.create_group("chute");
  for (const char* key : {"shape", "length_m", "half_width_m", "top_m", "rough_diameter_m",
                          "inclination_rad", "omega_rad_s", "z_axis_m"}) {
    out.set_attribute("chute", key, in.attribute("chute", key));
  }
  const auto diameter = in.read<double>("species/diameter", {kAnyExtent});
  const auto fixed = in.read<std::uint8_t>("species/fixed", {kAnyExtent});
  out.write<double>("species/diameter", diameter, {diameter.size()},
                    {"m", "particle diameter per species"});
  out.write<std::uint8_t>("species/fixed", fixed, {fixed.size()}, {"", "1 for fixed particles"});
}

}  // namespace

void run_measure(const MeasureCommand& c) {
  if (c.out.empty()) throw FieldUserError({"out", "no output file given"});
  // Never the run itself, or any other input: checked before the work.
  if (auto e = check_output_files({{c.run_file, "run_file"}}, {{c.out, "out"}})) {
    throw FieldUserError(*e);
  }
  const Measurements m = measure_run(c.run_file, c.options);
  H5Writer out(c.out);
  out.write_provenance("measurements of " + c.run_file);
  out.set_attribute("/", "format", std::string("chutelab-dem-measurements 1"));
  copy_run_description(H5Reader(c.run_file), out);
  write_measurements(out, m, "measurements");
  out.commit();
  if (!run_context().quiet) std::fputs(summarize(m).c_str(), stderr);
}

}  // namespace chutelab::dem
