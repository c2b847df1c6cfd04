// PIV throughput on rig-sized pairs (1080 × 170 px, §2.2): 32 → 16 px, 50 % overlap,
// deformation on. Prints pairs/s (items) and vectors/s (counters). Not a test.
//
//   build/bench/piv_bench --write-frames DIR [PAIRS] [--lzw]   writes PAIRS (100) double frames
//       as 16-bit TIFFs for bench/piv_command.sh: uncompressed as cameras write them, or LZW
//       with the horizontal predictor as OpenCV does
#include <benchmark/benchmark.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <string>

#include "../tests/support/particle_images.hpp"
#include "chutelab/core/image_io.hpp"
#include "chutelab/core/run_context.hpp"
#include "chutelab/piv/correlation.hpp"
#include "chutelab/piv/deform.hpp"
#include "chutelab/piv/multipass.hpp"
#include "chutelab/piv/run.hpp"
#include "chutelab/piv/uncertainty.hpp"

namespace {

using namespace chutelab;

const testing::ImagePair& rig_pair(unsigned seed = 1) {
  static std::map<unsigned, testing::ImagePair> cache;
  auto it = cache.find(seed);
  if (it == cache.end()) {
    testing::ParticleImageOptions o;
    o.width = 1080;
    o.height = 170;
    o.diameter_px = 4.5;   // the rig's 4–5 px particle images
    o.density_ppp = 0.03;  // dense bed surface
    o.seed = seed;
    // An accelerating chute flow: 6 → 10 px streamwise, a little spanwise drift.
    it =
        cache
            .emplace(
                seed,
                testing::make_particle_pair(
                    o,
                    [](double x, double y) {
                      return std::array<double, 2>{6.0 + 4.0 * x / 1080.0, 0.3 * (y - 85.0) / 85.0};
                    }))
            .first;
  }
  return it->second;
}

piv::PivOptions bench_options(int repeats, bool uncertainty) {
  piv::PivOptions o;
  o.passes = {{32, 0.5}, {16, 0.5}};
  o.final_repeats = repeats;
  o.uncertainty.method =
      uncertainty ? piv::UncertaintyMethod::statistics : piv::UncertaintyMethod::off;
  return o;
}

// One pair, windows spread over the threads.
void BM_PivPair(benchmark::State& state) {
  omp_set_num_threads(static_cast<int>(state.range(0)));
  const auto& pair = rig_pair();
  piv::PivProcessor piv(bench_options(static_cast<int>(state.range(1)), state.range(2) != 0), 1080,
                        170);
  piv::PivWorkspace ws = piv.make_workspace();
  for (auto _ : state) {
    auto r = piv.process_pair(pair.a, pair.b, {}, ws);
    benchmark::DoNotOptimize(r.field.u.data());
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["vectors/s"] = benchmark::Counter(
      static_cast<double>(state.iterations() * piv.grid().size()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_PivPair)
    ->ArgNames({"threads", "repeats", "uncertainty"})
    ->Args({1, 0, 1})
    ->Args({1, 1, 0})
    ->Args({1, 1, 1})
    ->Args({1, 2, 1})
    ->Args({2, 0, 1})
    ->Args({2, 1, 0})
    ->Args({2, 1, 1})
    ->Args({2, 2, 1})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// A sequence as `chutelab piv --sequence` runs it: pairs spread over the threads.
void BM_PivSequence(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(0));
  omp_set_num_threads(threads);  // else a one-thread team would still split each pair's windows
  std::vector<const testing::ImagePair*> pairs;
  for (unsigned s = 1; s <= 8; ++s) pairs.push_back(&rig_pair(s));
  piv::PivProcessor piv(bench_options(static_cast<int>(state.range(1)), state.range(2) != 0), 1080,
                        170);
  for (auto _ : state) {
#pragma omp parallel num_threads(threads)
    {
      piv::PivWorkspace ws = piv.make_workspace();
#pragma omp for schedule(dynamic, 1)
      for (std::size_t k = 0; k < pairs.size(); ++k) {
        auto r = piv.process_pair(pairs[k]->a, pairs[k]->b, {}, ws);
        benchmark::DoNotOptimize(r.field.u.data());
      }
    }
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(pairs.size()));
  state.counters["vectors/s"] =
      benchmark::Counter(static_cast<double>(state.iterations() * pairs.size() * piv.grid().size()),
                         benchmark::Counter::kIsRate);
}
BENCHMARK(BM_PivSequence)
    ->ArgNames({"threads", "repeats", "uncertainty"})
    ->Args({1, 0, 1})
    ->Args({1, 2, 1})
    ->Args({2, 0, 1})
    ->Args({2, 1, 0})
    ->Args({2, 1, 1})
    ->Args({2, 2, 1})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// Loads the windows at (300, 40) of a rig pair into the correlator, B's shifted by shift_x px.
// The flow there moves 7.1 px: a shift of 6 leaves the peak near (1, 0), as in deformed passes,
// and 0 leaves it at the flow's displacement, as in the first pass.
void fill_rig_windows(piv::Correlator& corr, int n, int shift_x) {
  const auto& pair = rig_pair();
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n; ++x) {
      const std::size_t row = static_cast<std::size_t>(y + 40) * 1080;
      corr.window_a()[y * n + x] = pair.a[row + x + 300];
      corr.window_b()[y * n + x] = pair.b[row + x + 300 + shift_x];
    }
  }
}

// One window correlation with peak search: the innermost step.
void BM_CorrelateWindow(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  piv::CorrelationPlan plan(n, piv::CorrelationMode::circular);
  piv::Correlator corr(plan);
  fill_rig_windows(corr, n, 0);
  for (auto _ : state) {
    const auto raw = corr.correlate();
    auto peak = piv::find_correlation_peak(raw.plane, plan.size(), n, plan.mode(), 1.0);
    benchmark::DoNotOptimize(peak);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_CorrelateWindow)->ArgName("window")->Arg(16)->Arg(32)->Arg(64);

// The peak search alone, with and without the second peak, on a rig window's plane.
void BM_FindPeak(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  piv::CorrelationPlan plan(n, piv::CorrelationMode::circular);
  piv::Correlator corr(plan);
  fill_rig_windows(corr, n, 6);
  const auto raw = corr.correlate();
  for (auto _ : state) {
    auto peak =
        piv::find_correlation_peak(raw.plane, plan.size(), n, plan.mode(), 1.0, state.range(1));
    benchmark::DoNotOptimize(peak);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_FindPeak)->ArgNames({"window", "second"})->ArgsProduct({{16, 32}, {0, 1}});

// Correlation statistics of one window pair (both directions), as the final run computes them.
void BM_CorrelationStatistics(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  piv::CorrelationPlan plan(n, piv::CorrelationMode::circular);
  piv::Correlator corr(plan);
  fill_rig_windows(corr, n, 6);
  const auto raw = corr.correlate();
  const auto peak = piv::find_correlation_peak(raw.plane, plan.size(), n, plan.mode(), 1.0);
  for (auto _ : state) {
    auto sigma = piv::correlation_statistics(corr.mean_free_a(), corr.mean_free_b(), plan.size(),
                                             peak, 2.0, true);
    benchmark::DoNotOptimize(sigma);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_CorrelationStatistics)->ArgName("window")->Arg(16)->Arg(32);

// Resampling both frames of a pair along a predictor: the cost of one deformed pass.
void BM_DeformPair(benchmark::State& state) {
  const auto& pair = rig_pair();
  const auto method = static_cast<piv::Interpolation>(state.range(0));
  piv::ResamplingImage ra, rb;
  piv::prepare_resampling(pair.a, 1080, 170, method, ra);
  piv::prepare_resampling(pair.b, 1080, 170, method, rb);
  VectorField2D field = VectorField2D::zeros(Grid2D{66, 9, 15.5, 15.5, 16, 16});
  for (auto& u : field.u) u = 7.3;
  std::vector<float> oa(pair.a.size()), ob(pair.b.size());
  for (auto _ : state) {
    piv::deform_symmetric(ra, rb, field, oa, ob);
    benchmark::DoNotOptimize(oa.data());
  }
  state.SetItemsProcessed(state.iterations());
  state.SetLabel(std::string(piv::to_string(method)));
}
BENCHMARK(BM_DeformPair)->ArgName("method")->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

// The B-spline prefilter of both frames of a pair: once per pair, before the first deformation.
void BM_PrepareResampling(benchmark::State& state) {
  const auto& pair = rig_pair();
  const auto method = static_cast<piv::Interpolation>(state.range(0));
  piv::ResamplingImage ra, rb;
  for (auto _ : state) {
    piv::prepare_resampling(pair.a, 1080, 170, method, ra);
    piv::prepare_resampling(pair.b, 1080, 170, method, rb);
    benchmark::DoNotOptimize(ra.data.data());
  }
  state.SetItemsProcessed(state.iterations());
  state.SetLabel(std::string(piv::to_string(method)));
}
BENCHMARK(BM_PrepareResampling)->ArgName("method")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// A rig frame as the camera stores it: 16 bits, the particle images' peak near 40 000.
Image to_u16(const std::vector<float>& frame) {
  Image image(1080, 170, 1, PixelType::u16);
  auto out = image.samples<std::uint16_t>();
  for (std::size_t k = 0; k < frame.size(); ++k) {
    out[k] = static_cast<std::uint16_t>(std::clamp(std::lround(200.0f * frame[k]), 0L, 65535L));
  }
  return image;
}

void write_frames(const std::filesystem::path& dir, int pairs,
                  TiffCompression compression = TiffCompression::none) {
  std::filesystem::create_directories(dir);
  for (int p = 0; p < pairs; ++p) {
    const auto& pair = rig_pair(static_cast<unsigned>(1000 + p));
    char name[64];
    std::snprintf(name, sizeof name, "frame_%06d.tif", 2 * p);
    write_tiff_pages(dir / name, {to_u16(pair.a)}, compression);
    std::snprintf(name, sizeof name, "frame_%06d.tif", 2 * p + 1);
    write_tiff_pages(dir / name, {to_u16(pair.b)}, compression);
  }
}

// The whole command in-process (what `chutelab piv --sequence` does after start-up): 16-bit
// TIFFs read from disk, every pair at the defaults (uncertainty on), the HDF5 file written.
void BM_PivCommand(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(0));
  RunContext context;
  context.threads = threads;
  context.quiet = true;
  set_run_context(context);
  const int pairs = 100;
  const auto dir = std::filesystem::temp_directory_path() / "chutelab_piv_bench_raw_frames";
  if (!std::filesystem::exists(dir / "frame_000199.tif")) write_frames(dir, pairs);
  piv::PivRunOptions o;
  o.sequence = (dir / "frame_*.tif").string();
  o.out_h5 = (std::filesystem::temp_directory_path() / "chutelab_piv_bench.h5").string();
  for (auto _ : state) benchmark::DoNotOptimize(piv::run_piv(o));
  state.SetItemsProcessed(state.iterations() * pairs);
}
BENCHMARK(BM_PivCommand)
    ->ArgName("threads")
    ->Arg(1)
    ->Arg(2)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 3 && std::strcmp(argv[1], "--write-frames") == 0) {
    const bool lzw = std::strcmp(argv[argc - 1], "--lzw") == 0;
    const int positional = argc - (lzw ? 1 : 0);
    const int pairs = positional >= 4 ? std::atoi(argv[3]) : 100;
    if (pairs < 1) {
      std::fprintf(stderr, "piv_bench: --write-frames: '%s' is not a count of pairs\n", argv[3]);
      return 1;
    }
    write_frames(argv[2], pairs, lzw ? TiffCompression::lzw : TiffCompression::none);
    return 0;
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
