// Readers of validate's inputs, by the layouts of docs/formats.md.
#include "chutelab/validate/inputs.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "chutelab/core/csv.hpp"
#include "chutelab/core/error.hpp"
#include "chutelab/core/hdf5.hpp"
#include "chutelab/dem/measure.hpp"

namespace chutelab::validate {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Provenance read_provenance(const H5Reader& in, const std::string& kind) {
  const auto text = [&](const char* key) {
    return in.has_attribute("/", key) ? in.attribute_string("/", key) : std::string();
  };
  return {in.path().string(),       kind,
          text("chutelab_version"), text("command_line"),
          text("created_utc"),      text("parameters")};
}

std::string format_of(const H5Reader& in) {
  return in.has_attribute("/", "format") ? in.attribute_string("/", "format") : std::string();
}

// What a file of the wrong kind is, for the message: "a PIV result: give it to --piv" would
// name a flag, so the kind and its command are named instead.
std::string kind_of(const H5Reader& in) {
  const std::string f = format_of(in);
  if (f.rfind("chutelab-ptv-fields", 0) == 0) return "a PTV fields file (ptv fields)";
  if (f.rfind("chutelab-ptv-tracks", 0) == 0)
    return "a PTV tracks file: run chutelab ptv fields on it";
  if (f.rfind("chutelab-dem", 0) == 0) return "a DEM file";
  if (in.exists("grid/x") && in.exists("pairs/frame_a")) return "a PIV result (chutelab piv)";
  if (f.rfind("chutelab-synth", 0) == 0) return "a synthetic truth file";
  if (f.rfind("chutelab-calibration", 0) == 0 || in.exists("cameras")) return "a calibration";
  return f.empty() ? "no chutelab format" : "format '" + f + "'";
}

std::optional<double> optional_attribute(const H5Reader& in, const std::string& object,
                                         const std::string& key) {
  if (!in.has_attribute(object, key)) return std::nullopt;
  return in.attribute_double(object, key);
}

void require(const H5Reader& in, const std::string& dataset, const std::string& why) {
  if (!in.exists(dataset)) {
    throw UserError("no dataset " + dataset + " in this file (" + why + ")", in.path().string());
  }
}

// A field on axes that may run either way, values (nz, nx) row-major, put on ascending axes;
// a single column along an axis is as wide as `single_dz`, `single_dx`.
ColumnField ascending(std::vector<double> z, std::vector<double> x, std::vector<double> value,
                      std::vector<double> sigma, double single_dz = 0.0, double single_dx = 0.0) {
  const std::size_t nz = z.size(), nx = x.size();
  const bool flip_z = nz > 1 && z.front() > z.back(), flip_x = nx > 1 && x.front() > x.back();
  ColumnField f;
  f.grid.z = z;
  f.grid.x = x;
  if (flip_z) std::reverse(f.grid.z.begin(), f.grid.z.end());
  if (flip_x) std::reverse(f.grid.x.begin(), f.grid.x.end());
  f.grid.dz = column_width(f.grid.z, single_dz);
  f.grid.dx = column_width(f.grid.x, single_dx);
  f.value.resize(nz * nx);
  if (!sigma.empty()) f.sigma.resize(nz * nx);
  for (std::size_t iz = 0; iz < nz; ++iz) {
    for (std::size_t ix = 0; ix < nx; ++ix) {
      const std::size_t from = (flip_z ? nz - 1 - iz : iz) * nx + (flip_x ? nx - 1 - ix : ix);
      f.value[iz * nx + ix] = value[from];
      if (!sigma.empty()) f.sigma[iz * nx + ix] = sigma[from];
    }
  }
  return f;
}

// Component k of a (nz, nx, 3) dataset.
std::vector<double> component(const std::vector<double>& v, int k) {
  std::vector<double> c(v.size() / 3);
  for (std::size_t i = 0; i < c.size(); ++i) c[i] = v[3 * i + static_cast<std::size_t>(k)];
  return c;
}

// (ny, nx) of PIV, rows across the chute and columns along it, as (nz = nx, nx = ny).
std::vector<double> transposed(const std::vector<double>& v, std::size_t rows, std::size_t cols) {
  std::vector<double> t(v.size());
  for (std::size_t r = 0; r < rows; ++r) {
    for (std::size_t c = 0; c < cols; ++c) t[c * rows + r] = v[r * cols + c];
  }
  return t;
}

}  // namespace

double column_width(const std::vector<double>& c, double single) {
  return c.size() > 1 ? (c.back() - c.front()) / static_cast<double>(c.size() - 1) : single;
}

