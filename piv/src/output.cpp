#include "chutelab/piv/output.hpp"

#include <cmath>
#include <cstdio>
#include <limits>

#include "chutelab/core/atomic_file.hpp"
#include "chutelab/core/error.hpp"
#include "chutelab/core/hdf5.hpp"
#include "chutelab/piv/status.hpp"

namespace chutelab::piv {

double PhysicalUnits::z_m(double x_px) const {
  const double z = (x_px - origin_x_px) * m_per_px;
  return downstream == Downstream::right ? z : -z;
}
// Seen from above with z to the right, x = y × z points up the image (−y_img); with z to the
// left it points down.
double PhysicalUnits::x_m(double y_px) const {
  const double x = (y_px - origin_y_px) * m_per_px;
  return downstream == Downstream::right ? -x : x;
}
double PhysicalUnits::vz(double u_px) const {
  const double v = u_px * m_per_px / dt_s;
  return downstream == Downstream::right ? v : -v;
}
double PhysicalUnits::vx(double v_px) const {
  const double v = v_px * m_per_px / dt_s;
  return downstream == Downstream::right ? -v : v;
}

void write_piv_csv(AtomicTextFile& out, const VectorField2D& field, std::span<const double> sigma_u,
                   std::span<const double> sigma_v) {
  std::ostream& os = out.stream();
  const bool sigma = !sigma_u.empty();
  CHUTELAB_ASSERT(!sigma || (sigma_u.size() == field.size() && sigma_v.size() == field.size()));
  os << (sigma ? "x,y,u,v,flag,sigma_u,sigma_v\n" : "x,y,u,v,flag\n");
  const Grid2D& g = field.grid;
  char line[200];
  const auto number = [](double v, char* buffer, std::size_t size) {
    if (std::isfinite(v)) {
      std::snprintf(buffer, size, "%.5f", v);
    } else {
      std::snprintf(buffer, size, "nan");
    }
  };
  for (int j = 0; j < g.ny; ++j) {
    for (int i = 0; i < g.nx; ++i) {
      const std::size_t k = g.index(i, j);
      const int flag = csv_flag(field.status[k]);
      if (flag == 2) {
        std::snprintf(line, sizeof line, "%.1f,%.1f,nan,nan,2", g.x(i), g.y(j));
      } else {
        std::snprintf(line, sizeof line, "%.1f,%.1f,%.5f,%.5f,%d", g.x(i), g.y(j), field.u[k],
                      field.v[k], flag);
      }
      os << line;
      if (sigma) {
        char su[32], sv[32];
        number(flag == 2 ? std::nan("") : sigma_u[k], su, sizeof su);
        number(flag == 2 ? std::nan("") : sigma_v[k], sv, sizeof sv);
        os << ',' << su << ',' << sv;
      }
      os << '\n';
    }
  }
}

VectorField2D average_as_field(const TimeAverage& average) {
  VectorField2D f = VectorField2D::zeros(average.grid);
  for (std::size_t k = 0; k < f.size(); ++k) {
    f.u[k] = average.mean_u[k];
    f.v[k] = average.mean_v[k];
    f.status[k] = average.count[k] > 0 ? 0u : kMasked;
  }
  return f;
}

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// u, v as stored: NaN where a node has no value (masked, or rejected and not replaced).
std::vector<float> stored_component(const VectorField2D& f, bool u) {
  std::vector<float> out(f.size());
  for (std::size_t k = 0; k < f.size(); ++k) {
    out[k] = has_value(f.status[k]) ? static_cast<float>(u ? f.u[k] : f.v[k])
                                    : std::numeric_limits<float>::quiet_NaN();
  }
  return out;
}

void write_field_group(H5Writer& out, const std::string& group, const PivField& f) {
  const Grid2D& g = f.field.grid;
  const std::vector<std::size_t> shape = {static_cast<std::size_t>(g.ny),
                                          static_cast<std::size_t>(g.nx)};
  out.write<float>(group + "/u", stored_component(f.field, true), shape,
                   {"px", "displacement along image x, frame A to B"});
  out.write<float>(group + "/v", stored_component(f.field, false), shape,
                   {"px", "displacement along image y, frame A to B"});
  out.write<std::uint32_t>(group + "/status", f.field.status, shape,
                           {"", "status bitmask (docs/formats.md)"});
  std::vector<std::uint8_t> flags(f.field.size());
  for (std::size_t k = 0; k < flags.size(); ++k) flags[k] = csv_flag(f.field.status[k]);
  out.write<std::uint8_t>(group + "/flag", flags, shape,
                          {"", "0 valid, 1 replaced, 2 masked or no value"});
  out.write<float>(group + "/peak_ratio", f.peak_ratio, shape,
                   {"1", "highest / second correlation peak"});
  out.write<float>(group + "/correlation", f.correlation, shape,
                   {"1", "correlation coefficient of the peak"});
}

bool has_uncertainty(const PivField& f) {
  return f.sigma_u.size() == f.field.size();
}

void write_uncertainty_attributes(H5Writer& out, const std::string& method) {
  out.set_attribute("uncertainty", "method", method);
}

}  // namespace

