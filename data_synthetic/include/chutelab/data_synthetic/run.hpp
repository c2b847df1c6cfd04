#pragma once
// `chutelab synth piv CASE.toml --out DIR`: the program parses flags into SynthRunOptions and
// calls run_synth_piv; the tests do the same.
#include <string>

#include "chutelab/data_synthetic/piv_scene.hpp"

namespace chutelab::synth {

struct SynthRunOptions {
  std::string case_path;
  std::string out_dir;
  std::string from_run;  // a DEM run file: render its snapshots instead of the analytic flow
};

SynthSummary run_synth_piv(const SynthRunOptions& options);

}  // namespace chutelab::synth
