#include "chutelab/calib/residual_figure.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <opencv2/imgproc.hpp>

#include "chutelab/core/image_io.hpp"

namespace chutelab::calib {

namespace {

// Colours of the heights, readable on a gray image and apart in gray level too (BGR).
const cv::Scalar kColours[] = {{255, 80, 0},  {0, 160, 0},   {0, 0, 230},
                               {200, 0, 200}, {0, 170, 230}, {120, 60, 0}};

cv::Mat gray_canvas(const Image& background, int width, int height) {
  cv::Mat canvas(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  if (background.empty()) return canvas;
  const Image g = to_gray_f32(background);
  double hi = 0.0;
  for (float v : g.samples<float>()) hi = std::max(hi, static_cast<double>(v));
  for (int y = 0; y < std::min(height, g.height()); ++y) {
    for (int x = 0; x < std::min(width, g.width()); ++x) {
      // Faded towards white, so the arrows stand out.
      const auto v = static_cast<unsigned char>(
          std::clamp(128.0 + 127.0 * g.at<float>(x, y) / std::max(hi, 1e-9), 0.0, 255.0));
      canvas.at<cv::Vec3b>(y, x) = {v, v, v};
    }
  }
  return canvas;
}

}  // namespace

std::vector<unsigned char> residual_figure_png(const CalibratedCamera& camera,
                                               const std::vector<CalibratedView>& views,
                                               const Image& background) {
  int width = camera.model.width_px(), height = camera.model.height_px();
  const bool size_known = width > 0 && height > 0;
  double max_residual = 0.0, pitch = 16.0;
  double u_max = 0.0, v_max = 0.0;
  for (const auto& d : camera.dots) {
    u_max = std::max(u_max, d.pixel.x());
    v_max = std::max(v_max, d.pixel.y());
    if (d.used && std::isfinite(d.residual_px.norm()))
      max_residual = std::max(max_residual, d.residual_px.norm());
  }
  if (!size_known) {
    // A table without an image size: the dots' extent, within what a figure can hold.
    constexpr double kLargestPx = 8192.0;
    width = static_cast<int>(std::clamp(u_max + 20.0, 64.0, kLargestPx));
    height = static_cast<int>(std::clamp(v_max + 20.0, 64.0, kLargestPx));
  }
  // Enlarged ×2 so that text and arrows are legible on the rig's 128 px high images.
  constexpr int kZoom = 2;
  const int header = 44;
  const cv::Mat image = gray_canvas(background, width, height);
  cv::Mat zoomed;
  cv::resize(image, zoomed, cv::Size(width * kZoom, height * kZoom), 0, 0, cv::INTER_NEAREST);
  cv::Mat figure(height * kZoom + header, width * kZoom, CV_8UC3, cv::Scalar(255, 255, 255));
  zoomed.copyTo(figure(cv::Rect(0, header, width * kZoom, height * kZoom)));
  // The largest residual drawn a pitch long (at least: never shrunk).
  const double magnify = max_residual > 0.0 ? std::max(1.0, pitch / max_residual) : 1.0;
  std::map<double, int> colour_of;
  for (const auto& v : views) {
    if (v.camera == camera.name) colour_of.emplace(v.height_m, 0);
  }
  int next = 0;
  for (auto& [h, c] : colour_of) c = next++ % 6;
  double sum2 = 0.0;
  std::size_t used = 0;
  for (const auto& d : camera.dots) {
    const double h = d.view < views.size() ? views[d.view].height_m : 0.0;
    const cv::Scalar colour = kColours[colour_of.count(h) ? colour_of[h] : 0];
    const cv::Point2d at(d.pixel.x() * kZoom + kZoom / 2.0,
                         d.pixel.y() * kZoom + kZoom / 2.0 + header);
    if (!d.used) {
      cv::drawMarker(figure, at, cv::Scalar(0, 0, 0), cv::MARKER_TILTED_CROSS, 8, 1, cv::LINE_AA);
      continue;
    }
    sum2 += d.residual_px.squaredNorm();
    ++used;
    const cv::Point2d tip =
        at + cv::Point2d(d.residual_px.x(), d.residual_px.y()) * magnify * kZoom;
    cv::arrowedLine(figure, at, tip, colour, 1, cv::LINE_AA, 0, 0.3);
  }
  char title[256];
  std::snprintf(title, sizeof title,
                "camera %s (%s): reprojection residuals x%.0f, RMS %.3f px, max %.3f px",
                camera.name.c_str(), std::string(enum_to_string(camera.model.kind())).c_str(),
                magnify, used ? std::sqrt(sum2 / static_cast<double>(used)) : 0.0, max_residual);
  cv::putText(figure, title, {6, 18}, cv::FONT_HERSHEY_SIMPLEX, 0.5, {0, 0, 0}, 1, cv::LINE_AA);
  int x = 6;
  for (const auto& [h, c] : colour_of) {
    char label[64];
    std::snprintf(label, sizeof label, "y = %.1f mm", h * 1e3);
    cv::arrowedLine(figure, {x, 34}, {x + 20, 34}, kColours[c], 2, cv::LINE_AA, 0, 0.3);
    cv::putText(figure, label, {x + 26, 38}, cv::FONT_HERSHEY_SIMPLEX, 0.45, {0, 0, 0}, 1,
                cv::LINE_AA);
    x += 130;
  }
  cv::drawMarker(figure, {x + 8, 34}, {0, 0, 0}, cv::MARKER_TILTED_CROSS, 8, 1, cv::LINE_AA);
  cv::putText(figure, "outlier", {x + 18, 38}, cv::FONT_HERSHEY_SIMPLEX, 0.45, {0, 0, 0}, 1,
              cv::LINE_AA);
  Image rgb(figure.cols, figure.rows, 3, PixelType::u8);
  for (int y = 0; y < figure.rows; ++y) {
    for (int x = 0; x < figure.cols; ++x) {
      const cv::Vec3b bgr = figure.at<cv::Vec3b>(y, x);
      for (int c = 0; c < 3; ++c) rgb.at<std::uint8_t>(x, y, c) = bgr[2 - c];
    }
  }
  return encode_png(rgb, "residual figure");
}

}  // namespace chutelab::calib
