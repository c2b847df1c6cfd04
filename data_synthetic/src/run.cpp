#include "chutelab/data_synthetic/run.hpp"

#include "chutelab/core/error.hpp"
#include "chutelab/data_synthetic/ptv_scene.hpp"

namespace chutelab::synth {

namespace {

CaseFile load_case(const SynthRunOptions& o) {
  if (o.out_dir.empty()) throw UserError("give the output directory with --out DIR", "--out");
  return CaseFile::load(o.case_path);
}

}  // namespace

SynthSummary run_synth_piv(const SynthRunOptions& o) {
  const CaseFile file = load_case(o);
  const PivSceneOptions scene = read_piv_scene(file.root());
  file.reject_unknown_keys();  // before anything is written
  if (o.from_run.empty())
    return render_piv_frames(analytic_frames(scene), scene, o.out_dir, file.text());
  const dem::RunReader run(o.from_run);
  return render_piv_frames(dem_frames(run, scene), scene, o.out_dir, file.text());
}

SynthSummary run_synth_ptv(const SynthRunOptions& o) {
  const CaseFile file = load_case(o);
  const PtvCase c = read_ptv_case(file.root());
  file.reject_unknown_keys();
  if (o.from_run.empty()) {
    const AnalyticBed bed(c);
    const FrameSource source = [&](std::size_t f) {
      return bed.frame(static_cast<double>(f) / c.fps);
    };
    return render_ptv_sequence(c, static_cast<std::size_t>(c.frames), source, o.out_dir,
                               file.text());
  }
  const dem::RunReader run(o.from_run);
  if (run.snapshot_count() == 0) throw UserError("the DEM run has no snapshots", o.from_run);
  const FrameSource source = [&](std::size_t f) {
    return dem_frame(run, f, c.seed, c.bed.tracer_fraction);
  };
  return render_ptv_sequence(c, run.snapshot_count(), source, o.out_dir, file.text());
}

SynthSummary run_synth_calib(const SynthRunOptions& o) {
  if (!o.from_run.empty()) throw UserError("synth calib renders the plate only", "--from");
  const CaseFile file = load_case(o);
  const PtvCase c = read_ptv_case(file.root());
  file.reject_unknown_keys();
  return render_calibration_views(c, o.out_dir, file.text());
}

}  // namespace chutelab::synth
