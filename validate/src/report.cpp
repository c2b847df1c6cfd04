// chutelab validate: read, check, compare, and write the report (report.hpp).
#include "chutelab/validate/report.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>

#include "chutelab/core/atomic_file.hpp"
#include "chutelab/core/error.hpp"
#include "chutelab/core/outputs.hpp"
#include "chutelab/core/version.hpp"
#include "chutelab/validate/frictionless_particle.hpp"
#include "report_script.hpp"  // kReportScript: validate/scripts/report.py, embedded by CMake

extern char** environ;

namespace chutelab::validate {
namespace {

using nlohmann::json;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kPi = std::numbers::pi;

// NaN and ±inf as JSON null (the script draws gaps there).
json number(double v) {
  return std::isfinite(v) ? json(v) : json(nullptr);
}
json numbers(const std::vector<double>& v) {
  json a = json::array();
  for (double x : v) a.push_back(number(x));
  return a;
}

// Degrees and rpm from radians, to 1e-9: 30, not 29.999999999999996.
double rounded(double v) {
  return std::round(v * 1e9) / 1e9;
}

json provenance_json(const Provenance& p) {
  return {{"kind", p.kind},
          {"path", p.path},
          {"version", p.version},
          {"command_line", p.command_line},
          {"created_utc", p.created_utc},
          {"parameters", p.parameters}};
}

json metrics_json(const Metrics& m) {
  return {{"compared", m.compared},
          {"measured_only", m.measured_only},
          {"reference_only", m.reference_only},
          {"bias", number(m.bias)},
          {"rms", number(m.rms)},
          {"max_abs", number(m.max_abs)},
          {"max_at_z", number(m.max_z)},
          {"max_at_x", number(m.max_x)},
          {"reference_mean", number(m.reference_mean)},
          {"mean_sigma", number(m.mean_sigma)},
          {"within_2sigma", number(m.within_2sigma)}};
}

std::string format(const char* pattern, auto... values) {
  char s[256];
  std::snprintf(s, sizeof s, pattern, values...);
  return s;
}

std::string columns(std::size_t n) {
  return std::to_string(n) + (n == 1 ? " column" : " columns");
}

// One sentence a person reads: agreement within the uncertainty, or where they part.
std::string verdict(const Comparison& c) {
  const Metrics& m = c.metrics;
  if (m.compared == 0) {
    return c.measured + " and " + c.reference + " have no column in common: nothing compared.";
  }
  const double k = c.unit == "m" ? 1e3 : 1.0;
  const char* unit = c.unit == "m" ? "mm" : c.unit.c_str();
  std::string out = c.measured + " against " + c.reference + ", " + c.quantity + ": " +
                    format("bias %+.3g %s, RMS %.3g %s", m.bias * k, unit, m.rms * k, unit);
  // Relative to the mean only where the mean is the larger: not for a spanwise or depthwise
  // velocity about zero.
  if (std::abs(m.reference_mean) > m.rms) {
    out += format(" (%.1f %% of the mean)", 100.0 * m.rms / std::abs(m.reference_mean));
  }
  out += format(", largest %.3g %s at z = %.3f m, x = %.3f m, over ", m.max_abs * k, unit, m.max_z,
                m.max_x) +
         columns(m.compared) + "; ";
  if (std::isfinite(m.within_2sigma)) {
    const std::string share = format("%.0f %% of the columns agree within 2σ (mean σ %.3g %s)",
                                     100.0 * m.within_2sigma, m.mean_sigma * k, unit);
    out += m.within_2sigma >= 0.9 ? "they agree: " + share
                                  : "they differ beyond the uncertainty: only " + share;
  } else {
    out += "neither input carries an uncertainty";
  }
  out += ".";
  if (m.reference_only) {
    out += " " + columns(m.reference_only) + " with a " + c.reference + " value but no " +
           c.measured + " value (masked or dry): reported, not compared.";
  }
  if (m.measured_only) {
    out += " " + columns(m.measured_only) + " with a " + c.measured + " value but no " +
           c.reference + " value.";
  }
  if (!c.note.empty()) out += " " + c.note;
  return out;
}

json map_json(const std::string& label, const std::string& unit, const ColumnField& f) {
  return {{"label", label},
          {"unit", unit},
          {"z", f.grid.z},
          {"x", f.grid.x},
          {"values", numbers(f.value)}};
}

// Across the width at the column nearest z (within half a spacing), or null.
json profile_json(const std::string& label, const ColumnField& f, double z) {
  const auto& c = f.grid.z;
  if (c.empty()) return nullptr;
  std::size_t best = 0;
  for (std::size_t i = 1; i < c.size(); ++i) {
    if (std::abs(c[i] - z) < std::abs(c[best] - z)) best = i;
  }
  const double half = c.size() > 1 ? 0.5 * (c.back() - c.front()) / (c.size() - 1) : 1e-3;
  if (std::abs(c[best] - z) > half + 1e-9) return nullptr;
  const std::size_t nx = f.grid.x.size();
  std::vector<double> v(f.value.begin() + best * nx, f.value.begin() + (best + 1) * nx), s;
  if (!f.sigma.empty()) s.assign(f.sigma.begin() + best * nx, f.sigma.begin() + (best + 1) * nx);
  return {{"label", label},
          {"z", c[best]},
          {"x", f.grid.x},
          {"value", numbers(v)},
          {"sigma", numbers(s)}};
}

json along_json(const std::string& label, const std::vector<double>& z,
                const std::vector<double>& v, const std::vector<double>& s = {}) {
  return {{"label", label}, {"z", z}, {"value", numbers(v)}, {"sigma", numbers(s)}};
}

// Along the chute at the column nearest x.
json along_at_x_json(const std::string& label, const ColumnField& f, double x) {
  std::size_t best = 0;
  for (std::size_t i = 1; i < f.grid.x.size(); ++i) {
    if (std::abs(f.grid.x[i] - x) < std::abs(f.grid.x[best] - x)) best = i;
  }
  std::vector<double> v, s;
  for (std::size_t iz = 0; iz < f.grid.z.size(); ++iz) {
    v.push_back(f.at(iz, best));
    if (!f.sigma.empty()) s.push_back(f.sigma[iz * f.grid.x.size() + best]);
  }
  char name[96];
  std::snprintf(name, sizeof name, "%s (x = %.3f m)", label.c_str(), f.grid.x[best]);
  json j = along_json(name, f.grid.z, v, s);
  j["source"] = label;
  return j;
}

std::vector<double> cross_section_sigma(const ColumnField& f) {
  if (f.sigma.empty()) return {};
  ColumnField s = f;
  for (std::size_t i = 0; i < s.value.size(); ++i) {
    s.value[i] = std::isfinite(f.value[i]) ? f.sigma[i] : kNaN;
  }
  return cross_section_mean(s);
}

// Eq. 2.5's particle from the axis with the observed speed there (§2.3), for the run's
// rotation and without it, as Fig. 2.8 draws both.
json frictionless_json(const DemTruth& dem, const ColumnField& observed, const char* source) {
  const auto mean = cross_section_mean(observed);
  const auto& z = observed.grid.z;
  std::size_t start = z.size();
  for (std::size_t i = 0; i < z.size(); ++i) {
    if (std::isfinite(mean[i]) && z[i] >= dem.z_axis_m - 1e-9) {
      start = i;
      break;
    }
  }
  json paths = json::array();
  if (start == z.size()) return paths;
  std::vector<double> rates = {*dem.chute.omega_rad_s};
  if (rates[0] != 0.0) rates.push_back(0.0);  // a rotating chute: the still one for reference
  for (double omega : rates) {
    FrictionlessParticleOptions o;
    o.inclination_rad = *dem.chute.inclination_rad;
    o.omega_rad_s = omega;
    o.z_axis_m = dem.z_axis_m;
    o.start_z_m = z[start];
    o.start_speed_m_s = mean[start];
    o.half_width_m = 0.5 * *dem.chute.width_m;
    o.length_m = *dem.chute.length_m;
    const ParticlePath p = frictionless_particle(o);
    char label[128];
    std::snprintf(label, sizeof label,
                  "single frictionless particle, %.0f rpm (eq. 2.5), from z = %.3f m at %.2f m/s",
                  omega * 60.0 / (2.0 * kPi), o.start_z_m, o.start_speed_m_s);
    paths.push_back({{"label", label},
                     {"z", p.z},
                     {"value", p.vz},
                     {"start_from", source},
                     {"start_z_m", o.start_z_m},
                     {"start_speed_m_s", o.start_speed_m_s}});
  }
  return paths;
}

json report_data(const ValidateInputs& in, const std::vector<Comparison>& comparisons,
                 const ValidateOptions& o) {
  const DemTruth& dem = in.dem;
  json data;
  data["chutelab_version"] = version_string();
  data["chute"] = {{"length_m", *dem.chute.length_m},
                   {"width_m", *dem.chute.width_m},
                   {"inclination_deg", rounded(*dem.chute.inclination_rad * 180.0 / kPi)},
                   {"omega_rpm", rounded(*dem.chute.omega_rad_s * 60.0 / (2.0 * kPi))},
                   {"z_axis_m", dem.z_axis_m},
                   {"diameter_m", dem.diameter_m}};
  data["dem_window"] = {{"t0_s", dem.t0_s},
                        {"t1_s", dem.t1_s},
                        {"steady", dem.steady},
                        {"fed_kg_s", number(dem.fed_kg_s)},
                        {"drained_kg_s", number(dem.drained_kg_s)},
                        {"window_given", dem.window_given}};
  data["piv_outside_chute"] = in.piv_outside;
  json inputs = json::array({provenance_json(dem.provenance)});
  if (in.piv) {
    json p = provenance_json(in.piv->provenance);
    p["pairs"] = in.piv->pairs;
    p["ensemble"] = in.piv->ensemble;
    p["columns_outside_chute"] = in.piv_outside;
    inputs.push_back(p);
  }
  if (in.ptv) {
    json p = provenance_json(in.ptv->provenance);
    p["masked_bed_height_columns"] = in.ptv->masked_bed_columns;
    p["bed_height_columns"] = in.ptv->bed_height.value.size();
    inputs.push_back(p);
  }
  if (in.sensors) inputs.push_back(provenance_json(in.sensors->provenance));
  data["inputs"] = inputs;
  json cs = json::array();
  for (const Comparison& c : comparisons) {
    cs.push_back({{"id", c.id},
                  {"quantity", c.quantity},
                  {"unit", c.unit},
                  {"measured", c.measured},
                  {"reference", c.reference},
                  {"figure", c.figure},
                  {"metrics", metrics_json(c.metrics)},
                  {"verdict", verdict(c)}});
  }
  data["comparisons"] = cs;

  // Maps (Fig. 2.7, 4.11): the model's and the measurements' fields over the chute.
  json maps = json::array({map_json("DEM bed height", "m", dem.bed_height),
                           map_json("DEM streamwise surface velocity", "m/s", dem.surface_vz)});
  if (in.ptv) maps.push_back(map_json("PTV bed height", "m", in.ptv->bed_height));
  if (in.piv) maps.push_back(map_json("PIV streamwise surface velocity", "m/s", in.piv->vz));
  if (in.ptv) maps.push_back(map_json("PTV streamwise surface velocity", "m/s", in.ptv->vz));
  data["maps"] = maps;

  json velocity = json::array(), height = json::array();
  json spanwise = json::array();
  for (double z : o.profile_z_m) {
    if (z > *dem.chute.length_m) continue;  // beyond the chute: no panel
    json v = json::array(), h = json::array(), u = json::array();
    for (json p : {profile_json("DEM", dem.surface_vx, z),
                   in.piv ? profile_json("PIV", in.piv->vx, z) : json(nullptr),
                   in.ptv ? profile_json("PTV", in.ptv->vx, z) : json(nullptr)}) {
      if (!p.is_null()) u.push_back(p);
    }
    spanwise.push_back({{"z", z}, {"series", u}});
    for (json p : {profile_json("DEM", dem.surface_vz, z),
                   in.piv ? profile_json("PIV", in.piv->vz, z) : json(nullptr),
                   in.ptv ? profile_json("PTV", in.ptv->vz, z) : json(nullptr)}) {
      if (!p.is_null()) v.push_back(p);
    }
    for (json p : {profile_json("DEM", dem.bed_height, z),
                   in.ptv ? profile_json("PTV", in.ptv->bed_height, z) : json(nullptr)}) {
      if (!p.is_null()) h.push_back(p);
    }
    velocity.push_back({{"z", z}, {"series", v}});
    height.push_back({{"z", z}, {"series", h}});
  }
  data["profiles"] = {{"velocity", velocity}, {"spanwise", spanwise}, {"bed_height", height}};

  json sensors = json::array();
  for (std::size_t k = 0; k < dem.sensor_height.size(); ++k) {
    const ColumnField& line = dem.sensor_height[k];
    json series = json::array({along_json("DEM (sensor-like)", line.grid.z, line.value)});
    if (in.ptv) {
      std::vector<double> h;
      for (double z : line.grid.z) {
        h.push_back(footprint_mean(in.ptv->bed_height, z, dem.sensor_x_m[k], o.sensor_side_m));
      }
      series.push_back(along_json("PTV (sensor-like)", line.grid.z, h));
    }
    json rig = json::array();
    if (in.sensors) {
      for (const SensorReading& s : in.sensors->sensors) {
        if (std::abs(s.x_m - dem.sensor_x_m[k]) <= 0.5 * o.sensor_side_m) {
          rig.push_back(
              {{"z", s.z_m}, {"x", s.x_m}, {"value", s.mean_m}, {"sigma", number(s.sigma_m)}});
        }
      }
    }
    sensors.push_back({{"x", dem.sensor_x_m[k]}, {"series", series}, {"rig", rig}});
  }
  data["along"] = sensors;

  json cross =
      json::array({along_json("DEM", dem.surface_vz.grid.z, cross_section_mean(dem.surface_vz))});
  if (in.piv) {
    cross.push_back(along_json("PIV", in.piv->vz.grid.z, cross_section_mean(in.piv->vz),
                               cross_section_sigma(in.piv->vz)));
  }
  if (in.ptv) {
    cross.push_back(along_json("PTV", in.ptv->vz.grid.z, cross_section_mean(in.ptv->vz),
                               cross_section_sigma(in.ptv->vz)));
  }
  const ColumnField& observed = in.piv ? in.piv->vz : in.ptv ? in.ptv->vz : dem.surface_vz;
  data["cross_section"] = {{"series", cross},
                           {"particle", frictionless_json(dem, observed,
                                                          in.piv   ? "PIV"
                                                          : in.ptv ? "PTV"
                                                                   : "DEM")}};

  // Fig. 4.15: along the chute at the left, centre and right (0.02, 0.04 and 0.06 m from the
  // left wall of the 0.08 m chute), at the nearest column of each field.
  json depth = json::array();
  for (double from_left : {0.25, 0.5, 0.75}) {
    const double x = 0.5 * *dem.chute.width_m - from_left * *dem.chute.width_m;
    json series = json::array({along_at_x_json("DEM", dem.surface_vy, x)});
    if (in.ptv) series.push_back(along_at_x_json("PTV", in.ptv->vy, x));
    depth.push_back({{"x", x}, {"series", series}});
  }
  data["depthwise"] = depth;
  return data;
}

void write_text(const std::filesystem::path& path, const std::string& text) {
  write_bytes_atomically(path, std::span<const char>(text.data(), text.size()));
}

std::string last_line(const std::filesystem::path& log) {
  std::ifstream in(log);
  std::string line, last;
  while (std::getline(in, line)) {
    if (!line.empty()) last = line;
  }
  return last;
}

// Runs `python ARGS…` (found on PATH if not a path) with stdin from /dev/null and its output
// in `log`; returns its exit status, −1 if it died by a signal. A program that cannot be
// started is a UserError naming it.
int run_python(const std::string& python, const std::vector<std::string>& args,
               const std::filesystem::path& log) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  std::vector<std::string> all = {python};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int err = posix_spawnp(&pid, python.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (err != 0) {
    throw UserError("cannot be run (" + std::string(std::strerror(err)) +
                        "): the report's figures need Debian's python3 with python3-matplotlib, "
                        "or CHUTELAB_PYTHON naming such an interpreter",
                    python);
  }
  int status = 0;
  pid_t done;
  while ((done = waitpid(pid, &status, 0)) < 0 && errno == EINTR) {
  }
  if (done != pid) throw InternalError("lost the figure script's process");
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// The shipped figure script, in the report folder: python3 report.py DIR (it writes the PNGs
// and index.html there). Its output goes to report.log.
void run_figure_script(const std::string& python, const std::filesystem::path& dir) {
  const auto log = dir / "report.log";
  if (run_python(python, {(dir / "report.py").string(), dir.string()}, log) != 0) {
    throw UserError("the report's figure script failed: " + last_line(log), python);
  }
}

}  // namespace

void check_figure_tools(const std::string& python) {
  const auto log = std::filesystem::temp_directory_path() /
                   ("chutelab_matplotlib_check_" + std::to_string(::getpid()) + ".log");
  const int status = run_python(python, {"-c", "import matplotlib, matplotlib.pyplot"}, log);
  const std::string why = last_line(log);
  std::filesystem::remove(log);
  if (status != 0) {
    throw UserError("cannot draw the report's figures (" + why +
                        "): install Debian's python3-matplotlib, or set CHUTELAB_PYTHON",
                    python);
  }
}

std::optional<FieldError> ValidateOptions::validate() const {
  if (dem.empty()) return FieldError{"dem", "no DEM run given: the model is the reference"};
  if (piv.empty() && ptv.empty() && sensors.empty()) {
    return FieldError{"piv", "no measurement given: PIV, PTV or sensor logs, one at least"};
  }
  if (out_dir.empty()) return FieldError{"out_dir", "no report folder given"};
  if (!(sensor_side_m > 0.0 && sensor_side_m < 1.0)) {
    return field_error("sensor_side_m", sensor_side_m, "m is outside (0, 1) m");
  }
  if (profile_z_m.empty()) return FieldError{"profile_z_m", "no profile position given"};
  for (std::size_t i = 0; i < profile_z_m.size(); ++i) {
    if (!(profile_z_m[i] >= 0.0 && profile_z_m[i] < 100.0)) {
      return field_error("profile_z_m[" + std::to_string(i) + "]", profile_z_m[i],
                         "m is outside [0, 100) m");
    }
  }
  return std::nullopt;
}

ValidateSummary run_validate(const ValidateOptions& o) {
  if (auto e = o.validate()) throw FieldUserError(*e);
  std::vector<NamedPath> inputs = {{o.dem, "dem"}};
  if (!o.piv.empty()) inputs.push_back({o.piv, "piv"});
  if (!o.ptv.empty()) inputs.push_back({o.ptv, "ptv"});
  if (!o.sensors.empty()) inputs.push_back({o.sensors, "sensors"});
  if (auto e = check_output_folder({o.out_dir, "out_dir"}, {o.replace, "replace"}, inputs)) {
    throw FieldUserError(*e);
  }

  check_figure_tools(o.python);  // before any work: the figures come last

  ValidateInputs in{read_dem_truth(o.dem), {}, 0, {}, {}};
  const std::string dem_name = "DEM run " + o.dem;
  if (!o.piv.empty()) {
    in.piv = read_piv_surface(o.piv);
    require_same_chute(in.dem.chute, dem_name, in.piv->chute, "PIV", o.piv);
    require_overlap(in.piv->vz.grid, "PIV", o.piv, in.dem.surface_vz.grid, "DEM");
    in.piv_outside = crop_to_chute(in.piv->vz, *in.dem.chute.length_m, *in.dem.chute.width_m);
    crop_to_chute(in.piv->vx, *in.dem.chute.length_m, *in.dem.chute.width_m);
    if (in.piv->vz.value.empty()) {
      throw UserError(
          "has no vector on the DEM's chute (check piv --origin, --scale, --downstream)", o.piv);
    }
  }
  if (!o.ptv.empty()) {
    in.ptv = read_ptv_surface(o.ptv);
    require_same_chute(in.dem.chute, dem_name, in.ptv->chute, "PTV fields", o.ptv);
    require_overlap(in.ptv->vz.grid, "PTV velocity", o.ptv, in.dem.surface_vz.grid, "DEM");
    require_overlap(in.ptv->bed_height.grid, "PTV bed-height", o.ptv, in.dem.bed_height.grid,
                    "DEM");
    if (in.piv) require_overlap(in.ptv->vz.grid, "PTV velocity", o.ptv, in.piv->vz.grid, "PIV");
  }
  if (!o.sensors.empty()) {
    in.sensors = read_sensor_log(o.sensors);
    const double half = 0.5 * *in.dem.chute.width_m, length = *in.dem.chute.length_m;
    for (const SensorReading& s : in.sensors->sensors) {
      if (s.z_m < 0.0 || s.z_m > length || std::abs(s.x_m) > half) {
        char m[160];
        std::snprintf(m, sizeof m,
                      "has a sensor at z = %.3f m, x = %.3f m, outside the DEM's chute", s.z_m,
                      s.x_m);
        throw UserError(m, o.sensors);
      }
    }
  }

  ValidateSummary summary;
  summary.comparisons = compare_inputs(in, o);
  const json data = report_data(in, summary.comparisons, o);
  json metrics = {{"chutelab_version", version_string()},
                  {"chute", data["chute"]},
                  {"dem_window", data["dem_window"]},
                  {"inputs", data["inputs"]},
                  {"comparisons", data["comparisons"]}};

  StagedFolder folder(o.out_dir, o.replace);
  write_text(folder.path() / "metrics.json", metrics.dump(2) + "\n");
  write_text(folder.path() / "report_data.json", data.dump() + "\n");
  write_text(folder.path() / "report.py", kReportScript);
  run_figure_script(o.python, folder.path());
  std::size_t figures = 0;
  for (const auto& e : std::filesystem::directory_iterator(folder.path())) {
    if (e.path().extension() == ".png") ++figures;
  }
  if (!std::filesystem::exists(folder.path() / "index.html")) {
    throw InternalError("the report script wrote no index.html");
  }
  folder.publish();
  summary.report = (std::filesystem::path(o.out_dir) / "index.html").string();
  summary.figures = figures;
  return summary;
}

}  // namespace chutelab::validate
