#include "chutelab/data_synthetic/render.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "chutelab/core/error.hpp"

namespace chutelab::synth {

RayTable::RayTable(const PinholeCamera& camera, int supersampling)
    : camera_(camera), ss_(supersampling), width_(camera.intrinsics().width_px) {
  CHUTELAB_ASSERT(supersampling >= 1 && supersampling <= 8);
  const int w = camera.intrinsics().width_px, h = camera.intrinsics().height_px;
  const std::size_t count = static_cast<std::size_t>(w) * h * ss_ * ss_;
  dx_.resize(count);
  dy_.resize(count);
  dz_.resize(count);
#pragma omp parallel for schedule(static)
  for (int y = 0; y < h; ++y) {
    for (int sy = 0; sy < ss_; ++sy) {
      for (int x = 0; x < w; ++x) {
        for (int sx = 0; sx < ss_; ++sx) {
          // Sub-pixel centres spread evenly over the pixel's area [x − ½, x + ½].
          const Eigen::Vector2d p(x - 0.5 + (sx + 0.5) / ss_, y - 0.5 + (sy + 0.5) / ss_);
          const auto ray = camera.line_of_sight(p);
          const Eigen::Vector3d d = ray ? ray->direction : Eigen::Vector3d::Zero();
          const std::size_t k = sub_row(y, sy) + static_cast<std::size_t>(x) * ss_ + sx;
          dx_[k] = static_cast<float>(d.x());
          dy_[k] = static_cast<float>(d.y());
          dz_[k] = static_cast<float>(d.z());
        }
      }
    }
  }
}

namespace {

// Pixel bounds of a sphere's image: its centre's projection ± its apparent radius, with a
// margin for distortion and blur.
bool image_bounds(const PinholeCamera& cam, const Eigen::Vector3d& c, double r, int& x0, int& x1,
                  int& y0, int& y1) {
  const Eigen::Vector3d in_cam = cam.pose().to_camera(c);
  if (in_cam.z() <= r) return false;
  const auto p = cam.project(c);
  if (!p) return false;
  // The silhouette is the image of the tangent cone (half-angle α) around the ray at angle θ
  // from the axis: its radial half-extent on the normalised plane is tan(θ + α) − tan θ. The
  // lens stretches it by at most the radial derivative of the distortion there.
  const double dist = (c - cam.pose().centre()).norm();
  const double alpha = std::asin(std::min(1.0, r / dist));
  const double theta = std::acos(std::clamp(in_cam.z() / dist, -1.0, 1.0));
  if (theta + alpha >= 1.4) return false;  // beyond 80° off axis: outside any sane view
  const double spread = std::tan(theta + alpha) - std::tan(theta);
  const CameraIntrinsics& in = cam.intrinsics();
  const double rho = std::tan(theta + alpha), rho2 = rho * rho;
  const double stretch =
      std::abs(1.0 + rho2 * (3.0 * in.k1 + rho2 * (5.0 * in.k2 + 7.0 * rho2 * in.k3))) +
      6.0 * (std::abs(in.p1) + std::abs(in.p2)) * rho;
  const double apparent = in.focal_px() * spread * std::max(1.0, stretch) * 1.05 + 1.0;
  x0 = std::max(0, static_cast<int>(std::floor(p->x() - apparent)));
  x1 = std::min(cam.intrinsics().width_px - 1, static_cast<int>(std::ceil(p->x() + apparent)));
  y0 = std::max(0, static_cast<int>(std::floor(p->y() - apparent)));
  y1 = std::min(cam.intrinsics().height_px - 1, static_cast<int>(std::ceil(p->y() + apparent)));
  return x0 <= x1 && y0 <= y1;
}

}  // namespace

namespace {

Eigen::Vector3d rgb_key(const CaseSection& r, const char* key, const Eigen::Vector3d& fallback) {
  const std::vector<double> v =
      r.numbers(key, {fallback.x(), fallback.y(), fallback.z()}, Range::closed(0, 1));
  if (v.size() != 3)
    throw UserError("key '" + r.key_path(key) + "' needs three numbers (red, green, blue)",
                    r.location(key));
  return {v[0], v[1], v[2]};
}

}  // namespace

void read_render_options(const CaseSection& r, RenderOptions& o) {
  o.supersampling =
      static_cast<int>(r.integer("supersampling", o.supersampling, Range::closed(1, 8)));
  o.exposure_s = r.number("exposure", o.exposure_s, Range::non_negative());
  o.blur_samples =
      static_cast<int>(r.integer("blur_samples", o.blur_samples, Range::closed(1, 64)));
  o.read_noise = r.number("read_noise", o.read_noise, Range::non_negative());
  o.photons_at_full_scale = r.number("photons", o.photons_at_full_scale, Range::non_negative());
  o.side_gradient_per_m = r.number("side_gradient", o.side_gradient_per_m);
  o.colour = r.boolean("colour", o.colour);
  const auto bits =
      r.integer("bit_depth", o.type == PixelType::u16 ? o.bits_u16 : 8, Range::closed(8, 16));
  if (bits % 2 != 0) {
    throw UserError("key '" + r.key_path("bit_depth") + "' = " + std::to_string(bits) +
                        " is not one of 8, 10, 12, 14, 16",
                    r.location("bit_depth"));
  }
  o.type = bits > 8 ? PixelType::u16 : PixelType::u8;
  if (bits > 8) o.bits_u16 = static_cast<int>(bits);
  o.base_rgb = rgb_key(r, "base_rgb", o.base_rgb);
  o.bead_rgb = rgb_key(r, "bead_rgb", o.bead_rgb);
  o.tracer_rgb = rgb_key(r, "tracer_rgb", o.tracer_rgb);
}

Image expose(const RayTable& rays, const std::vector<float>& rgb, const RenderOptions& o) {
  const PinholeCamera& cam = rays.camera();
  const int w = cam.intrinsics().width_px, h = cam.intrinsics().height_px,
            ss = rays.supersampling();
  CHUTELAB_ASSERT(rgb.size() == static_cast<std::size_t>(w) * h * 3);
  const Eigen::Vector3d eye = cam.pose().centre();
  // One generator per frame, pixels in order: same bytes for the same seed.
  std::mt19937_64 rng(o.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const int channels = o.colour ? 3 : 1;
  Image image(w, h, channels, o.type);
  const double top = o.type == PixelType::u16 ? std::ldexp(1.0, o.bits_u16) - 1.0 : 255.0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const float* px = &rgb[(static_cast<std::size_t>(y) * w + x) * 3];
      double value[3] = {px[0], px[1], px[2]};
      if (o.side_gradient_per_m != 0.0) {
        // Brightness varies across the chute: x of the base point this pixel sees (ray at y = 0).
        const Eigen::Vector3d d = rays.direction(x, y, ss / 2, ss / 2).cast<double>();
        const double along = std::abs(d.y()) > 1e-12 ? -eye.y() / d.y() : 0.0;
        const double factor =
            std::max(0.0, 1.0 + o.side_gradient_per_m * (eye.x() + along * d.x()));
        for (double& v : value) v *= factor;
      }
      if (!o.colour) value[0] = 0.299 * value[0] + 0.587 * value[1] + 0.114 * value[2];
      for (int ch = 0; ch < channels; ++ch) {
        double v = value[ch] / o.full_scale;
        // Shot (Poisson, as a Gaussian of variance v/photons) and read noise are independent
        // Gaussians: one draw of their summed variance.
        const double shot =
            o.photons_at_full_scale > 0.0 ? std::max(0.0, v) / o.photons_at_full_scale : 0.0;
        const double variance = shot + o.read_noise * o.read_noise;
        if (variance > 0.0) v += std::sqrt(variance) * gauss(rng);
        const double q = std::clamp(std::round(v * top), 0.0, top);
        if (o.type == PixelType::u16) {
          image.at<std::uint16_t>(x, y, ch) = static_cast<std::uint16_t>(q);
        } else {
          image.at<std::uint8_t>(x, y, ch) = static_cast<std::uint8_t>(q);
        }
      }
    }
  }
  return image;
}

