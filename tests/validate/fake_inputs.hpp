#pragma once
// Small hand-made inputs of chutelab validate in the layouts of docs/formats.md, with fields
// given as functions of (z, x), so that a test knows every answer.
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "chutelab/core/hdf5.hpp"

namespace chutelab::testing {

using Field = std::function<double(double z, double x)>;

struct FakeChute {
  double length = 0.5, width = 0.08, inclination = 0.5235987755982988, omega = 1.6755160819145563;
  double z_axis = 0.035;
};

inline std::vector<double> fake_centres(double lo, double hi, double step) {
  std::vector<double> c;
  for (double v = lo + 0.5 * step; v < hi - 1e-12; v += step) c.push_back(v);
  return c;
}

inline std::vector<double> fake_sample(const std::vector<double>& z, const std::vector<double>& x,
                                       const Field& f, int components = 1, int component = 0) {
  std::vector<double> v;
  for (double a : z) {
    for (double b : x) {
      for (int k = 0; k < components; ++k) {
        v.push_back(k == component ? f(a, b) : 0.0);
      }
    }
  }
  return v;
}

// A `dem measure` file: 5 × 6 mm columns, the sensors' lines from the bed height.
inline void write_fake_dem(const std::string& path, const FakeChute& c, const Field& bed,
                           const Field& vz) {
  H5Writer out(path);
  out.write_provenance("fake DEM measurements");
  out.set_attribute("/", "format", std::string("chutelab-dem-measurements 1"));
  out.create_group("chute");
  out.set_attribute("chute", "shape", std::string("rectangular"));
  out.set_attribute("chute", "length_m", c.length);
  out.set_attribute("chute", "half_width_m", 0.5 * c.width);
  out.set_attribute("chute", "inclination_rad", c.inclination);
  out.set_attribute("chute", "omega_rad_s", c.omega);
  out.set_attribute("chute", "z_axis_m", c.z_axis);
  out.write<double>("species/diameter", {0.003}, {1}, {"m", ""});
  out.write<std::uint8_t>("species/fixed", {0}, {1}, {"", ""});
  const auto z = fake_centres(0.0, c.length, 0.005),
             x = fake_centres(-0.042, 0.042,
                              0.006);  // 14 columns symmetric about 0, as dem measure
  const std::string g = "measurements";
  out.create_group(g);
  out.set_attribute(g, "t0_s", 0.8);
  out.set_attribute(g, "t1_s", 0.83);
  out.set_attribute(g, "steady", std::int64_t{1});
  out.set_attribute(g, "window_given", std::int64_t{0});
  out.set_attribute(g, "fed_kg_s", 1.0);
  out.set_attribute(g, "drained_kg_s", 1.0);
  out.write<double>(g + "/column_z", z, {z.size()}, {"m", ""});
  out.write<double>(g + "/column_x", x, {x.size()}, {"m", ""});
  out.write<double>(g + "/bed_height", fake_sample(z, x, bed), {z.size(), x.size()}, {"m", ""});
  out.write<double>(g + "/surface_velocity", fake_sample(z, x, vz, 3, 2), {z.size(), x.size(), 3},
                    {"m/s", ""});
  // The sensor-like height reads the particles' tops: the bed height plus d/2 here.
  std::vector<double> sensors;
  for (double xs : {0.025, -0.005, -0.025}) {
    for (double a : z) sensors.push_back(bed(a, xs) + 0.0015);
  }
  out.write<double>(g + "/sensor_height", sensors, {3, z.size()}, {"m", ""});
  out.write<double>(g + "/sensor_x", {0.025, -0.005, -0.025}, {3}, {"m", ""});
  out.commit();
}

// A `ptv fields` file: 10 mm × 16 mm velocity columns and 10 mm × 10 mm bed-height columns.
inline void write_fake_ptv(const std::string& path, double length, double width, const Field& bed,
                           const Field& vz, double sigma, double column_width = 0.016) {
  H5Writer out(path);
  out.write_provenance("fake PTV fields");
  out.set_attribute("/", "format", std::string("chutelab-ptv-fields 1"));
  out.set_attribute("/", "chute_length_m", length);
  out.set_attribute("/", "chute_width_m", width);
  out.set_attribute("/", "bead_diameter_m", 0.003);
  const auto z = fake_centres(0.0, length, 0.01),
             x = fake_centres(-0.5 * width, 0.5 * width, column_width);
  out.write<double>("velocity/z", z, {z.size()}, {"m", ""});
  out.write<double>("velocity/x", x, {x.size()}, {"m", ""});
  out.write<double>("velocity/mean", fake_sample(z, x, vz, 3, 2), {z.size(), x.size(), 3},
                    {"m/s", ""});
  out.write<double>("velocity/sigma",
                    fake_sample(
                        z, x, [&](double, double) { return sigma; }, 3, 2),
                    {z.size(), x.size(), 3}, {"m/s", ""});
  const auto hx = fake_centres(-0.5 * width, 0.5 * width, 0.01);
  out.write<double>("bed_height/z", z, {z.size()}, {"m", ""});
  out.write<double>("bed_height/x", hx, {hx.size()}, {"m", ""});
  const auto h = fake_sample(z, hx, bed);
  out.write<double>("bed_height/filtered", h, {z.size(), hx.size()}, {"m", ""});
  out.write<double>("bed_height/sigma", std::vector<double>(h.size(), 1e-4), {z.size(), hx.size()},
                    {"m", ""});
  std::vector<std::uint8_t> masked;
  for (double v : h) masked.push_back(std::isfinite(v) ? 0 : 1);
  out.write<std::uint8_t>("bed_height/masked", masked, {z.size(), hx.size()}, {"", ""});
  out.commit();
}

// A `piv --sequence` result with velocities: columns along the chute (velocity/z, 7 mm), rows
// across it (velocity/x, 7 mm) running from +x down to −x as the image rows do.
inline void write_fake_piv(const std::string& path, double z0, double z1, const Field& vz,
                           const Field& vx, double sigma, double inclination_rad = -1.0) {
  H5Writer out(path);
  out.write_provenance("fake PIV");
  const auto z = fake_centres(z0, z1, 0.007);
  auto x = fake_centres(-0.06, 0.06, 0.007);
  std::reverse(x.begin(), x.end());
  std::vector<double> mz, mx;
  for (double b : x) {
    for (double a : z) {
      mz.push_back(vz(a, b));
      mx.push_back(vx(a, b));
    }
  }
  out.write<double>("grid/x", z, {z.size()}, {"px", ""});
  out.write<double>("grid/y", x, {x.size()}, {"px", ""});
  out.write<std::int64_t>("pairs/frame_a", {0, 2, 4}, {3}, {"", ""});
  out.write<double>("velocity/z", z, {z.size()}, {"m", ""});
  out.write<double>("velocity/x", x, {x.size()}, {"m", ""});
  out.write<double>("velocity/mean_vz", mz, {x.size(), z.size()}, {"m/s", ""});
  out.write<double>("velocity/mean_vx", mx, {x.size(), z.size()}, {"m/s", ""});
  out.write<double>("velocity/sigma_mean_vz", std::vector<double>(mz.size(), sigma),
                    {x.size(), z.size()}, {"m/s", ""});
  out.write<double>("velocity/sigma_mean_vx", std::vector<double>(mz.size(), sigma),
                    {x.size(), z.size()}, {"m/s", ""});
  if (inclination_rad >= 0.0) out.set_attribute("velocity", "inclination_rad", inclination_rad);
  out.commit();
}

}  // namespace chutelab::testing