DemTruth read_dem_truth(const std::string& path) {
  const H5Reader in(path);
  const std::string format = format_of(in);
  if (format.rfind("chutelab-dem-run", 0) != 0 &&
      format.rfind("chutelab-dem-measurements", 0) != 0) {
    throw UserError("not a DEM chute run or dem measure file, but " + kind_of(in), path);
  }
  if (!in.exists("chute")) {
    throw UserError("not a chute run: no /chute group (validation compares chute flows)", path);
  }
  require(in, "measurements/bed_height",
          "a chute run measures itself; or run chutelab dem measure");
  DemTruth t;
  t.provenance = read_provenance(in, "DEM");
  if (in.has_attribute("/", "run_parameters")) {  // a dem measure file: the run's own
    t.provenance.kind = "DEM (measured by: " + t.provenance.command_line + ")";
    t.provenance.version = in.attribute_string("/", "run_chutelab_version");
    t.provenance.command_line = in.attribute_string("/", "run_command_line");
    t.provenance.created_utc = in.attribute_string("/", "run_created_utc");
    t.provenance.parameters = in.attribute_string("/", "run_parameters");
  }
  t.chute.length_m = in.attribute_double("chute", "length_m");
  t.chute.width_m = 2.0 * in.attribute_double("chute", "half_width_m");
  t.chute.inclination_rad = in.attribute_double("chute", "inclination_rad");
  t.chute.omega_rad_s = in.attribute_double("chute", "omega_rad_s");
  t.z_axis_m = in.attribute_double("chute", "z_axis_m");
  const auto diameter = in.read<double>("species/diameter", {kAnyExtent});
  const auto fixed = in.read<std::uint8_t>("species/fixed", {kAnyExtent});
  for (std::size_t s = 0; s < diameter.size(); ++s) {
    if (s < fixed.size() && !fixed[s]) {
      t.diameter_m = diameter[s];
      break;
    }
  }
  const std::string g = "measurements/";
  t.t0_s = in.attribute_double("measurements", "t0_s");
  t.t1_s = in.attribute_double("measurements", "t1_s");
  t.steady = in.attribute_int("measurements", "steady") != 0;
  t.fed_kg_s = in.attribute_double("measurements", "fed_kg_s");
  t.drained_kg_s = in.attribute_double("measurements", "drained_kg_s");
  t.window_given = in.has_attribute("measurements", "window_given") &&
                   in.attribute_int("measurements", "window_given") != 0;
  const auto z = in.read<double>(g + "column_z", {kAnyExtent});
  const auto x = in.read<double>(g + "column_x", {kAnyExtent});
  const auto nz = static_cast<std::int64_t>(z.size()), nx = static_cast<std::int64_t>(x.size());
  t.bed_height = ascending(z, x, in.read<double>(g + "bed_height", {nz, nx}), {});
  require(in, g + "surface_velocity", "the surface velocity of the topmost particles");
  const auto v = in.read<double>(g + "surface_velocity", {nz, nx, 3});
  t.surface_vx = ascending(z, x, component(v, 0), {});
  t.surface_vy = ascending(z, x, component(v, 1), {});
  t.surface_vz = ascending(z, x, component(v, 2), {});
  require(in, g + "sensor_height", "the sensor-like bed height");
  // The positions the run was measured at (older files: the defaults of dem measure).
  const double width = *t.chute.width_m;
  std::vector<double> xs_all;
  if (in.exists(g + "sensor_x")) {
    xs_all = in.read<double>(g + "sensor_x", {kAnyExtent});
  } else {
    for (double f : dem::MeasureOptions{}.sensor_from_left)
      xs_all.push_back(0.5 * width - f * width);
  }
  const auto sensors =
      in.read<double>(g + "sensor_height", {static_cast<std::int64_t>(xs_all.size()), nz});
  const double sensor_side = dem::MeasureOptions{}.sensor_diameter_m;
  for (std::size_t k = 0; k < xs_all.size(); ++k) {
    const double xs = xs_all[k];
    t.sensor_x_m.push_back(xs);
    std::vector<double> along(sensors.begin() + static_cast<std::ptrdiff_t>(k * z.size()),
                              sensors.begin() + static_cast<std::ptrdiff_t>((k + 1) * z.size()));
    t.sensor_height.push_back(ascending(z, {xs}, along, {}, 0.0, sensor_side));
  }
  return t;
}

PivSurface read_piv_surface(const std::string& path) {
  const H5Reader in(path);
  if (!in.exists("grid/x") || !in.exists("pairs/frame_a")) {
    throw UserError("not a PIV result of chutelab piv, but " + kind_of(in), path);
  }
  require(in, "velocity/mean_vz",
          "velocities in the chute frame need chutelab piv --dt, --scale and --origin");
  PivSurface p;
  p.provenance = read_provenance(in, "PIV");
  p.chute.inclination_rad = optional_attribute(in, "velocity", "inclination_rad");
  p.chute.omega_rad_s = optional_attribute(in, "velocity", "omega_rad_s");
  p.ensemble = in.exists("ensemble/u");
  p.pairs = in.shape("pairs/frame_a").at(0);
  const auto z = in.read<double>("velocity/z", {kAnyExtent});
  const auto x = in.read<double>("velocity/x", {kAnyExtent});
  const auto nz = static_cast<std::int64_t>(z.size()), nx = static_cast<std::int64_t>(x.size());
  const auto read_t = [&](const std::string& name) {
    return transposed(in.read<double>(name, {nx, nz}), x.size(), z.size());
  };
  const auto sigma = [&](const std::string& name) {
    return in.exists(name) ? read_t(name) : std::vector<double>{};
  };
  // A single row or column of windows is as wide as the other axis' spacing (square windows).
  const double dz = column_width(z, 0.0), dx = column_width(x, 0.0);
  const double wz = z.size() > 1 ? std::abs(dz) : std::abs(dx);
  const double wx = x.size() > 1 ? std::abs(dx) : std::abs(dz);
  p.vz = ascending(z, x, read_t("velocity/mean_vz"), sigma("velocity/sigma_mean_vz"), wz, wx);
  p.vx = ascending(z, x, read_t("velocity/mean_vx"), sigma("velocity/sigma_mean_vx"), wz, wx);
  return p;
}

