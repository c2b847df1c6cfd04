#include "chutelab/data_synthetic/run.hpp"

#include "chutelab/core/error.hpp"

namespace chutelab::synth {

SynthSummary run_synth_piv(const SynthRunOptions& o) {
  if (o.out_dir.empty()) throw UserError("give the output directory with --out DIR", "--out");
  const CaseFile file = CaseFile::load(o.case_path);
  const PivSceneOptions scene = read_piv_scene(file.root());
  file.reject_unknown_keys();  // before anything is written
  if (o.from_run.empty())
    return render_piv_frames(analytic_frames(scene), scene, o.out_dir, file.text());
  const dem::RunReader run(o.from_run);
  return render_piv_frames(dem_frames(run, scene), scene, o.out_dir, file.text());
}

}  // namespace chutelab::synth
