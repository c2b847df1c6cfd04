#pragma once
// Rendering what a camera of the rig sees of glass beads (issue #5): spheres drawn with correct
// occlusion by casting supersampled rays into a z-buffer, shaded like glass beads (diffuse plus
// a specular highlight), with motion blur over the exposure, sensor noise (shot and read) and
// 8- or 16-bit output. Deterministic for a given seed.

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "chutelab/core/camera.hpp"
#include "chutelab/core/case_file.hpp"
#include "chutelab/core/image.hpp"

namespace chutelab::synth {

// Beads in the chute frame at the middle of the exposure.
struct SphereScene {
  std::vector<Eigen::Vector3d> centre;    // m
  std::vector<double> radius;             // m
  std::vector<Eigen::Vector3d> velocity;  // m/s; empty: at rest (no motion blur)
  std::vector<std::uint8_t> tracer;       // 1: coloured tracer bead; empty: none
  std::size_t size() const { return centre.size(); }
};

struct RenderOptions {
  int supersampling = 4;    // sub-pixel rays per pixel side (anti-aliasing), 1–8
  double exposure_s = 0.0;  // motion blur over [−exposure/2, exposure/2] around the scene time
  int blur_samples = 4;     // time samples when exposure_s > 0
  bool headlight = false;   // light at the camera (symmetric highlights) instead of `light`
  Eigen::Vector3d light{0.0, 1.0, 0.0};  // direction towards the light, chute frame
  double ambient = 0.15, diffuse = 0.7, specular = 0.4, shininess = 30.0;
  Eigen::Vector3d bead_rgb{0.85, 0.85, 0.85};
  Eigen::Vector3d tracer_rgb{0.10, 0.25, 0.90};  // blue tracers (§4.2)
  Eigen::Vector3d base_rgb{0.02, 0.02, 0.02};    // black base for PIV (§2.2), white for PTV
  // Non-uniform illumination from side lights (§4.2): brightness × (1 + gradient·x), x spanwise.
  double side_gradient_per_m = 0.0;
  bool colour = false;             // RGB output, else gray (Rec. 601 luma)
  PixelType type = PixelType::u8;  // u8 or u16
  // Significant bits of a u16 image (10, 12, 14 or 16): a 12-bit camera stores 0–4095 in 16-bit
  // words, and so does the renderer.
  int bits_u16 = 16;
  double full_scale = 1.0;             // shaded intensity that maps to the largest value
  double photons_at_full_scale = 0.0;  // shot noise (Poisson, Gaussian approximation); 0: none
  double read_noise = 0.0;             // read noise, std as a fraction of full scale
  std::uint64_t seed = 1;
};

struct RenderResult {
  Image image;
  std::vector<std::uint8_t> visible;       // per sphere: owns at least one sub-pixel ray
  std::vector<std::uint32_t> rays;         // per sphere: sub-pixel rays it owns (mid-exposure)
  std::vector<float> disc_rays;            // per sphere: rays its whole disc would cover
  std::vector<Eigen::Vector2d> projected;  // per sphere: image of its centre (NaN behind)
};

// Lines of sight of every sub-pixel of a camera, computed once (undistortion is iterative).
class RayTable {
 public:
  RayTable(const PinholeCamera& camera, int supersampling);
  const PinholeCamera& camera() const { return camera_; }
  int supersampling() const { return ss_; }
  // Unit direction of sub-pixel (sx, sy) of pixel (x, y), world frame.
  Eigen::Vector3f direction(int x, int y, int sx, int sy) const {
    const std::size_t k = sub_row(y, sy) + static_cast<std::size_t>(x) * ss_ + sx;
    return {dx_[k], dy_[k], dz_[k]};
  }
  // Sub-pixel rays are stored by sub-row, x then sx fastest, one array per component, so a
  // run of a sub-row is contiguous for vector loops: sub-pixel (x, sx) of the row is at
  // sub_row(y, sy) + x·ss + sx.
  std::size_t sub_row(int y, int sy) const {
    return (static_cast<std::size_t>(y) * ss_ + sy) * width_ * ss_;
  }
  const float* dx() const { return dx_.data(); }
  const float* dy() const { return dy_.data(); }
  const float* dz() const { return dz_.data(); }

 private:
  PinholeCamera camera_;
  int ss_;
  int width_;
  std::vector<float> dx_, dy_, dz_;
};

RenderResult render_spheres(const RayTable& rays, const SphereScene& scene,
                            const RenderOptions& options);

// The keys of a [render] section (docs/synthetic.md) over the defaults already in `options`.
void read_render_options(const CaseSection& section, RenderOptions& options);

// The sensor: linear RGB radiance per pixel (w·h·3, row-major) to an image, with the side-light
// gradient, gray or colour, shot and read noise and quantisation of `options`.
Image expose(const RayTable& rays, const std::vector<float>& rgb, const RenderOptions& options);

// Intensity-weighted centroid of a gray image above a threshold, px (for tests and PTV checks).
Eigen::Vector2d intensity_centroid(const Image& gray, double threshold);

}  // namespace chutelab::synth