void write_piv_h5(H5Writer& out, const SequenceResult& result, const PhysicalUnits& units,
                  const std::string& parameters, UncertaintyMethod uncertainty) {
  out.write_provenance(parameters);
  const Grid2D& g = result.average.grid;
  const std::size_t nx = static_cast<std::size_t>(g.nx), ny = static_cast<std::size_t>(g.ny);
  std::vector<double> xs(nx), ys(ny);
  for (int i = 0; i < g.nx; ++i) xs[i] = g.x(i);
  for (int j = 0; j < g.ny; ++j) ys[j] = g.y(j);
  out.write<double>("grid/x", xs, {nx}, {"px", "window centre, image x of each column of nodes"});
  out.write<double>("grid/y", ys, {ny}, {"px", "window centre, image y of each row of nodes"});

  const std::size_t pairs = result.frames.size();
  std::vector<std::int64_t> fa(pairs), fb(pairs);
  for (std::size_t p = 0; p < pairs; ++p) {
    fa[p] = static_cast<std::int64_t>(result.frames[p].first);
    fb[p] = static_cast<std::int64_t>(result.frames[p].second);
  }
  out.write<std::int64_t>("pairs/frame_a", fa, {pairs}, {"", "index of frame A in the sequence"});
  out.write<std::int64_t>("pairs/frame_b", fb, {pairs}, {"", "index of frame B in the sequence"});

  if (!result.pairs.empty()) {
    const std::size_t n = g.size();
    std::vector<float> u(pairs * n), v(pairs * n), ratio(pairs * n), corr(pairs * n);
    std::vector<std::uint32_t> status(pairs * n);
    std::vector<std::uint8_t> flag(pairs * n);
    for (std::size_t p = 0; p < pairs; ++p) {
      const PivField& f = result.pairs[p];
      const auto su = stored_component(f.field, true), sv = stored_component(f.field, false);
      std::copy(su.begin(), su.end(), u.begin() + static_cast<std::ptrdiff_t>(p * n));
      std::copy(sv.begin(), sv.end(), v.begin() + static_cast<std::ptrdiff_t>(p * n));
      std::copy(f.peak_ratio.begin(), f.peak_ratio.end(),
                ratio.begin() + static_cast<std::ptrdiff_t>(p * n));
      std::copy(f.correlation.begin(), f.correlation.end(),
                corr.begin() + static_cast<std::ptrdiff_t>(p * n));
      std::copy(f.field.status.begin(), f.field.status.end(),
                status.begin() + static_cast<std::ptrdiff_t>(p * n));
      for (std::size_t k = 0; k < n; ++k) flag[p * n + k] = csv_flag(f.field.status[k]);
    }
    const std::vector<std::size_t> shape = {pairs, ny, nx};
    out.write<float>("pairs/u", u, shape, {"px", "displacement along image x, frame A to B"});
    out.write<float>("pairs/v", v, shape, {"px", "displacement along image y, frame A to B"});
    out.write<std::uint32_t>("pairs/status", status, shape,
                             {"", "status bitmask (docs/formats.md)"});
    out.write<std::uint8_t>("pairs/flag", flag, shape,
                            {"", "0 valid, 1 replaced, 2 masked or no value"});
    out.write<float>("pairs/peak_ratio", ratio, shape, {"1", "highest / second correlation peak"});
    out.write<float>("pairs/correlation", corr, shape,
                     {"1", "correlation coefficient of the peak"});
    if (uncertainty != UncertaintyMethod::off) {
      std::vector<float> su(pairs * n), sv(pairs * n);
      for (std::size_t p = 0; p < pairs; ++p) {
        const PivField& f = result.pairs[p];
        CHUTELAB_ASSERT(has_uncertainty(f));
        std::copy(f.sigma_u.begin(), f.sigma_u.end(),
                  su.begin() + static_cast<std::ptrdiff_t>(p * n));
        std::copy(f.sigma_v.begin(), f.sigma_v.end(),
                  sv.begin() + static_cast<std::ptrdiff_t>(p * n));
      }
      out.write<float>("uncertainty/u", su, shape,
                       {"px", "standard uncertainty of pairs/u (NaN: not a valid vector)"});
      out.write<float>("uncertainty/v", sv, shape,
                       {"px", "standard uncertainty of pairs/v (NaN: not a valid vector)"});
      write_uncertainty_attributes(out, std::string(enum_to_string(uncertainty)));
    }
  }
  if (result.ensemble) {
    write_field_group(out, "ensemble", *result.ensemble);
    if (uncertainty != UncertaintyMethod::off) {
      const std::vector<std::size_t> shape = {ny, nx};
      out.write<float>("uncertainty/u", result.ensemble->sigma_u, shape,
                       {"px", "standard uncertainty of ensemble/u (NaN: not a valid vector)"});
      out.write<float>("uncertainty/v", result.ensemble->sigma_v, shape,
                       {"px", "standard uncertainty of ensemble/v (NaN: not a valid vector)"});
      write_uncertainty_attributes(out, std::string(enum_to_string(uncertainty)));
    }
  }

  // An ensemble run has one field, not a time average of pairs: no mean/ group, and the
  // velocities below come from the ensemble field, without a standard deviation.
  const bool ensemble = result.ensemble.has_value();
  const TimeAverage& a = result.average;
  const std::vector<std::size_t> shape = {ny, nx};
  if (!ensemble) {
    out.write<double>("mean/u", a.mean_u, shape, {"px", "mean of the valid displacements"});
    out.write<double>("mean/v", a.mean_v, shape, {"px", "mean of the valid displacements"});
    out.write<double>("mean/std_u", a.std_u, shape,
                      {"px", "standard deviation of the valid displacements"});
    out.write<double>("mean/std_v", a.std_v, shape,
                      {"px", "standard deviation of the valid displacements"});
    out.write<std::int32_t>("mean/count", a.count, shape, {"", "number of valid vectors averaged"});
    out.write<double>("mean/sigma_u", a.sigma_mean_u, shape,
                      {"px", "standard uncertainty of mean/u (docs/piv_uncertainty.md)"});
    out.write<double>("mean/sigma_v", a.sigma_mean_v, shape,
                      {"px", "standard uncertainty of mean/v (docs/piv_uncertainty.md)"});
    out.write<double>("mean/effective_samples", a.effective_samples, shape,
                      {"", "effective number of independent samples of the mean"});
  }

  if (units.enabled()) {
    std::vector<double> z(nx), x(ny);
    for (std::size_t i = 0; i < nx; ++i) z[i] = units.z_m(xs[i]);
    for (std::size_t j = 0; j < ny; ++j) x[j] = units.x_m(ys[j]);
    out.write<double>("velocity/z", z, {nx}, {"m", "chute z (streamwise) of each column of nodes"});
    out.write<double>("velocity/x", x, {ny},
                      {"m", "chute x (spanwise, + to the left wall) of each row"});
    std::vector<double> vz(g.size()), vx(g.size()), svz(g.size()), svx(g.size());
    std::vector<double> uvz(g.size()), uvx(g.size());
    for (std::size_t k = 0; k < g.size(); ++k) {
      vz[k] = a.count[k] > 0 ? units.vz(a.mean_u[k]) : kNaN;
      vx[k] = a.count[k] > 0 ? units.vx(a.mean_v[k]) : kNaN;
      svz[k] = std::abs(units.vz(a.std_u[k]));
      svx[k] = std::abs(units.vx(a.std_v[k]));
      uvz[k] = std::abs(units.vz(a.sigma_mean_u[k]));
      uvx[k] = std::abs(units.vx(a.sigma_mean_v[k]));
    }
    out.write<double>("velocity/sigma_mean_vz", uvz, shape,
                      {"m/s", "standard uncertainty of mean_vz"});
    out.write<double>("velocity/sigma_mean_vx", uvx, shape,
                      {"m/s", "standard uncertainty of mean_vx"});
    out.write<double>("velocity/mean_vz", vz, shape, {"m/s", "mean streamwise surface velocity"});
    out.write<double>("velocity/mean_vx", vx, shape, {"m/s", "mean spanwise surface velocity"});
    if (!ensemble) {
      out.write<double>("velocity/std_vz", svz, shape, {"m/s", "standard deviation of vz"});
      out.write<double>("velocity/std_vx", svx, shape, {"m/s", "standard deviation of vx"});
    }
    out.set_attribute("velocity", "dt_s", units.dt_s);
    out.set_attribute("velocity", "m_per_px", units.m_per_px);
    out.set_attribute("velocity", "origin_x_px", units.origin_x_px);
    out.set_attribute("velocity", "origin_y_px", units.origin_y_px);
    out.set_attribute("velocity", "downstream", std::string(enum_to_string(units.downstream)));
    if (units.inclination_rad) {
      out.set_attribute("velocity", "inclination_rad", *units.inclination_rad);
    }
    if (units.omega_rad_s) out.set_attribute("velocity", "omega_rad_s", *units.omega_rad_s);
  }
}

}  // namespace chutelab::piv
