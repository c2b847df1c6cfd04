#include "chutelab/core/calibration_manifest.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <set>
#include <sstream>

#include "chutelab/core/case_file.hpp"
#include "chutelab/core/error.hpp"

namespace chutelab {

bool PlateLayout::is_marker(int row, int column) const {
  return std::find(markers.begin(), markers.end(), std::array<int, 2>{row, column}) !=
         markers.end();
}

Eigen::Vector3d PlateLayout::dot_position(int row, int column, double height_m) const {
  // Row 0 nearest the left wall (+x), column 0 upstream (DESIGN.md chute frame).
  return {-(row - origin[0]) * pitch_m, height_m, origin_z_m + (column - origin[1]) * pitch_m};
}

bool is_camera_name(std::string_view name) {
  if (name.empty() || name == "." || name == ".." || name.size() > 64) return false;
  return std::all_of(name.begin(), name.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.';
  });
}

namespace {

std::array<int, 2> dot_index(const std::vector<std::int64_t>& v) {
  return {static_cast<int>(v[0]), static_cast<int>(v[1])};
}

PlateLayout read_plate(const CaseSection& p) {
  PlateLayout plate;
  plate.rows = static_cast<int>(p.integer("rows", Range::closed(2, 10000)));
  plate.columns = static_cast<int>(p.integer("columns", Range::closed(2, 10000)));
  plate.pitch_m = p.number("pitch", Range::positive());
  plate.dot_diameter_m = p.number("dot_diameter", Range::open(0.0, plate.pitch_m));
  plate.marker_diameter_m = p.number("marker_diameter", Range::open(0.0, plate.pitch_m));
  if (plate.marker_diameter_m <= plate.dot_diameter_m) {
    throw UserError("key '" + p.key_path("marker_diameter") +
                        "' must be larger than 'plate.dot_diameter': markers are found by size",
                    p.location("marker_diameter"));
  }
  const Range row_range = Range::closed(0, plate.rows - 1);
  const Range column_range = Range::closed(0, plate.columns - 1);
  const auto check_dot = [&](const char* key, const std::array<int, 2>& rc) {
    if (!row_range.contains(rc[0]) || !column_range.contains(rc[1])) {
      throw UserError("key '" + p.key_path(key) + "' names dot [" + std::to_string(rc[0]) + ", " +
                          std::to_string(rc[1]) + "], outside the plate's " +
                          std::to_string(plate.rows) + " rows and " +
                          std::to_string(plate.columns) + " columns",
                      p.location(key));
    }
  };
  for (const auto& m : p.integer_tuples("markers", 2)) {
    const auto rc = dot_index(m);
    check_dot("markers", rc);
    if (plate.is_marker(rc[0], rc[1])) {
      throw UserError("key '" + p.key_path("markers") + "' lists dot [" + std::to_string(rc[0]) +
                          ", " + std::to_string(rc[1]) + "] twice",
                      p.location("markers"));
    }
    plate.markers.push_back(rc);
  }
  const auto origin = p.integers("origin");
  if (origin.size() != 2) {
    throw UserError("key '" + p.key_path("origin") + "' must be [row, column]",
                    p.location("origin"));
  }
  plate.origin = dot_index(origin);
  check_dot("origin", plate.origin);
  plate.origin_z_m = p.number("origin_z");
  plate.polarity = parse_enum<DotPolarity>(p.string("dots", "dark"), p.location("dots"));
  return plate;
}

std::string view_name(const ManifestView& v) {
  return "view of camera '" + v.camera + "' at height " + format_number(v.height_m) + " m";
}

}  // namespace

Manifest read_manifest(const std::filesystem::path& path) {
  const CaseFile file = CaseFile::load(path);
  const CaseSection root = file.root();
  Manifest m;
  m.path = path;
  m.text = file.text();
  m.plate = read_plate(root.section("plate"));
  const auto views = root.sections("view");
  if (views.empty())
    throw UserError("no [[view]] sections: give one per camera and plate height", path.string());
  const std::filesystem::path folder = path.parent_path();
  std::set<std::pair<std::string, double>> seen;
  for (const CaseSection& s : views) {
    ManifestView v;
    v.camera = s.string("camera");
    if (!is_camera_name(v.camera)) {
      throw UserError("key '" + s.key_path("camera") + "' = '" + v.camera.substr(0, 40) +
                          "' is not a camera name (" + std::string(kCameraNameRule) + ")",
                      s.location("camera"));
    }
    v.height_m = s.number("height", Range::closed(-1.0, 1.0));
    v.image = folder / s.string("image");
    if (!seen.insert({v.camera, v.height_m}).second) {
      throw UserError(
          "two views of camera '" + v.camera + "' at height " + format_number(v.height_m) + " m",
          s.location("height"));
    }
    std::error_code ec;
    if (!std::filesystem::is_regular_file(v.image, ec)) {
      throw UserError(view_name(v) + ": image '" + v.image.string() + "' not found",
                      s.location("image"));
    }
    m.views.push_back(std::move(v));
  }
  double lowest = m.views.front().height_m;
  for (const auto& v : m.views) lowest = std::min(lowest, v.height_m);
  const CaseSection plate = root.section("plate");
  m.reference_height_m = plate.number("reference_height", lowest);
  if (std::none_of(m.views.begin(), m.views.end(),
                   [&](const ManifestView& v) { return v.height_m == m.reference_height_m; })) {
    throw UserError("key 'plate.reference_height' = " + format_number(m.reference_height_m) +
                        " is not the height of any view",
                    plate.location("reference_height"));
  }
  file.reject_unknown_keys();
  return m;
}

std::string manifest_text(const PlateLayout& plate, const std::vector<ManifestView>& views,
                          double reference_height_m) {
  std::ostringstream out;
  out << "# Calibration manifest (docs/calibration.md): chutelab calib THIS_FILE --out CALIB.h5\n"
      << "[plate]\n"
      << "rows = " << plate.rows << "\n"
      << "columns = " << plate.columns << "\n"
      << "pitch = " << format_number(plate.pitch_m) << "\n"
      << "dot_diameter = " << format_number(plate.dot_diameter_m) << "\n"
      << "marker_diameter = " << format_number(plate.marker_diameter_m) << "\n"
      << "markers = [";
  for (std::size_t k = 0; k < plate.markers.size(); ++k)
    out << (k ? ", " : "") << "[" << plate.markers[k][0] << ", " << plate.markers[k][1] << "]";
  out << "]\n"
      << "origin = [" << plate.origin[0] << ", " << plate.origin[1] << "]\n"
      << "origin_z = " << format_number(plate.origin_z_m) << "\n"
      << "dots = \"" << enum_to_string(plate.polarity) << "\"\n"
      << "reference_height = " << format_number(reference_height_m) << "\n";
  for (const auto& v : views) {
    out << "\n[[view]]\ncamera = \"" << v.camera << "\"\nheight = " << format_number(v.height_m)
        << "\nimage = \"" << v.image.generic_string() << "\"\n";
  }
  return out.str();
}

}  // namespace chutelab
