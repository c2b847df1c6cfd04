#pragma once
// `chutelab demo`: the whole loop of DESIGN.md's pipeline on an embedded case that needs no
// files. A short DEM of the rig's chute rotating at 16 rpm (§3.5; enough to push the bed to the
// right wall by Coriolis), rendered as the PIV camera's double frames, the calibration plate and
// the three PTV cameras' sequences; then calibration, PIV, PTV and their fields, and the
// validation report. Every stage is the library call its command makes, and the folder gets a
// commands.sh with the same chain as chutelab commands, to run or adapt by hand.

#include <string>
#include <vector>

#include "chutelab/validate/report.hpp"

namespace chutelab::demo {

struct DemoOptions {
  std::string out_dir = "demo";  // written as OUT.tmp/ and renamed when complete
  bool quick = false;            // the ≤ 2-minute version the test suite runs
  bool replace = false;          // replace an existing folder
  std::string python = "/usr/bin/python3";
};

// The case the demo runs, chosen by `quick`.
struct DemoCase {
  double chute_length_m, mass_rate_kg_s, spinup_s, record_s;
  double piv_pair_interval_s;  // between double frames
  const char* description;
};
DemoCase demo_case(bool quick);

struct StageTime {
  std::string name;
  double seconds;
};

struct DemoSummary {
  std::string report;  // OUT/report/index.html
  std::vector<validate::Comparison> comparisons;
  std::vector<validate::Comparison> headline;  // PIV and PTV against the model, and each other
  std::vector<StageTime> stages;
  double seconds = 0.0;
};

DemoSummary run_demo(const DemoOptions& options);

}  // namespace chutelab::demo
