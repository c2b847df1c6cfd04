// chutelab ptv: three-camera particle tracking, and `ptv fields` for the bed height and surface
// velocity from the tracks (issue #12; docs/ptv.md).
#include <cstdio>
#include <iostream>
#include <memory>
#include <numbers>
#include <optional>

#include "chutelab/core/field_error.hpp"
#include "chutelab/core/run_context.hpp"
#include "chutelab/ptv/run.hpp"
#include "commands.hpp"
#include "extents.hpp"

namespace chutelab::app {
namespace {

// Which flag sets which option field (the library names only fields).
constexpr FieldInput kPtvFlags[] = {
    {"calibration", "--calib"},
    {"cameras", "--cam"},
    {"out_h5", "--out"},
    {"out_csv", "--csv"},
    {"particles_csv", "--particles-csv"},
    {"fps", "--fps"},
    {"apparent_height_offset_m", "--height-offset"},
    {"position_smoothing_points", "--position-smoothing"},
    {"detection.tracers", "--tracers"},
    {"detection.background_frames", "--background-frames"},
    {"detection.highpass_block_px", "--highpass"},
    {"detection.threshold_sigma", "--threshold"},
    {"correspondence.volume", "--volume"},
    {"correspondence.epipolar_band_px", "--band"},
    {"correspondence.max_residual_px", "--max-residual"},
    {"correspondence.ambiguity_ratio", "--ambiguity"},
    {"correspondence.min_seen_fraction", "--min-seen"},
    {"tracking.max_speed_m_s", "--max-speed"},
    {"tracking.max_acceleration_m_s2", "--max-acceleration"},
    {"tracking.min_search_m", "--search"},
    {"tracking.min_length", "--min-length"},
    {"tracking.max_gap", "--max-gap"},
};
constexpr FieldInput kFieldsFlags[] = {
    {"tracks", "TRACKS"},
    {"out_h5", "--out"},
    {"fields.chute_length_m", "--chute-length"},
    {"fields.chute_width_m", "--chute-width"},
    {"fields.columns", "--columns"},
    {"fields.cells", "--cells"},
    {"fields.max_height_m", "--max-height"},
    {"fields.filter_width_m", "--filter-width"},
    {"fields.bead_diameter_m", "--diameter"},
    {"fields.smoothing_points", "--smoothing"},
    {"fields.min_tracks", "--min-tracks"},
};

struct PtvFlags {
  ptv::PtvRunOptions o;
  std::vector<std::string> cams;
  std::string tracers = "auto", background = "median", centre = "centroid";
  std::vector<double> volume{0.0, 0.02};
  bool no_recover = false;
  ptv::FieldsRunOptions fields;
  std::string columns = "250x9", cells = "250x16x200";
  std::optional<double> inclination_deg, rotation_rpm;
};

}  // namespace

Action add_ptv_command(CLI::App& sub) {
  auto f = std::make_shared<PtvFlags>();
  ptv::PtvOptions& p = f->o.ptv;
  sub.add_option("--calib", f->o.calibration,
                 "Calibration of the cameras (CALIB.h5 of calib); required");
  sub.add_option("--cam", f->cams,
                 "NAME=IMAGES: a calibrated camera and its frames (glob, directory or "
                 "multi-page TIFF); once per camera, two at least");
  CLI::Option* fps = sub.add_option(
      "--fps", p.fps, "Frame rate of the sequences (frames/s; the rig: 2000); required");
  sub.add_option("--out", f->o.out_h5, "Tracks file (HDF5, docs/formats.md); required");
  sub.add_option("--height-offset", p.apparent_height_offset_m,
                 "How far above its centre a lit tracer's image centre lies (m), subtracted "
                 "from every height (docs/ptv.md)")
      ->capture_default_str();
  sub.add_option("--position-smoothing", p.position_smoothing_points,
                 "Positions of the local quadratic along a track that gives each tracked "
                 "particle its position (odd, 5-101; 1: the triangulated positions)")
      ->capture_default_str();
  sub.add_option("--csv", f->o.out_csv, "Also the tracks as CSV track,frame,x,y,z (m)");
  sub.add_option("--particles-csv", f->o.particles_csv,
                 "Also the detected particle images as CSV camera,frame,x,y (px)");
  sub.add_option("--tracers", f->tracers,
                 "Tracer images: auto (blue for colour images, else bright), bright, dark, blue")
      ->capture_default_str();
  sub.add_option("--centre", f->centre,
                 "Centre of an isolated image: centroid, gaussian (3-point fit), fit (2D Gaussian) "
                 "or silhouette (clipped centroid)")
      ->capture_default_str();
  sub.add_option("--background", f->background, "Static background removed: median, min or off")
      ->capture_default_str();
  sub.add_option("--background-frames", p.detection.background_frames,
                 "Frames sampled for the background")
      ->capture_default_str();
  sub.add_option("--highpass", p.detection.highpass_block_px,
                 "High-pass: the local mean over blocks of this size (px) is subtracted; 0: none")
      ->capture_default_str();
  sub.add_option("--threshold", p.detection.threshold_sigma,
                 "Detection threshold in robust noise σ")
      ->capture_default_str();
  sub.add_option("--volume", f->volume, "Lowest and highest tracer height LOW,HIGH (m)")
      ->delimiter(',')
      ->expected(2)
      ->capture_default_str();
  sub.add_option("--band", p.correspondence.epipolar_band_px,
                 "Epipolar band: candidates within this distance of the curve (px)")
      ->capture_default_str();
  sub.add_option("--max-residual", p.correspondence.max_residual_px,
                 "Largest RMS reprojection residual of a particle (px)")
      ->capture_default_str();
  sub.add_option("--ambiguity", p.correspondence.ambiguity_ratio,
                 "Sets sharing an image whose residuals differ by less than this factor are "
                 "refused as ambiguous")
      ->capture_default_str();
  sub.add_option("--min-seen", p.correspondence.min_seen_fraction,
                 "Drop a particle whose image in some camera has less than this fraction of a "
                 "whole tracer image's flux (a partly hidden tracer: docs/ptv.md); 0: keep all")
      ->capture_default_str();
  sub.add_flag("--pairs", p.correspondence.pairs,
               "Also particles seen by only two cameras (default: every camera)");
  sub.add_option("--max-speed", p.tracking.max_speed_m_s,
                 "Fastest tracer (m/s): bounds the first link of a track")
      ->capture_default_str();
  sub.add_option("--max-acceleration", p.tracking.max_acceleration_m_s2,
                 "Largest acceleration (m/s²): bounds the search around a prediction")
      ->capture_default_str();
  sub.add_option("--search", p.tracking.min_search_m,
                 "Smallest search radius around a prediction (m)")
      ->capture_default_str();
  sub.add_option("--min-length", p.tracking.min_length,
                 "Shortest track kept, in positions (§4.3: 10)")
      ->capture_default_str();
  sub.add_option("--max-gap", p.tracking.max_gap, "Missing frames a track may bridge")
      ->capture_default_str();
  sub.add_flag("--no-recover", f->no_recover,
               "Do not look for particles at the tracks' predictions (merged images)");

  CLI::App* fields = sub.add_subcommand(
      "fields", "Bed height and 3-component surface velocity on columns of the chute");
  ptv::FieldsRunOptions& fo = f->fields;
  fields->add_option("tracks", fo.tracks, "Tracks file of chutelab ptv")->required();
  fields->add_option("--out", fo.out_h5, "Fields file (HDF5, docs/formats.md)")->required();
  fields->add_option("--columns", f->columns, "Velocity columns, along the chute x across it (ZxX)")
      ->capture_default_str();
  fields->add_option("--cells", f->cells, "Bed-height cells, along x across x in height (ZxXxY)")
      ->capture_default_str();
  fields->add_option("--chute-length", fo.fields.chute_length_m, "Chute length (m): z from 0")
      ->capture_default_str();
  fields->add_option("--chute-width", fo.fields.chute_width_m, "Chute width (m), centred on x = 0")
      ->capture_default_str();
  fields->add_option("--inclination", f->inclination_deg,
                     "The chute's inclination (deg), recorded for chutelab validate");
  fields->add_option("--rotation", f->rotation_rpm,
                     "The chute's rotation (rpm), recorded for chutelab validate");
  fields->add_option("--max-height", fo.fields.max_height_m, "Top of the bed-height cells (m)")
      ->capture_default_str();
  fields
      ->add_option("--filter-width", fo.fields.filter_width_m,
                   "FWHM of the Gaussian filter of the bed height along the chute (m); 0: none")
      ->capture_default_str();
  fields->add_option("--diameter", fo.fields.bead_diameter_m, "Bead diameter (m)")
      ->capture_default_str();
  fields
      ->add_option("--smoothing", fo.fields.smoothing_points,
                   "Positions in the local polynomial that smooths each track (odd)")
      ->capture_default_str();
  fields->add_option("--min-tracks", fo.fields.min_tracks, "Columns with fewer tracks are masked")
      ->capture_default_str();

  return [f, fields, fps] {
    if (fields->parsed()) {
      ptv::FieldsRunOptions o = f->fields;
      o.fields.columns =
          parse_extents<2>(f->columns, "--columns", "columns along x across (ZxX)", "250x9");
      o.fields.cells = parse_extents<3>(f->cells, "--cells",
                                        "cells along x across x in height (ZxXxY)", "250x16x200");
      if (f->inclination_deg)
        o.fields.inclination_rad = *f->inclination_deg * std::numbers::pi / 180;
      if (f->rotation_rpm) o.fields.omega_rad_s = *f->rotation_rpm * std::numbers::pi / 30.0;
      ptv::SurfaceFields s;
      with_field_inputs(kFieldsFlags, [&] { s = ptv::run_ptv_fields(o); });
      if (!run_context().quiet) {
        std::size_t open = 0;
        for (std::uint8_t m : s.masked) open += m ? 0 : 1;
        std::fprintf(stderr,
                     "ptv fields: %zu of %zu bed-height columns with %d tracks or more (the "
                     "rest masked): %s\n",
                     open, s.masked.size(), o.fields.min_tracks, o.out_h5.c_str());
      }
      return;
    }
    ptv::PtvRunOptions o = f->o;
    if (fps->count() == 0)
      throw UserError("no frame rate given: the sequences' frames/s (the rig's: 2000)", "--fps");
    for (const std::string& c : f->cams) {
      const auto eq = c.find('=');
      if (eq == std::string::npos || eq == 0 || eq + 1 == c.size())
        throw UserError("'" + c + "' is not NAME=IMAGES, such as cam1='c1/*.png'", "--cam");
      o.cameras.push_back({c.substr(0, eq), c.substr(eq + 1)});
    }
    o.ptv.detection.tracers = parse_enum<ptv::TracerKind>(f->tracers, "--tracers");
    o.ptv.detection.centre = parse_enum<ptv::CentreKind>(f->centre, "--centre");
    o.ptv.detection.background = parse_enum<ptv::BackgroundKind>(f->background, "--background");
    o.ptv.correspondence.volume = {f->volume[0], f->volume[1]};
    o.ptv.tracking.recover_merged = !f->no_recover;
    ptv::PtvSummary s;
    with_field_inputs(kPtvFlags, [&] { s = ptv::run_ptv(o); });
    if (!run_context().quiet) {
      const auto& st = s.stats;
      std::fprintf(stderr,
                   "ptv: %lld frames, %zu particle images, %zu particles (%zu recovered; %zu "
                   "partly seen dropped), %zu tracks of >= %d positions in %.1f s: %s\n",
                   static_cast<long long>(s.tracks.frames), st.images, st.particles, st.recovered,
                   st.partly_seen, s.tracks.tracks.size(), o.ptv.tracking.min_length, s.seconds,
                   o.out_h5.c_str());
    }
  };
}

}  // namespace chutelab::app
