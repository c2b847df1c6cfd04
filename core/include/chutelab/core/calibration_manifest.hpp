#pragma once
// The calibration plate's layout and the calibration manifest (docs/calibration.md): one view
// per camera and plate height, with image paths relative to the manifest. In core because the
// renderer draws this plate and writes a manifest (synth calib) and calib reads both.

#include <Eigen/Core>
#include <array>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "chutelab/core/enum_names.hpp"

namespace chutelab {

enum class DotPolarity { dark, bright };

// The plate of §4.2 as the manifest describes it; nothing assumes one marker layout.
struct PlateLayout {
  int rows = 5;      // across the chute; row 0 nearest the left wall (+x)
  int columns = 62;  // along the chute; column 0 upstream
  double pitch_m = 0.016;
  double dot_diameter_m = 0.004;
  double marker_diameter_m = 0.007;
  std::vector<std::array<int, 2>> markers;  // (row, column) of every large dot
  std::array<int, 2> origin{2, 30};         // this dot lies at x = 0, z = origin_z_m
  double origin_z_m = 0.48;
  DotPolarity polarity = DotPolarity::dark;

  bool is_marker(int row, int column) const;
  // The nominal chute-frame centre of dot (row, column) with the plate's surface at height y.
  Eigen::Vector3d dot_position(int row, int column, double height_m) const;
};

// A camera's name is also a folder and an HDF5 group name.
inline constexpr std::string_view kCameraNameRule = "letters, digits, '_', '-' and '.'";
bool is_camera_name(std::string_view name);

struct ManifestView {
  std::string camera;
  double height_m = 0.0;        // nominal plate surface above the base
  std::filesystem::path image;  // resolved against the manifest's folder
};

struct Manifest {
  std::filesystem::path path;
  PlateLayout plate;
  std::vector<ManifestView> views;
  // The placement taken as exact: the others' poses are refined relative to it. Default: the
  // lowest, which on the rig is the 9 mm plate lying on the base (§4.2, §4.3).
  double reference_height_m = 0.0;
  std::string text;  // for the output's provenance
};

// Reads and checks the manifest: keys and ranges, markers inside the plate, the origin a dot,
// every image present, no two views of one camera at one height. UserErrors name the manifest,
// the key, and for a view its camera and height.
Manifest read_manifest(const std::filesystem::path& path);

// The text of a manifest for a plate and views (image paths as given), as synth calib writes it.
std::string manifest_text(const PlateLayout& plate, const std::vector<ManifestView>& views,
                          double reference_height_m);

}  // namespace chutelab

template <>
struct chutelab::EnumNames<chutelab::DotPolarity> {
  using E = chutelab::DotPolarity;
  static constexpr std::array<std::pair<E, std::string_view>, 2> table{
      {{E::dark, "dark"}, {E::bright, "bright"}}};
};
