// The comparisons of chutelab validate (report.hpp): each pair of inputs on their common grid.
#include <algorithm>
#include <cmath>
#include <limits>

#include "chutelab/validate/report.hpp"

namespace chutelab::validate {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// §4.7, Fig. 4.8: the sensor's sound scatters off the tops of the particles, PTV tracks their
// centres: PTV reads about one radius lower. The model's sensor-like height (§3.3) is the
// highest top in each of its 5 × 5 cells, which lies higher still where the surface is rough.
constexpr const char* kSensorNote =
    "Expected: a height sensor sees the tops of the particles and PTV tracks their centres, so "
    "PTV reads about one radius (d/2) lower (§4.7, Fig. 4.8); the model's sensor-like height "
    "is the highest particle top in each of 5 × 5 cells (§3.3), higher still over a rough "
    "surface.";
constexpr const char* kRigSensorNote =
    "Expected: a height sensor sees the tops of the particles and PTV tracks their centres, so "
    "PTV reads about one radius (d/2) lower (§4.7, Fig. 4.8).";

// The coarser grid by column area: the common grid, so that each of its columns averages the
// finer one's.
const ColumnGrid& coarser(const ColumnGrid& a, const ColumnGrid& b) {
  return a.dz * a.dx >= b.dz * b.dx ? a : b;
}

// The columns of `grid` whose centres lie within the other's columns: outside another camera's
// view is not a masked region, and is left out rather than counted.
ColumnGrid within(const ColumnGrid& grid, const ColumnGrid& other) {
  const auto keep = [](const std::vector<double>& c, const std::vector<double>& o, double w) {
    const auto e = column_edges(o, w);
    std::vector<double> k;
    if (e.empty()) return k;
    for (double v : c) {
      if (v >= e.front() - 1e-12 && v <= e.back() + 1e-12) k.push_back(v);
    }
    return k;
  };
  ColumnGrid g = grid;
  g.z = keep(grid.z, other.z, other.dz);
  g.x = keep(grid.x, other.x, other.dx);
  return g;
}

Comparison on_common_grid(std::string id, std::string quantity, std::string unit,
                          const ColumnField& measured, std::string measured_name,
                          const ColumnField& reference, std::string reference_name,
                          std::string figure) {
  const ColumnGrid target =
      within(within(coarser(measured.grid, reference.grid), measured.grid), reference.grid);
  Comparison c{std::move(id),
               std::move(quantity),
               std::move(unit),
               std::move(measured_name),
               std::move(reference_name),
               std::move(figure),
               {},
               {}};
  c.metrics = compare(resample(measured, target), resample(reference, target));
  return c;
}

// The PTV bed height averaged over each sensor's footprint along the DEM's sensor line.
ColumnField footprint_line(const ColumnField& field, const ColumnField& line, double side) {
  ColumnField f;
  f.grid = line.grid;
  for (double z : line.grid.z) {
    f.value.push_back(footprint_mean(field, z, line.grid.x[0], side));
    f.sigma.push_back(footprint_sigma(field, z, line.grid.x[0], side));
  }
  return f;
}

// The mean over the strip |x| ≤ half_width, per z: one column on the centreline.
ColumnField centreline_strip(const ColumnField& f, double half_width) {
  ColumnField c;
  c.grid.z = f.grid.z;
  c.grid.x = {0.0};
  c.grid.dz = f.grid.dz;
  c.grid.dx = 2.0 * half_width;
  const std::size_t nx = f.grid.x.size();
  for (std::size_t iz = 0; iz < f.grid.z.size(); ++iz) {
    double sum = 0.0, ssum = 0.0;
    std::size_t n = 0;
    for (std::size_t ix = 0; ix < nx; ++ix) {
      const double v = f.value[iz * nx + ix];
      if (std::abs(f.grid.x[ix]) > half_width + 1e-12 || !std::isfinite(v)) continue;
      sum += v;
      if (!f.sigma.empty()) ssum += f.sigma[iz * nx + ix];
      ++n;
    }
    c.value.push_back(n ? sum / static_cast<double>(n) : kNaN);
    if (!f.sigma.empty()) c.sigma.push_back(n ? ssum / static_cast<double>(n) : kNaN);
  }
  return c;
}

// Along the centreline (issue #12's bound is stated there): both fields averaged over the
// strip as wide as the wider of their columns, then compared along z.
Comparison on_centreline(std::string id, const ColumnField& measured, std::string measured_name,
                         const ColumnField& reference, std::string reference_name,
                         std::string figure) {
  const double half = 0.5 * std::max(measured.grid.dx, reference.grid.dx);
  return on_common_grid(std::move(id), "streamwise surface velocity on the centreline", "m/s",
                        centreline_strip(measured, half), std::move(measured_name),
                        centreline_strip(reference, half), std::move(reference_name),
                        std::move(figure));
}

// The model's sensor-like height at (z, x): its sensor line within half a footprint of x,
// interpolated along z; NaN without such a line or outside it.
double sensor_line_at(const DemTruth& dem, double z, double x, double side) {
  std::size_t best = dem.sensor_x_m.size();
  for (std::size_t k = 0; k < dem.sensor_x_m.size(); ++k) {
    if (std::abs(dem.sensor_x_m[k] - x) <= 0.5 * side &&
        (best == dem.sensor_x_m.size() ||
         std::abs(dem.sensor_x_m[k] - x) < std::abs(dem.sensor_x_m[best] - x))) {
      best = k;
    }
  }
  if (best == dem.sensor_x_m.size()) return kNaN;
  const ColumnField& line = dem.sensor_height[best];
  ColumnGrid at;
  at.z = {z};
  at.x = line.grid.x;
  at.dx = line.grid.dx;
  return resample(line, at).value[0];
}

}  // namespace

