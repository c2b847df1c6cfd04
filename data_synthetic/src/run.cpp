#include "chutelab/data_synthetic/run.hpp"

#include "chutelab/core/error.hpp"
#include "chutelab/core/field_error.hpp"
#include "chutelab/core/outputs.hpp"
#include "chutelab/data_synthetic/ptv_scene.hpp"

namespace chutelab::synth {

namespace {

// The case, read and checked whole before anything is written, and the output folder: an empty
// or new one (or --force), written under OUT.tmp/ and renamed into place when complete, so that
// frames of an earlier run never mix with these.
CaseFile load_case(const SynthRunOptions& o) {
  if (auto e = check_output_folder({o.out_dir, "out_dir"}, {o.force, "force"},
                                   {{o.case_path, "case_path"}, {o.from_run, "from_run"}})) {
    throw FieldUserError(*e);
  }
  return CaseFile::load(o.case_path);
}

template <class Render>
SynthSummary render_staged(const SynthRunOptions& o, Render&& render) {
  StagedFolder out(o.out_dir, o.force);
  const SynthSummary s = render(out.path());
  out.publish();
  return s;
}

}  // namespace

SynthSummary run_synth_piv(const SynthRunOptions& o) {
  const CaseFile file = load_case(o);
  const PivSceneOptions scene = read_piv_scene(file.root());
  file.reject_unknown_keys();  // before anything is written
  std::vector<FrameScene> frames;
  if (o.from_run.empty()) {
    frames = analytic_frames(scene);
  } else {
    const dem::RunReader run(o.from_run);
    frames = dem_frames(run, scene, o.from_run);
  }
  return render_staged(o, [&](const std::filesystem::path& dir) {
    return render_piv_frames(frames, scene, dir, file.text());
  });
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
    return render_staged(o, [&](const std::filesystem::path& dir) {
      return render_ptv_sequence(c, static_cast<std::size_t>(c.frames), source, dir, file.text());
    });
  }
  const dem::RunReader run(o.from_run);
  if (run.snapshot_count() == 0) throw UserError("the DEM run has no snapshots", o.from_run);
  const FrameSource source = [&](std::size_t f) {
    return dem_frame(run, f, c.seed, c.bed.tracer_fraction);
  };
  return render_staged(o, [&](const std::filesystem::path& dir) {
    return render_ptv_sequence(c, run.snapshot_count(), source, dir, file.text());
  });
}

SynthSummary run_synth_calib(const SynthRunOptions& o) {
  if (!o.from_run.empty()) throw FieldUserError({"from_run", "synth calib renders the plate only"});
  const CaseFile file = load_case(o);
  const PtvCase c = read_ptv_case(file.root());
  file.reject_unknown_keys();
  return render_staged(o, [&](const std::filesystem::path& dir) {
    return render_calibration_views(c, dir, file.text());
  });
}

}  // namespace chutelab::synth