PtvSurface read_ptv_surface(const std::string& path) {
  const H5Reader in(path);
  const std::string format = format_of(in);
  if (format.rfind("chutelab-ptv-fields", 0) != 0) {
    throw UserError("not a PTV fields file of chutelab ptv fields, but " + kind_of(in), path);
  }
  PtvSurface p;
  p.provenance = read_provenance(in, "PTV");
  p.chute.length_m = in.attribute_double("/", "chute_length_m");
  p.chute.width_m = in.attribute_double("/", "chute_width_m");
  p.chute.inclination_rad = optional_attribute(in, "/", "inclination_rad");
  p.chute.omega_rad_s = optional_attribute(in, "/", "omega_rad_s");
  p.diameter_m = in.attribute_double("/", "bead_diameter_m");
  require(in, "velocity/mean", "the surface velocity");
  const auto z = in.read<double>("velocity/z", {kAnyExtent});
  const auto x = in.read<double>("velocity/x", {kAnyExtent});
  const auto nz = static_cast<std::int64_t>(z.size()), nx = static_cast<std::int64_t>(x.size());
  const auto v = in.read<double>("velocity/mean", {nz, nx, 3});
  const auto s = in.read<double>("velocity/sigma", {nz, nx, 3});
  // The columns tile the chute: z ∈ [0, length], x ∈ [−width/2, width/2].
  const double L = *p.chute.length_m, W = *p.chute.width_m;
  const double cz = L / static_cast<double>(z.size()), cx = W / static_cast<double>(x.size());
  p.vx = ascending(z, x, component(v, 0), component(s, 0), cz, cx);
  p.vy = ascending(z, x, component(v, 1), component(s, 1), cz, cx);
  p.vz = ascending(z, x, component(v, 2), component(s, 2), cz, cx);
  require(in, "bed_height/filtered", "the bed height from track density");
  const auto hz = in.read<double>("bed_height/z", {kAnyExtent});
  const auto hx = in.read<double>("bed_height/x", {kAnyExtent});
  const auto mz = static_cast<std::int64_t>(hz.size()), mx = static_cast<std::int64_t>(hx.size());
  p.bed_height = ascending(hz, hx, in.read<double>("bed_height/filtered", {mz, mx}),
                           in.read<double>("bed_height/sigma", {mz, mx}),
                           L / static_cast<double>(hz.size()), W / static_cast<double>(hx.size()));
  const auto masked = in.read<std::uint8_t>("bed_height/masked", {mz, mx});
  p.masked_bed_columns = static_cast<std::size_t>(std::count(masked.begin(), masked.end(), 1));
  return p;
}

SensorLog read_sensor_log(const std::string& path) {
  const CsvTable table = read_csv(path, {"t", "z", "x", "height"});
  // One sensor per (z, x); its readings averaged over the log.
  std::map<std::pair<double, double>, std::vector<double>> by_sensor;
  for (std::size_t r = 0; r < table.rows.size(); ++r) {
    const double h = table.number(r, 3);
    if (!(h >= 0.0 && h < 0.5)) {  // a chute's bed is centimetres deep: mm given as m?
      throw UserError("line " + std::to_string(table.lines[r]) + ": height " + table.rows[r][3] +
                          " is outside [0, 0.5) m (heights are in metres)",
                      path);
    }
    by_sensor[{table.number(r, 1), table.number(r, 2)}].push_back(h);
  }
  SensorLog log;
  log.provenance = {path, "sensors", "", "", "", ""};
  for (const auto& [at, h] : by_sensor) {
    double sum = 0.0, sum2 = 0.0;
    for (double v : h) sum += v;
    const double mean = sum / static_cast<double>(h.size());
    for (double v : h) sum2 += (v - mean) * (v - mean);
    const double n = static_cast<double>(h.size());
    const double sigma = h.size() > 1 ? std::sqrt(sum2 / (n - 1.0) / n) : kNaN;
    log.sensors.push_back({at.first, at.second, mean, sigma, h.size()});
  }
  return log;
}

}  // namespace chutelab::validate