std::vector<Comparison> compare_inputs(const ValidateInputs& in, const ValidateOptions& o) {
  std::vector<Comparison> out;
  const DemTruth& dem = in.dem;
  if (in.piv) {
    out.push_back(on_common_grid("surface_vz_piv_dem", "streamwise surface velocity", "m/s",
                                 in.piv->vz, "PIV", dem.surface_vz, "DEM", "Figs. 3.12, 3.13"));
    out.push_back(on_common_grid("surface_vx_piv_dem", "spanwise surface velocity", "m/s",
                                 in.piv->vx, "PIV", dem.surface_vx, "DEM", "Figs. 3.14, 3.15"));
    out.push_back(on_centreline("centreline_vz_piv_dem", in.piv->vz, "PIV", dem.surface_vz, "DEM",
                                "Figs. 3.12, 3.13"));
  }
  if (in.ptv) {
    out.push_back(on_common_grid("surface_vz_ptv_dem", "streamwise surface velocity", "m/s",
                                 in.ptv->vz, "PTV", dem.surface_vz, "DEM", "Fig. 4.13"));
    out.push_back(on_common_grid("surface_vx_ptv_dem", "spanwise surface velocity", "m/s",
                                 in.ptv->vx, "PTV", dem.surface_vx, "DEM", "Fig. 4.14"));
    out.push_back(on_centreline("centreline_vz_ptv_dem", in.ptv->vz, "PTV", dem.surface_vz, "DEM",
                                "Fig. 4.13"));
    out.push_back(on_common_grid("surface_vy_ptv_dem", "depthwise surface velocity", "m/s",
                                 in.ptv->vy, "PTV", dem.surface_vy, "DEM", "Fig. 4.15"));
    out.push_back(on_common_grid("bed_height_ptv_dem", "bed height", "m", in.ptv->bed_height,
                                 "PTV (track density)", dem.bed_height, "DEM (2·COM − d/2)",
                                 "Figs. 4.11, 4.12"));
    for (std::size_t k = 0; k < dem.sensor_height.size(); ++k) {
      const ColumnField line =
          footprint_line(in.ptv->bed_height, dem.sensor_height[k], o.sensor_side_m);
      char id[64], name[96];
      std::snprintf(id, sizeof id, "sensor_height_%zu_ptv_dem", k + 1);
      std::snprintf(name, sizeof name, "sensor-like bed height at x = %.3f m", dem.sensor_x_m[k]);
      Comparison c{id,
                   name,
                   "m",
                   "PTV (track density)",
                   "DEM (sensor-like)",
                   "Figs. 3.10, 4.12",
                   compare(line, dem.sensor_height[k]),
                   kSensorNote};
      out.push_back(c);
    }
  }
  if (in.piv && in.ptv) {
    out.push_back(on_common_grid("surface_vz_piv_ptv", "streamwise surface velocity", "m/s",
                                 in.piv->vz, "PIV", in.ptv->vz, "PTV", "§4.6"));
    out.push_back(on_common_grid("surface_vx_piv_ptv", "spanwise surface velocity", "m/s",
                                 in.piv->vx, "PIV", in.ptv->vx, "PTV", "§4.6"));
  }
  if (in.sensors) {
    // The rig's sensors against the same footprint of the model's and the PTV bed height.
    std::vector<PointPair> vs_dem, vs_ptv;
    for (const SensorReading& s : in.sensors->sensors) {
      vs_dem.push_back({s.mean_m, sensor_line_at(dem, s.z_m, s.x_m, o.sensor_side_m), s.sigma_m,
                        kNaN, s.z_m, s.x_m});
      if (in.ptv) {
        const ColumnField& h = in.ptv->bed_height;
        vs_ptv.push_back({footprint_mean(h, s.z_m, s.x_m, o.sensor_side_m), s.mean_m, kNaN,
                          s.sigma_m, s.z_m, s.x_m});
      }
    }
    out.push_back({"sensors_dem", "bed height at the rig's sensors", "m", "sensors",
                   "DEM (sensor-like)", "Fig. 4.8", compare_points(vs_dem), ""});
    if (in.ptv) {
      out.push_back({"sensors_ptv", "bed height at the rig's sensors", "m", "PTV (track density)",
                     "sensors", "Fig. 4.8", compare_points(vs_ptv), kRigSensorNote});
    }
  }
  return out;
}

}  // namespace chutelab::validate
