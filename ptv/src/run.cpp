#include "chutelab/ptv/run.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <set>

#include "chutelab/calib/calibration_file.hpp"
#include "chutelab/core/atomic_file.hpp"
#include "chutelab/core/case_file.hpp"
#include "chutelab/core/hdf5.hpp"
#include "chutelab/core/image_io.hpp"
#include "chutelab/core/outputs.hpp"
#include "chutelab/ptv/preprocess.hpp"

namespace chutelab::ptv {

std::optional<FieldError> PtvRunOptions::validate() const {
  if (calibration.empty())
    return FieldError{"calibration", "no calibration given: the CALIB.h5 of chutelab calib"};
  if (out_h5.empty()) return FieldError{"out_h5", "no tracks file given to write"};
  if (cameras.size() < 2)
    return FieldError{"cameras", "PTV needs at least two cameras, NAME=IMAGES each; " +
                                     std::to_string(cameras.size()) + " given"};
  std::set<std::string> names;
  for (const CameraImages& c : cameras) {
    if (c.name.empty() || c.images.empty())
      return FieldError{"cameras", "'" + c.name + "=" + c.images + "' is not NAME=IMAGES"};
    if (!names.insert(c.name).second)
      return FieldError{"cameras", "camera '" + c.name + "' is given twice"};
  }
  return ptv.validate();
}

namespace {

struct OpenCameras {
  std::vector<calib::NamedCameraModel> models;  // in the order of the options
  std::vector<ImageSequence> sequences;
  std::size_t frames = 0;
};

OpenCameras open_cameras(const PtvRunOptions& o) {
  std::vector<calib::NamedCameraModel> all = calib::read_calibration_models(o.calibration);
  OpenCameras out;
  for (const CameraImages& c : o.cameras) {
    const auto it = std::find_if(
        all.begin(), all.end(), [&](const calib::NamedCameraModel& m) { return m.name == c.name; });
    if (it == all.end()) {
      std::string have;
      for (const auto& m : all) have += (have.empty() ? "" : ", ") + m.name;
      throw FieldUserError({"cameras", "camera '" + c.name + "' is not in the calibration " +
                                           o.calibration + " (it has: " + have + ")"});
    }
    out.models.push_back(*it);
    ImageSequence seq = ImageSequence::open(c.images);
    const CameraModel& m = it->model;
    if (m.width_px() > 0 && m.height_px() > 0 &&
        (seq.width() != m.width_px() || seq.height() != m.height_px()))
      throw FieldUserError(
          {"cameras", "camera '" + c.name + "': the images are " + std::to_string(seq.width()) +
                          " x " + std::to_string(seq.height()) + " px but it was calibrated at " +
                          std::to_string(m.width_px()) + " x " + std::to_string(m.height_px()) +
                          " px"});
    out.sequences.push_back(std::move(seq));
  }
  out.frames = out.sequences.front().size();
  for (std::size_t k = 1; k < out.sequences.size(); ++k) {
    if (out.sequences[k].size() != out.frames)
      throw FieldUserError({"cameras", "camera '" + o.cameras[k].name + "' has " +
                                           std::to_string(out.sequences[k].size()) +
                                           " frames but '" + o.cameras[0].name + "' has " +
                                           std::to_string(out.frames) +
                                           ": the sequences must be synchronised"});
  }
  return out;
}

std::string parameters_text(const PtvRunOptions& o, TracerKind tracers) {
  std::string s = "calibration = " + o.calibration + "\n";
  for (const CameraImages& c : o.cameras) s += "camera " + c.name + " = " + c.images + "\n";
  const PtvOptions& p = o.ptv;
  char line[1024];
  std::snprintf(line, sizeof line,
                "fps = %g\ntracers = %s\nbackground = %s\nhighpass_block_px = %d\n"
                "threshold_sigma = %g\nepipolar_band_px = %g\nmax_residual_px = %g\n"
                "volume_m = [%g, %g]\npairs = %d\nmax_speed_m_s = %g\nmin_length = %d\n"
                "max_gap = %d\nrecover_merged = %d\napparent_height_offset_m = %g\ncentre = %s\n"
                "ambiguity_ratio = %g\nmin_search_m = %g\nmax_acceleration_m_s2 = %g\n"
                "background_frames = %d\nposition_smoothing_points = %d\nmin_seen_fraction = %g\n",
                p.fps, std::string(enum_to_string(tracers)).c_str(),
                std::string(enum_to_string(p.detection.background)).c_str(),
                p.detection.highpass_block_px, p.detection.threshold_sigma,
                p.correspondence.epipolar_band_px, p.correspondence.max_residual_px,
                p.correspondence.volume.low_m, p.correspondence.volume.high_m,
                p.correspondence.pairs ? 1 : 0, p.tracking.max_speed_m_s, p.tracking.min_length,
                p.tracking.max_gap, p.tracking.recover_merged ? 1 : 0, p.apparent_height_offset_m,
                std::string(enum_to_string(p.detection.centre)).c_str(),
                p.correspondence.ambiguity_ratio, p.tracking.min_search_m,
                p.tracking.max_acceleration_m_s2, p.detection.background_frames,
                p.position_smoothing_points, p.correspondence.min_seen_fraction);
  return s + line;
}

}  // namespace

PtvSummary run_ptv(const PtvRunOptions& o) {
  if (auto error = o.validate()) throw FieldUserError(*error);
  const auto start = std::chrono::steady_clock::now();
  std::vector<NamedPath> inputs{{o.calibration, "calibration"}};
  const std::vector<NamedPath> outputs{
      {o.out_h5, "out_h5"}, {o.out_csv, "out_csv"}, {o.particles_csv, "particles_csv"}};
  if (auto error = check_output_files(inputs, outputs)) throw FieldUserError(*error);
  OpenCameras cams = open_cameras(o);
  for (std::size_t c = 0; c < cams.sequences.size(); ++c)
    inputs.push_back({cams.sequences[c].frame_name(0), "cameras"});
  if (auto error = check_output_files(inputs, outputs)) throw FieldUserError(*error);
  if (cams.frames < 2)
    throw FieldUserError({"cameras", "the sequences hold " + std::to_string(cams.frames) +
                                         " frame(s): tracking needs at least two"});

  // The background holds its sampled frames in memory, as float signals.
  const double sampled = static_cast<double>(std::min<std::size_t>(
      cams.frames, static_cast<std::size_t>(o.ptv.detection.background_frames)));
  const double bytes = sampled * 4.0 * static_cast<double>(cams.sequences.size()) *
                       cams.sequences.front().width() * cams.sequences.front().height();
  if (bytes > kMaxBackgroundBytes)
    throw FieldUserError(field_error(
        "detection.background_frames", o.ptv.detection.background_frames,
        "frames per camera would hold " + format_number(bytes / 1e9) +
            " GB for the background: at most " + format_number(kMaxBackgroundBytes / 1e9) + " GB"));
  PtvOptions p = o.ptv;
  const Image probe = cams.sequences.front().read(0);
  p.detection.tracers = resolve_tracers(p.detection.tracers, probe.channels());
  std::vector<Camera> cameras;
  for (const auto& m : cams.models) cameras.push_back({m.name, &m.model});

  std::unique_ptr<AtomicTextFile> particles_csv;
  DetectionSink sink;
  std::vector<std::size_t> found_per_camera(cameras.size(), 0);
  if (!o.particles_csv.empty()) {
    particles_csv = std::make_unique<AtomicTextFile>(o.particles_csv);
    particles_csv->stream() << "camera,frame,x,y\n";
  }
  sink = [&](std::size_t frame, std::span<const Particles2D> images) {
    for (std::size_t c = 0; c < images.size(); ++c) {
      found_per_camera[c] += images[c].size();
      if (!particles_csv) continue;
      char line[128];
      for (std::size_t i = 0; i < images[c].size(); ++i) {
        std::snprintf(line, sizeof line, "%s,%zu,%.4f,%.4f\n", cameras[c].name.c_str(), frame,
                      images[c].x[i], images[c].y[i]);
        particles_csv->stream() << line;
      }
    }
  };
  const FrameReader read = [&](std::size_t camera, std::size_t frame) {
    Image image = cams.sequences[camera].read(frame);
    if (image.channels() != probe.channels())
      throw UserError("has " + std::to_string(image.channels()) +
                          " channel(s) but the first "
                          "frame of the first camera has " +
                          std::to_string(probe.channels()),
                      cams.sequences[camera].frame_name(frame));
    return image;
  };
  PtvSummary summary;
  summary.tracks = track_sequence(cameras, cams.frames, read, p, sink, &summary.stats);
  for (std::size_t c = 0; c < cameras.size(); ++c) {
    if (found_per_camera[c] == 0)
      throw FieldUserError(
          {"cameras", "camera '" + cameras[c].name + "': no particles found in any of its " +
                          std::to_string(cams.frames) + " frames (are the tracers " +
                          std::string(enum_to_string(p.detection.tracers)) + "? see --tracers)"});
  }

  OutputSet set;
  H5Writer h5(o.out_h5);
  h5.write_provenance(parameters_text(o, p.detection.tracers));
  write_tracks(h5, summary.tracks);
  set.add([&] { h5.finish(); }, [&] { h5.publish(); });
  std::unique_ptr<AtomicTextFile> csv;
  if (!o.out_csv.empty()) {
    csv = std::make_unique<AtomicTextFile>(o.out_csv);
    csv->stream() << "track,frame,x,y,z\n";
    char line[160];
    for (std::size_t t = 0; t < summary.tracks.tracks.size(); ++t) {
      const Track& tr = summary.tracks.tracks[t];
      for (std::size_t i = 0; i < tr.size(); ++i) {
        std::snprintf(line, sizeof line, "%zu,%lld,%.7g,%.7g,%.7g\n", t,
                      static_cast<long long>(tr.first_frame + static_cast<std::int64_t>(i)),
                      tr.position[i].x(), tr.position[i].y(), tr.position[i].z());
        csv->stream() << line;
      }
    }
    set.add([&] { csv->finish(); }, [&] { csv->publish(); });
  }
  if (particles_csv) set.add([&] { particles_csv->finish(); }, [&] { particles_csv->publish(); });
  set.commit();
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

std::optional<FieldError> FieldsRunOptions::validate() const {
  if (tracks.empty()) return FieldError{"tracks", "no tracks given: a TRACKS.h5 of chutelab ptv"};
  if (out_h5.empty()) return FieldError{"out_h5", "no fields file given to write"};
  if (auto e = fields.validate()) return FieldError{"fields." + e->field, e->problem};
  return std::nullopt;
}

SurfaceFields run_ptv_fields(const FieldsRunOptions& o) {
  if (auto error = o.validate()) throw FieldUserError(*error);
  if (auto error = check_output_files({{o.tracks, "tracks"}}, {{o.out_h5, "out_h5"}}))
    throw FieldUserError(*error);
  const TrackSet tracks = read_tracks(o.tracks);
  if (tracks.tracks.empty()) throw UserError("holds no tracks: nothing to average", o.tracks);
  SurfaceFields f = surface_fields(tracks, o.fields);
  H5Writer h5(o.out_h5);
  char line[1024];
  std::snprintf(line, sizeof line,
                "tracks = %s\nchute_length_m = %g\nchute_width_m = %g\ncolumns = %dx%d\n"
                "cells = %dx%dx%d\nfilter_fwhm_m = %g\nsmoothing = %d points, order %d\n"
                "bead_diameter_m = %g\nmin_tracks = %d\nmax_height_m = %g\n",
                o.tracks.c_str(), o.fields.chute_length_m, o.fields.chute_width_m,
                o.fields.columns[0], o.fields.columns[1], o.fields.cells[0], o.fields.cells[1],
                o.fields.cells[2], o.fields.filter_width_m, o.fields.smoothing_points,
                o.fields.smoothing_order, o.fields.bead_diameter_m, o.fields.min_tracks,
                o.fields.max_height_m);
  h5.write_provenance(line);
  write_fields(h5, f, o.fields);
  h5.commit();
  return f;
}

}  // namespace chutelab::ptv
