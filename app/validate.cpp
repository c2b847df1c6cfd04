// chutelab validate: measurements against the DEM and each other, as a report (issue #13;
// docs/validate.md).
#include <cstdio>
#include <cstdlib>
#include <memory>

#include "chutelab/core/field_error.hpp"
#include "chutelab/core/run_context.hpp"
#include "chutelab/validate/report.hpp"
#include "commands.hpp"

namespace chutelab::app {
namespace {

constexpr FieldInput kValidateFlags[] = {
    {"dem", "--dem"},
    {"piv", "--piv"},
    {"ptv", "--ptv"},
    {"sensors", "--sensors"},
    {"out_dir", "--out"},
    {"replace", "--force"},
    {"sensor_side_m", "--sensor-size"},
};

}  // namespace

Action add_validate_command(CLI::App& sub) {
  auto o = std::make_shared<validate::ValidateOptions>();
  sub.add_option("--dem", o->dem, "DEM chute run (RUN.h5) or its measurements (dem measure)")
      ->required();
  sub.add_option("--piv", o->piv,
                 "PIV result with velocities in the chute frame (piv --dt, --scale, --origin)");
  sub.add_option("--ptv", o->ptv, "PTV surface fields (ptv fields)");
  sub.add_option("--sensors", o->sensors, "The rig's height sensors: CSV t,z,x,height (s, m)");
  sub.add_option("--out", o->out_dir, "Report folder: index.html, metrics.json, figures")
      ->required();
  sub.add_flag("--force", o->replace, "Replace the report folder if it is not empty");
  sub.add_option("--sensor-size", o->sensor_side_m, "Height sensor footprint (m, §3.3)")
      ->capture_default_str();
  return [o] {
    if (const char* python = std::getenv("CHUTELAB_PYTHON")) o->python = python;
    validate::ValidateSummary s;
    with_field_inputs(kValidateFlags, [&] { s = validate::run_validate(*o); });
    // The results are the command's output: on stdout, whatever --quiet says of progress.
    for (const auto& c : s.comparisons) {
      const bool metres = c.unit == "m";
      const double k = metres ? 1e3 : 1.0;
      std::printf("%-46s %-20s vs %-20s bias %+9.3g, RMS %8.3g %s over %zu\n", c.quantity.c_str(),
                  c.measured.c_str(), c.reference.c_str(), c.metrics.bias * k, c.metrics.rms * k,
                  metres ? "mm" : c.unit.c_str(), c.metrics.compared);
    }
    std::printf("Report: %s (%zu figures)\n", s.report.c_str(), s.figures);
  };
}

}  // namespace chutelab::app
