// Rendering throughput (not a test): frames/s of a 1024 × 128 px PTV-sized frame with about
// 3000 visible beads, the size of the rig's PTV cameras (§4.2).
#include <benchmark/benchmark.h>

#include <random>

#include "chutelab/data_synthetic/ptv_scene.hpp"
#include "chutelab/data_synthetic/render.hpp"

namespace {

using namespace chutelab;

struct PtvScene {
  synth::RayTable rays;
  synth::SphereScene scene;
};

// A PTV-sized camera over 3000 beads; the rays for `supersampling`.
PtvScene ptv_scene(int supersampling) {
  CameraIntrinsics in;
  in.width_px = 1024;
  in.height_px = 128;
  in.cx_px = 511.5;
  in.cy_px = 63.5;
  // 0.9 m of chute on 1024 px from 1.6 m: 0.88 mm per px, 3 mm beads 3.4 px across.
  in.pixel_pitch_m = in.focal_length_m / (1.6 * 1024.0 / 0.9);
  const PinholeCamera cam(in, look_at({0.0, 1.6, 0.45}, {0.0, 0.0, 0.45}, {1.0, 0.0, 0.0}));
  synth::SphereScene scene;
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> x(-0.0385, 0.0385), z(0.0, 0.9);
  for (int k = 0; k < 3000; ++k) {
    scene.centre.push_back({x(rng), 0.0015, z(rng)});
    scene.radius.push_back(0.0015);
  }
  return {synth::RayTable(cam, supersampling), std::move(scene)};
}

synth::RenderOptions ptv_options(int supersampling) {
  synth::RenderOptions o;
  o.supersampling = supersampling;
  o.base_rgb = {0.9, 0.9, 0.9};  // white base for PTV (§4.2)
  o.read_noise = 0.01;
  return o;
}

// Frames of a sequence, spread over threads as `synth` renders them.
void BM_RenderPtvFramesParallel(benchmark::State& state) {
  const int ss = static_cast<int>(state.range(0)), threads = static_cast<int>(state.range(1));
  const PtvScene s = ptv_scene(ss);
  const synth::RenderOptions o = ptv_options(ss);
  constexpr int kFrames = 16;
  for (auto _ : state) {
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
    for (int f = 0; f < kFrames; ++f) {
      synth::RenderOptions fo = o;
      fo.seed = static_cast<std::uint64_t>(f);
      const auto r = synth::render_spheres(s.rays, s.scene, fo);
      benchmark::DoNotOptimize(r.image.bytes().data());
    }
  }
  state.SetItemsProcessed(state.iterations() * kFrames);
}
BENCHMARK(BM_RenderPtvFramesParallel)
    ->ArgNames({"supersampling", "threads"})
    ->Args({1, 1})
    ->Args({1, 2})
    ->Args({2, 1})
    ->Args({2, 2})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

void BM_RenderPtvFrame(benchmark::State& state) {
  const int ss = static_cast<int>(state.range(0));
  const PtvScene s = ptv_scene(ss);
  const synth::RenderOptions o = ptv_options(ss);
  std::size_t visible = 0;
  for (auto _ : state) {
    const auto r = synth::render_spheres(s.rays, s.scene, o);
    visible = 0;
    for (auto v : r.visible) visible += v;
    benchmark::DoNotOptimize(r.image.bytes().data());
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["visible_beads"] = static_cast<double>(visible);
}
BENCHMARK(BM_RenderPtvFrame)
    ->ArgName("supersampling")
    ->Arg(1)
    ->Arg(2)
    ->Arg(3)
    ->Unit(benchmark::kMillisecond);

// The shipped rig case as `synth ptv` renders it: three cameras, about 6200 beads with motion
// blur (3 samples), frames × cameras spread over threads.
void BM_RenderRigPtvImages(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(0));
  const CaseFile file = CaseFile::load(std::string(CHUTELAB_EXAMPLES_DIR) + "/synth_ptv_rig.toml");
  const synth::PtvCase c = synth::read_ptv_case(file.root());
  const synth::AnalyticBed bed(c);
  std::vector<synth::RayTable> rays;
  for (const auto& cam : c.cameras) rays.emplace_back(cam.camera, c.render.supersampling);
  constexpr int kFrames = 8;
  std::vector<synth::FrameScene> frames;
  for (int f = 0; f < kFrames; ++f) frames.push_back(bed.frame(f / c.fps));
  const int cams = static_cast<int>(rays.size()), jobs = kFrames * cams;
  for (auto _ : state) {
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
    for (int k = 0; k < jobs; ++k) {
      synth::RenderOptions o = c.render;
      o.seed = static_cast<std::uint64_t>(k);
      const auto r = synth::render_spheres(rays[k % cams], frames[k / cams].spheres, o);
      benchmark::DoNotOptimize(r.image.bytes().data());
    }
  }
  state.SetItemsProcessed(state.iterations() * jobs);
  state.counters["beads"] = static_cast<double>(bed.size());
}
BENCHMARK(BM_RenderRigPtvImages)
    ->ArgName("threads")
    ->Arg(1)
    ->Arg(2)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
