// ptv_score TRUTH.h5 TRACKS.h5 [--tolerance M] [--visible F] [--triangulated]: how well `chutelab
// ptv` found the tracers of a `chutelab synth ptv` sequence (ptv/score.hpp, docs/ptv.md "Scoring").
// The tests and bench/ptv_command.sh use the same scorer.
#include <cstdio>
#include <exception>
#include <string>

#include "chutelab/core/error.hpp"
#include "chutelab/ptv/score.hpp"

namespace {
constexpr const char* kUsage =
    "usage: ptv_score TRUTH.h5 TRACKS.h5 [--tolerance METRES] [--visible FRACTION] "
    "[--triangulated]\n";
}  // namespace

int main(int argc, char** argv) {
  if (argc == 2 && (std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h")) {
    std::printf(
        "%s"
        "Scores a chutelab ptv run against the truth of chutelab synth ptv (docs/ptv.md).\n"
        "  --tolerance     distance within which a reconstruction finds a tracer (0.0003)\n"
        "  --visible       fraction of its disc each camera must see for a tracer to count (0.5)\n"
        "  --triangulated  score the particles as triangulated, not smoothed along their tracks\n",
        kUsage);
    return 0;
  }
  if (argc < 3) {
    std::fputs(kUsage, stderr);
    return 1;
  }
  try {
    chutelab::ptv::ScoreOptions o;
    bool triangulated = false;
    for (int k = 3; k < argc; k += 2) {
      const std::string flag = argv[k];
      if (flag == "--triangulated") {
        triangulated = true;
        --k;  // a flag without a value
        continue;
      }
      if (k + 1 >= argc) throw chutelab::UserError("needs a value", flag);
      const double v = std::stod(argv[k + 1]);
      if (flag == "--tolerance" && v > 0.0) {
        o.tolerance_m = v;
      } else if (flag == "--visible" && v >= 0.0 && v <= 1.0) {
        o.min_visible_fraction = v;
      } else {
        throw chutelab::UserError("unknown flag or value out of range: " + std::string(argv[k + 1]),
                                  flag);
      }
    }
    chutelab::ptv::TrackSet tracks = chutelab::ptv::read_tracks(argv[2]);
    if (triangulated) tracks.particle_position = tracks.particle_triangulated;
    const chutelab::ptv::PtvScore s = chutelab::ptv::score_tracks(argv[1], tracks, o);
    std::fputs(chutelab::ptv::score_text(s).c_str(), stdout);
    return 0;
  } catch (const chutelab::UserError& e) {
    std::fprintf(stderr, "ptv_score: error: %s (%s)\n", e.problem().c_str(), e.input().c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ptv_score: error: %s\n", e.what());
  }
  return 1;
}
