// Calibration speed (not a test): the rig's 12 views (3 cameras × 4 plate heights of
// examples/synth_ptv_rig.toml) through the whole `chutelab calib` pipeline as run_calib runs it:
// images read, dots detected and indexed, bundle adjustment with plate refinement, the model
// fitted, CALIB.h5 and the residual figures written. Also the per-view detection alone.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <filesystem>

#include "chutelab/calib/plate_grid.hpp"
#include "chutelab/calib/run.hpp"
#include "chutelab/core/calibration_manifest.hpp"
#include "chutelab/core/image_io.hpp"
#include "chutelab/core/run_context.hpp"
#include "chutelab/data_synthetic/run.hpp"

namespace {

using namespace chutelab;

const std::filesystem::path& rig_views() {
  static const std::filesystem::path dir = [] {
    const auto d = std::filesystem::temp_directory_path() /
                   ("chutelab_calib_bench_" + std::to_string(::getpid()));
    std::filesystem::remove_all(d);
    std::filesystem::create_directories(d);
    synth::SynthRunOptions o;
    o.case_path = std::string(CHUTELAB_EXAMPLES_DIR) + "/synth_ptv_rig.toml";
    o.out_dir = (d / "views").string();
    synth::run_synth_calib(o);
    return d;
  }();
  return dir;
}

void BM_CalibRig(benchmark::State& state) {
  const auto model = state.range(0) ? CameraModelKind::pinhole : CameraModelKind::polynomial;
  calib::CalibRunOptions o;
  o.manifest = (rig_views() / "views" / "manifest.toml").string();
  o.out = (rig_views() / "calib.h5").string();
  o.model = model;
  for (auto _ : state) {
    const auto s = calib::run_calib(o);
    benchmark::DoNotOptimize(s.calibration.cameras.data());
  }
  state.SetItemsProcessed(state.iterations() * 12);
  state.SetLabel(std::string(enum_to_string(model)) + ", 12 views");
}
BENCHMARK(BM_CalibRig)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_DetectAndIndexView(benchmark::State& state) {
  const Image view = read_image(rig_views() / "views" / "middle" / "plate_000000.png");
  const PlateLayout plate = read_manifest(rig_views() / "views" / "manifest.toml").plate;
  for (auto _ : state) {
    const auto d = calib::detect_dots(view, {});
    const auto r = calib::index_plate(d, plate);
    benchmark::DoNotOptimize(r.indexing);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_DetectAndIndexView)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  RunContext quiet;
  quiet.quiet = true;
  set_run_context(quiet);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  std::filesystem::remove_all(rig_views());
}
