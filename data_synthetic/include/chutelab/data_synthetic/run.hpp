#pragma once
// `chutelab synth piv|ptv|calib CASE.toml --out DIR [--from RUN.h5]`: the program parses flags
// into SynthRunOptions and calls these; the tests do the same.
#include <string>

#include "chutelab/data_synthetic/piv_scene.hpp"

namespace chutelab::synth {

struct SynthRunOptions {
  std::string case_path;
  std::string out_dir;   // written as OUT.tmp/ and renamed into place when complete
  std::string from_run;  // a DEM run file: render its snapshots instead of the analytic scene
  bool force = false;    // replace a folder that is not empty (else a FieldUserError, "out_dir")
};

SynthSummary run_synth_piv(const SynthRunOptions& options);
// Every snapshot of the run (--from) or sequence.frames frames of the analytic bed.
SynthSummary run_synth_ptv(const SynthRunOptions& options);
SynthSummary run_synth_calib(const SynthRunOptions& options);

}  // namespace chutelab::synth