RenderResult render_spheres(const RayTable& rays, const SphereScene& scene,
                            const RenderOptions& o) {
  const PinholeCamera& cam = rays.camera();
  const int w = cam.intrinsics().width_px, h = cam.intrinsics().height_px,
            ss = rays.supersampling();
  const std::size_t n = scene.size();
  const Eigen::Vector3d eye = cam.pose().centre();
  const std::size_t sub = static_cast<std::size_t>(w) * h * ss * ss;
  // Per-thread buffers, kept between frames: a frame allocates nothing this large.
  thread_local std::vector<float> depth, rgb;
  thread_local std::vector<std::int32_t> owner;
  depth.resize(sub);
  owner.resize(sub);
  rgb.assign(static_cast<std::size_t>(w) * h * 3, 0.0f);
  RenderResult result;
  result.visible.assign(n, 0);
  result.rays.assign(n, 0);
  result.projected.assign(n, Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN()));
  result.disc_rays.assign(n, 0.0f);
  for (std::size_t i = 0; i < n; ++i) {
    const auto p = cam.project(scene.centre[i]);
    if (!p) continue;
    result.projected[i] = *p;
    // The disc's image: radius from two points one radius off the centre, across the view.
    const Eigen::Vector3d view = (scene.centre[i] - eye).normalized();
    const Eigen::Vector3d u = view.cross(Eigen::Vector3d::UnitX()).normalized(), v = view.cross(u);
    const auto pu = cam.project(scene.centre[i] + scene.radius[i] * u);
    const auto pv = cam.project(scene.centre[i] + scene.radius[i] * v);
    if (pu && pv)
      result.disc_rays[i] =
          static_cast<float>(std::numbers::pi * (*pu - *p).norm() * (*pv - *p).norm() * ss * ss);
  }
  const int times = o.exposure_s > 0.0 && !scene.velocity.empty() ? std::max(1, o.blur_samples) : 1;
  // Where bead i is at time tau from the middle of the exposure.
  const auto position_at = [&](std::size_t i, double tau) -> Eigen::Vector3d {
    if (times == 1) return scene.centre[i];
    return scene.centre[i] + tau * scene.velocity[i];
  };
  const Eigen::Vector3d light = o.light.normalized();
  // Below this n·h the highlight is under 1e-6 of full scale: skip the pow.
  const double highlight_cut = std::exp(std::log(1e-6) / std::max(1.0, o.shininess));
  // x^shininess; by squaring for whole exponents (pow was a sixth of a frame's time).
  const int whole = static_cast<int>(o.shininess);
  const bool by_squaring = whole == o.shininess && whole >= 1 && whole <= 1024;
  const auto highlight = [&](double x) {
    if (!by_squaring) return std::pow(x, o.shininess);
    double out = 1.0;
    for (int e = whole; e > 0; e >>= 1, x *= x) {
      if (e & 1) out *= x;
    }
    return out;
  };
  const float weight = 1.0f / static_cast<float>(ss * ss * times);
  const auto sub_index = [&](int x, int y, int sx, int sy) {
    return rays.sub_row(y, sy) + static_cast<std::size_t>(x) * ss + sx;
  };
  for (int s = 0; s < times; ++s) {
    const double tau = times == 1 ? 0.0 : o.exposure_s * ((s + 0.5) / times - 0.5);
    std::fill(depth.begin(), depth.end(), std::numeric_limits<float>::infinity());
    std::fill(owner.begin(), owner.end(), -1);
    // z-buffer: the nearest intersection along each sub-pixel ray wins (correct occlusion).
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d c = position_at(static_cast<std::size_t>(i), tau);
      const double r = scene.radius[i];
      int x0, x1, y0, y1;
      if (!image_bounds(cam, c, r, x0, x1, y0, y1)) continue;
      // Single precision with the stable form of the ray–sphere test: the squared distance q
      // of the centre from the ray, not b² − (|oc|² − r²), which cancels at 1.6 m.
      const Eigen::Vector3f oc = (c - eye).cast<float>();
      const float r2 = static_cast<float>(r * r);
      const auto id = static_cast<std::int32_t>(i);
      const float *DX = rays.dx(), *DY = rays.dy(), *DZ = rays.dz();
      float* dep = depth.data();
      std::int32_t* own = owner.data();
      for (int y = y0; y <= y1; ++y) {
        for (int sy = 0; sy < ss; ++sy) {
          const std::size_t row = rays.sub_row(y, sy);
          const std::size_t j0 = row + static_cast<std::size_t>(x0) * ss,
                            j1 = row + static_cast<std::size_t>(x1 + 1) * ss;
#pragma omp simd
          for (std::size_t j = j0; j < j1; ++j) {
            const float b = DX[j] * oc.x() + DY[j] * oc.y() + DZ[j] * oc.z();
            const float px = oc.x() - b * DX[j], py = oc.y() - b * DY[j], pz = oc.z() - b * DZ[j];
            const float q = px * px + py * py + pz * pz;
            const float t = b - std::sqrt(std::max(0.0f, r2 - q));
            const bool closer = q < r2 && t > 0.0f && t < dep[j];
            dep[j] = closer ? t : dep[j];
            own[j] = closer ? id : own[j];
          }
        }
      }
    }
    // Shade every sub-pixel: the bead it sees, or the base.
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        Eigen::Vector3f acc = Eigen::Vector3f::Zero();
        for (int sy = 0; sy < ss; ++sy) {
          for (int sx = 0; sx < ss; ++sx) {
            const std::size_t k = sub_index(x, y, sx, sy);
            const std::int32_t i = owner[k];
            if (i < 0) {
              acc += o.base_rgb.cast<float>();
              continue;
            }
            if (s == times / 2) {
              result.visible[static_cast<std::size_t>(i)] = 1;
              ++result.rays[static_cast<std::size_t>(i)];
            }
            const Eigen::Vector3d d = rays.direction(x, y, sx, sy).cast<double>();
            const Eigen::Vector3d c = position_at(static_cast<std::size_t>(i), tau);
            const Eigen::Vector3d normal = (eye + depth[k] * d - c).normalized();
            const Eigen::Vector3d l = o.headlight ? Eigen::Vector3d(-d) : light;
            const Eigen::Vector3d half = (l - d).normalized();  // Blinn: between light and viewer
            const double diff = std::max(0.0, normal.dot(l));
            const double nh = normal.dot(half);
            const double spec = nh > highlight_cut ? highlight(nh) : 0.0;
            const bool tracer = !scene.tracer.empty() && scene.tracer[i];
            const Eigen::Vector3d albedo = tracer ? o.tracer_rgb : o.bead_rgb;
            acc += (albedo * (o.ambient + o.diffuse * diff) +
                    Eigen::Vector3d::Constant(o.specular * spec))
                       .cast<float>();
          }
        }
        float* px = &rgb[(static_cast<std::size_t>(y) * w + x) * 3];
        for (int ch = 0; ch < 3; ++ch) px[ch] += weight * acc[ch];
      }
    }
  }
  result.image = expose(rays, rgb, o);
  return result;
}

Eigen::Vector2d intensity_centroid(const Image& gray_image, double threshold) {
  const Image gray = to_gray_f32(gray_image);
  double sw = 0.0, sx = 0.0, sy = 0.0;
  for (int y = 0; y < gray.height(); ++y) {
    for (int x = 0; x < gray.width(); ++x) {
      const double v = gray.at<float>(x, y) - threshold;
      if (v <= 0.0) continue;
      sw += v;
      sx += v * x;
      sy += v * y;
    }
  }
  return {sx / sw, sy / sw};
}

}  // namespace chutelab::synth
