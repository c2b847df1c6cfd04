// chutelab demo: the whole pipeline on an embedded case, ending in a report (issue #13;
// docs/validate.md).
#include <cstdio>
#include <cstdlib>
#include <memory>

#include "chutelab/core/field_error.hpp"
#include "chutelab/core/progress.hpp"
#include "chutelab/core/run_context.hpp"
#include "chutelab/demo/demo.hpp"
#include "commands.hpp"

namespace chutelab::app {
namespace {

constexpr FieldInput kDemoFlags[] = {{"out_dir", "--out"}, {"replace", "--force"}};

}  // namespace

Action add_demo_command(CLI::App& sub) {
  auto o = std::make_shared<demo::DemoOptions>();
  sub.add_option("--out", o->out_dir, "Folder for everything the demo makes (report/ inside)")
      ->capture_default_str();
  sub.add_flag("--quick", o->quick,
               "A shorter chute and run: about 40 s on 2 cores (the tests run it)");
  sub.add_flag("--force", o->replace, "Replace the folder if it is not empty");
  return [o] {
    if (const char* python = std::getenv("CHUTELAB_PYTHON")) o->python = python;
    demo::DemoSummary s;
    with_field_inputs(kDemoFlags, [&] { s = demo::run_demo(*o); });
    std::printf("demo: done in %s\n", format_duration(s.seconds).c_str());
    for (const auto& t : s.stages) {
      std::printf("  %-62s %s\n", t.name.c_str(), format_duration(t.seconds).c_str());
    }
    std::printf("Headline (measured against the DEM's truth):\n");
    for (const auto& c : s.headline) {
      const bool mm = c.unit == "m";
      const double k = mm ? 1e3 : 1.0;
      std::printf("  %-46s %-20s vs %-20s bias %+.3g, RMS %.3g %s over %zu columns\n",
                  c.quantity.c_str(), c.measured.c_str(), c.reference.c_str(), c.metrics.bias * k,
                  c.metrics.rms * k, mm ? "mm" : c.unit.c_str(), c.metrics.compared);
    }
    std::printf("Report: %s\n", s.report.c_str());
  };
}

}  // namespace chutelab::app
