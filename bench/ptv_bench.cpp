// PTV speed (not a test): the rig's three cameras at 400 tracers per frame (the case of
// tests/ptv/acceptance_test.cpp), calibrated by calib from synth calib views. The images are
// decoded once into memory; the benchmarks time what follows: one camera frame to particle
// images, one frame's correspondence, and the whole chain from images to tracks as
// track_sequence runs it (background, detection, matching, tracking), in frame-triplets per
// second on 1 and 2 threads. bench/ptv_command.sh times the whole command, PNG decoding included.
#include <benchmark/benchmark.h>
#include <omp.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <opencv2/core/utility.hpp>
#include <sstream>

#include "chutelab/calib/calibration_file.hpp"
#include "chutelab/calib/run.hpp"
#include "chutelab/core/image_io.hpp"
#include "chutelab/core/run_context.hpp"
#include "chutelab/data_synthetic/run.hpp"
#include "chutelab/ptv/pipeline.hpp"
#include "chutelab/ptv/preprocess.hpp"

namespace {

using namespace chutelab;

constexpr int kFrames = 64;

struct Rig {
  std::filesystem::path png;  // one frame of the middle camera, kept on disk
  std::vector<calib::NamedCameraModel> models;
  std::vector<std::vector<Image>> frames;  // [camera][frame]
  std::vector<ptv::Camera> cameras;
};

const Rig& rig() {
  static const Rig r = [] {
    RunContext quiet;
    quiet.quiet = true;
    set_run_context(quiet);
    const auto d = std::filesystem::temp_directory_path() /
                   ("chutelab_ptv_bench_" + std::to_string(::getpid()));
    std::filesystem::remove_all(d);
    std::filesystem::create_directories(d);
    std::ifstream in(std::string(CHUTELAB_EXAMPLES_DIR) + "/synth_ptv_rig.toml");
    std::stringstream text;
    text << in.rdbuf();
    std::string s = text.str();
    s.replace(s.find("tracer_fraction = 0.0333"), 24, "tracer_fraction = 0.0667");
    s.replace(s.find("frames = 40"), 11, "frames = " + std::to_string(kFrames));
    std::ofstream(d / "rig400.toml") << s;
    synth::SynthRunOptions so;
    so.case_path = (d / "rig400.toml").string();
    so.out_dir = (d / "views").string();
    synth::run_synth_calib(so);
    so.out_dir = (d / "seq").string();
    synth::run_synth_ptv(so);
    calib::CalibRunOptions co;
    co.manifest = (d / "views" / "manifest.toml").string();
    co.out = (d / "calib.h5").string();
    co.figures = false;
    calib::run_calib(co);
    Rig out;
    out.models = calib::read_calibration_models(co.out);
    for (const auto& m : out.models) {
      const ImageSequence seq = ImageSequence::open((d / "seq" / m.name / "*.png").string());
      std::vector<Image> frames;
      for (std::size_t f = 0; f < seq.size(); ++f) frames.push_back(seq.read(f));
      out.frames.push_back(std::move(frames));
    }
    for (const auto& m : out.models) out.cameras.push_back({m.name, &m.model});
    out.png = std::filesystem::temp_directory_path() /
              ("chutelab_ptv_bench_" + std::to_string(::getpid()) + ".png");
    std::filesystem::copy_file(d / "seq" / "middle" / "frame_000007.png", out.png,
                               std::filesystem::copy_options::overwrite_existing);
    std::filesystem::remove_all(d);
    return out;
  }();
  return r;
}

ptv::PtvOptions options() {
  ptv::PtvOptions o;
  o.fps = 2000.0;
  o.detection.tracers = ptv::TracerKind::blue;
  return o;
}

// What the whole command does first with every frame: decode a 1024 × 128 colour PNG.
void BM_DecodePng(benchmark::State& state) {
  const Rig& r = rig();
  for (auto _ : state) benchmark::DoNotOptimize(read_image(r.png).bytes().data());
  state.SetItemsProcessed(state.iterations());
  state.SetLabel(std::to_string(std::filesystem::file_size(r.png) / 1024) + " kB file");
}
BENCHMARK(BM_DecodePng)->Unit(benchmark::kMicrosecond);

void BM_DetectCameraFrame(benchmark::State& state) {
  const Rig& r = rig();
  const ptv::PtvOptions o = options();
  const Image bg = ptv::temporal_background(
      std::vector<Image>{ptv::tracer_signal(r.frames[1][0], o.detection.tracers),
                         ptv::tracer_signal(r.frames[1][kFrames / 2], o.detection.tracers)},
      ptv::BackgroundKind::minimum);
  std::size_t found = 0;
  ptv::DetectionStats st;
  for (auto _ : state) {
    Image s = ptv::tracer_signal(r.frames[1][7], o.detection.tracers);
    ptv::flatten_signal(s, bg, o.detection.highpass_block_px);
    found = ptv::detect_particles(s, o.detection, &st).size();
    benchmark::DoNotOptimize(found);
  }
  state.SetItemsProcessed(state.iterations());
  state.SetLabel(std::to_string(found) + " particle images, " + std::to_string(st.blobs) +
                 " blobs, " + std::to_string(st.split_blobs) + " split");
}
BENCHMARK(BM_DetectCameraFrame)->Unit(benchmark::kMicrosecond);

void BM_MatchFrame(benchmark::State& state) {
  const Rig& r = rig();
  const ptv::PtvOptions o = options();
  std::vector<ptv::Particles2D> images;
  for (std::size_t c = 0; c < r.cameras.size(); ++c) {
    Image s = ptv::tracer_signal(r.frames[c][7], o.detection.tracers);
    ptv::flatten_signal(s, {}, o.detection.highpass_block_px);
    images.push_back(ptv::detect_particles(s, o.detection));
  }
  std::vector<const CameraModel*> models;
  for (const auto& c : r.cameras) models.push_back(c.model);
  const ptv::Correspondence corr(models, o.correspondence);
  std::size_t found = 0;
  for (auto _ : state) {
    found = corr.match(images).size();
    benchmark::DoNotOptimize(found);
  }
  state.SetItemsProcessed(state.iterations());
  state.SetLabel(std::to_string(found) + " particles");
}
BENCHMARK(BM_MatchFrame)->Unit(benchmark::kMicrosecond);

// Images to tracks, frame-triplets per second, on state.range(0) threads. The 64 frames are
// played ten times over (a track breaks at each restart) so that the background, computed once
// per sequence from 64 sampled frames, weighs as little as in a run of the rig's thousands.
void BM_ImagesToTracks(benchmark::State& state) {
  const Rig& r = rig();
  constexpr std::size_t kPlayed = 10 * kFrames;
  omp_set_num_threads(static_cast<int>(state.range(0)));
  const ptv::FrameReader read = [&](std::size_t c, std::size_t f) {
    return r.frames[c][f % kFrames];
  };
  std::size_t tracks = 0;
  for (auto _ : state) {
    const ptv::TrackSet t = ptv::track_sequence(r.cameras, kPlayed, read, options());
    tracks = t.tracks.size();
    benchmark::DoNotOptimize(tracks);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * kPlayed));
  state.counters["frame_triplets_per_s"] = benchmark::Counter(
      static_cast<double>(state.iterations() * kPlayed), benchmark::Counter::kIsRate);
  state.SetLabel(std::to_string(tracks) + " tracks, " + std::to_string(state.range(0)) +
                 " threads");
}
BENCHMARK(BM_ImagesToTracks)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

int main(int argc, char** argv) {
  // As track_sequence runs them: OpenCV's own pool off (it would only contend with OpenMP).
  cv::setNumThreads(0);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  std::filesystem::remove(rig().png);
  return 0;
}
