// chutelab synth piv: synthetic PIV sequences with their truth (issue #5; docs/synthetic.md).
#include <cstdio>
#include <memory>

#include "chutelab/core/run_context.hpp"
#include "chutelab/data_synthetic/run.hpp"
#include "commands.hpp"

namespace chutelab::app {

Action add_synth_command(CLI::App& sub) {
  sub.require_subcommand(1);
  auto o = std::make_shared<synth::SynthRunOptions>();
  CLI::App* piv =
      sub.add_subcommand("piv", "Double-frame PIV images of beads in an analytic surface flow");
  piv->add_option("case", o->case_path, "Case file (TOML, keys in docs/synthetic.md)")->required();
  piv->add_option("--out", o->out_dir, "Output directory: frame_NNNNNN.png and truth.h5")
      ->required();
  piv->add_option("--from", o->from_run,
                  "Render the snapshots of this DEM run (consecutive snapshots form the pairs)");
  return [o] {
    const synth::SynthSummary s = synth::run_synth_piv(*o);
    if (!run_context().quiet) {
      std::fprintf(stderr, "synth: %zu frames of %zu beads (%.0f%% visible) in %s\n", s.frames,
                   s.beads, 100.0 * s.visible_fraction, o->out_dir.c_str());
    }
  };
}

}  // namespace chutelab::app
