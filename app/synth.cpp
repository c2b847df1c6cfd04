// chutelab synth piv|ptv|calib: synthetic images with their truth (issue #5; docs/synthetic.md).
#include <cstdio>
#include <memory>

#include "chutelab/core/field_error.hpp"
#include "chutelab/core/run_context.hpp"
#include "chutelab/data_synthetic/run.hpp"
#include "commands.hpp"

namespace chutelab::app {

namespace {

// Which flag sets which SynthRunOptions field.
constexpr FieldInput kSynthFlags[] = {
    {"case_path", "case"}, {"out_dir", "--out"}, {"from_run", "--from"}, {"force", "--force"}};

using Runner = synth::SynthSummary (*)(const synth::SynthRunOptions&);

void add_scene(CLI::App& sub, const char* name, const char* help, const char* out_help,
               const char* from_help, Runner runner, std::shared_ptr<Runner> chosen,
               const std::shared_ptr<synth::SynthRunOptions>& o) {
  CLI::App* cmd = sub.add_subcommand(name, help);
  cmd->add_option("case", o->case_path, "Case file (TOML, keys in docs/synthetic.md)")->required();
  cmd->add_option("--out", o->out_dir, out_help)->required();
  cmd->add_flag("--force", o->force, "Replace the output folder if it is not empty");
  if (from_help) cmd->add_option("--from", o->from_run, from_help);
  cmd->callback([chosen, runner] { *chosen = runner; });
}

}  // namespace

Action add_synth_command(CLI::App& sub) {
  sub.require_subcommand(1);
  auto o = std::make_shared<synth::SynthRunOptions>();
  auto chosen = std::make_shared<Runner>(nullptr);
  add_scene(sub, "piv", "Double-frame PIV images of beads in an analytic surface flow",
            "Output directory: frame_NNNNNN.png and truth.h5",
            "Render the snapshots of this DEM run (consecutive snapshots form the pairs)",
            synth::run_synth_piv, chosen, o);
  add_scene(sub, "ptv", "Image sequences of the PTV cameras: a bed of beads on known 3D tracks",
            "Output directory: CAMERA/frame_NNNNNN.png per camera and truth.h5",
            "Render every snapshot of this DEM run instead (write it at 2000 fps)",
            synth::run_synth_ptv, chosen, o);
  add_scene(sub, "calib", "The calibration plate at each height, seen by every PTV camera",
            "Output directory: CAMERA/plate_NNNNNN.png per camera and truth.h5", nullptr,
            synth::run_synth_calib, chosen, o);
  return [o, chosen] {
    synth::SynthSummary s;
    with_field_inputs(kSynthFlags, [&] { s = (*chosen)(*o); });
    if (!run_context().quiet) {
      std::fprintf(stderr, "synth: %zu images of %zu %s (%.1f%% in view) in %s\n", s.images,
                   s.objects, s.object_name.c_str(), 100.0 * s.visible_fraction,
                   o->out_dir.c_str());
    }
  };
}

}  // namespace chutelab::app
