#include "chutelab/data_synthetic/cameras.hpp"

#include <Eigen/Geometry>
#include <set>

#include "chutelab/core/error.hpp"

namespace chutelab::synth {

CameraIntrinsics read_intrinsics(const CaseSection& s, const CameraIntrinsics& d) {
  CameraIntrinsics in = d;
  in.focal_length_m = s.number("focal_length", d.focal_length_m, Range::positive());
  in.pixel_pitch_m = s.number("pixel_pitch", d.pixel_pitch_m, Range::positive());
  in.width_px = static_cast<int>(s.integer("width_px", d.width_px, Range::closed(16, 16384)));
  in.height_px = static_cast<int>(s.integer("height_px", d.height_px, Range::closed(16, 16384)));
  in.cx_px = s.number("cx", 0.5 * (in.width_px - 1));
  in.cy_px = s.number("cy", 0.5 * (in.height_px - 1));
  in.k1 = s.number("k1", d.k1);
  in.k2 = s.number("k2", d.k2);
  in.k3 = s.number("k3", d.k3);
  in.p1 = s.number("p1", d.p1);
  in.p2 = s.number("p2", d.p2);
  return in;
}

namespace {

Eigen::Vector3d point_key(const CaseSection& s, const char* key,
                          const std::vector<double>& fallback) {
  if (fallback.empty() && !s.has(key))
    throw UserError("missing key '" + s.key_path(key) + "' (x, y, z in m)", s.location(key));
  const std::vector<double> v = s.numbers(key, fallback);
  if (v.size() != 3)
    throw UserError("key '" + s.key_path(key) + "' needs three numbers (x, y, z in m)",
                    s.location(key));
  return {v[0], v[1], v[2]};
}

bool usable_as_folder(const std::string& name) {
  if (name.empty() || name == "." || name == "..") return false;
  for (char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '-' || c == '.';
    if (!ok) return false;
  }
  return true;
}

}  // namespace

void require_keys(const CaseSection& section, std::initializer_list<const char*> keys) {
  for (const char* key : keys) {
    if (!section.has(key))
      throw UserError("missing key '" + section.key_path(key) + "'", section.location(key));
  }
}

std::vector<NamedCamera> read_cameras(const CaseSection& root) {
  const std::vector<CaseSection> sections = root.sections("camera");
  if (sections.empty())
    throw UserError("no [[camera]] sections: give at least one camera (docs/synthetic.md)",
                    root.location("camera"));
  std::vector<NamedCamera> out;
  std::set<std::string> names;
  for (const CaseSection& s : sections) {
    const std::string name = s.string("name");
    if (!usable_as_folder(name))
      throw UserError("key '" + s.key_path("name") + "' = '" + name +
                          "' must be letters, digits, '_', '-' or '.' (it names a folder)",
                      s.location("name"));
    if (!names.insert(name).second)
      throw UserError("key '" + s.key_path("name") + "' = '" + name + "' names two cameras",
                      s.location("name"));
    // Lens, pitch and size have no defaults here: a preset is the case file's, not the code's.
    require_keys(s, {"focal_length", "pixel_pitch", "width_px", "height_px"});
    const CameraIntrinsics in = read_intrinsics(s, CameraIntrinsics{});
    const Eigen::Vector3d eye = point_key(s, "position", {});
    const Eigen::Vector3d target = point_key(s, "look_at", {});
    const Eigen::Vector3d up = point_key(s, "up", {1.0, 0.0, 0.0});
    const Eigen::Vector3d view = target - eye;
    if (view.norm() < 1e-9 || up.norm() < 1e-9 ||
        view.normalized().cross(up.normalized()).norm() < 1e-6)
      throw UserError("keys '" + s.key_path("position") +
                          "', 'look_at' and 'up' give no viewing "
                          "direction (coincident points or up along the view)",
                      s.location("look_at"));
    out.push_back({name, PinholeCamera(in, look_at(eye, target, up))});
  }
  return out;
}

}  // namespace chutelab::synth
