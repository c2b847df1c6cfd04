#include "chutelab/calib/dots.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>

#include "chutelab/calib/robust.hpp"

namespace chutelab::calib {

std::optional<FieldError> DotDetectionOptions::validate() const {
  if (background_window_px < 0 || background_window_px > 4095)
    return field_error("background_window_px", background_window_px, "must be 0 (auto) to 4095");
  if (!(min_area_ratio > 0.0 && min_area_ratio < 1.0))
    return field_error("min_area_ratio", min_area_ratio, "must be in (0, 1)");
  if (!(max_area_ratio > 1.0 && std::isfinite(max_area_ratio)))
    return field_error("max_area_ratio", max_area_ratio, "must be finite and above 1");
  if (!(min_roundness >= 0.0 && min_roundness <= 1.0))
    return field_error("min_roundness", min_roundness, "must be in [0, 1]");
  return std::nullopt;
}

std::size_t DotDetection::accepted() const {
  return static_cast<std::size_t>(std::count_if(blobs.begin(), blobs.end(), [](const Blob& b) {
    return b.rejection == BlobRejection::none;
  }));
}

namespace {

// Otsu's threshold of a float image, through an 8-bit rescaling of its range.
double otsu_threshold(const cv::Mat& f) {
  double lo = 0, hi = 0;
  cv::minMaxLoc(f, &lo, &hi);
  if (!(hi > lo)) return hi;
  cv::Mat u8, unused;
  f.convertTo(u8, CV_8U, 255.0 / (hi - lo), -lo * 255.0 / (hi - lo));
  const double t = cv::threshold(u8, unused, 0, 255, cv::THRESH_BINARY | cv::THRESH_OTSU);
  return lo + (t + 0.5) * (hi - lo) / 255.0;
}

// The dots as the bright phase: inverted for dark dots.
cv::Mat dots_bright(const cv::Mat& gray, DotPolarity polarity) {
  if (polarity == DotPolarity::bright) return gray;
  double lo = 0, hi = 0;
  cv::minMaxLoc(gray, &lo, &hi);
  return hi - gray;
}

// Four times the median blob diameter under a global Otsu threshold: wider than any marker.
int automatic_window(const cv::Mat& bright) {
  cv::Mat mask = bright > otsu_threshold(bright);
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
  std::vector<double> areas;
  for (int k = 1; k < n; ++k) {
    const int a = stats.at<int>(k, cv::CC_STAT_AREA);
    if (a >= 3) areas.push_back(a);
  }
  const double d = 2.0 * std::sqrt(std::max(median(areas), 1.0) / std::numbers::pi);
  return std::max(9, 2 * static_cast<int>(std::ceil(2.0 * d)) + 1);
}

// σ of the flattened signal's noise, from the median absolute deviation of the (mostly plate)
// pixels.
double noise_sigma(const cv::Mat& signal) {
  std::vector<double> v;
  v.reserve(signal.total() / 4 + 1);
  for (int y = 0; y < signal.rows; y += 2) {
    const float* row = signal.ptr<float>(y);
    for (int x = 0; x < signal.cols; x += 2) v.push_back(row[x]);
  }
  const double m = median(v);
  for (double& x : v) x -= m;
  return robust_sigma(std::move(v));
}

struct Moments {
  double w = 0, x = 0, y = 0, xx = 0, yy = 0, xy = 0;
};

// Contrast-weighted moments over component k grown by one pixel.
Moments blob_moments(const cv::Mat& signal, const cv::Mat& labels, int k, const cv::Rect& box,
                     double floor) {
  Moments m;
  const cv::Rect grown =
      (box + cv::Size(2, 2) - cv::Point(1, 1)) & cv::Rect(0, 0, signal.cols, signal.rows);
  for (int y = grown.y; y < grown.y + grown.height; ++y) {
    for (int x = grown.x; x < grown.x + grown.width; ++x) {
      bool near = false;
      for (int dy = -1; dy <= 1 && !near; ++dy) {
        for (int dx = -1; dx <= 1 && !near; ++dx) {
          const int yy = y + dy, xx = x + dx;
          near = yy >= 0 && xx >= 0 && yy < labels.rows && xx < labels.cols &&
                 labels.at<int>(yy, xx) == k;
        }
      }
      if (!near) continue;
      const double w = std::max(0.0, signal.at<float>(y, x) - floor);
      m.w += w;
      m.x += w * x;
      m.y += w * y;
      m.xx += w * x * x;
      m.yy += w * y * y;
      m.xy += w * x * y;
    }
  }
  return m;
}

std::optional<Eigen::Vector2d> ellipse_centre(const cv::Mat& labels, int k, const cv::Rect& box) {
  cv::Mat mask = labels(box) == k;
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(mask, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE, box.tl());
  if (contours.empty() || contours.front().size() < 6) return std::nullopt;
  const cv::RotatedRect e = cv::fitEllipseDirect(contours.front());
  // The outline runs through the centres of the outermost pixels: half a pixel inside the edge
  // all round, which leaves the centre where it is.
  return Eigen::Vector2d(e.center.x, e.center.y);
}

}  // namespace

DotDetection detect_dots(const Image& image, const DotDetectionOptions& o) {
  CHUTELAB_ASSERT(!o.validate());
  const Image gray_image = to_gray_f32(image);
  const cv::Mat gray(gray_image.height(), gray_image.width(), CV_32F,
                     const_cast<float*>(gray_image.samples<float>().data()));
  const cv::Mat bright = dots_bright(gray, o.polarity);
  DotDetection out;
  out.background_window_px =
      o.background_window_px ? o.background_window_px | 1 : automatic_window(bright);
  const int w = out.background_window_px;
  cv::Mat signal;
  cv::morphologyEx(bright, signal, cv::MORPH_TOPHAT,
                   cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(w, w)));
  const double sigma = noise_sigma(signal);
  out.threshold = std::max(otsu_threshold(signal), 5.0 * sigma);
  cv::Mat mask = signal > out.threshold;
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
  std::vector<double> areas;
  for (int k = 1; k < n; ++k) {
    const cv::Rect box(stats.at<int>(k, cv::CC_STAT_LEFT), stats.at<int>(k, cv::CC_STAT_TOP),
                       stats.at<int>(k, cv::CC_STAT_WIDTH), stats.at<int>(k, cv::CC_STAT_HEIGHT));
    Blob b;
    b.area_px = stats.at<int>(k, cv::CC_STAT_AREA);
    const Moments m = blob_moments(signal, labels, k, box, 2.0 * sigma);
    if (!(m.w > 0.0)) continue;
    b.contrast = m.w;
    b.centre_px = {m.x / m.w, m.y / m.w};
    const double cxx = m.xx / m.w - b.centre_px.x() * b.centre_px.x();
    const double cyy = m.yy / m.w - b.centre_px.y() * b.centre_px.y();
    const double cxy = m.xy / m.w - b.centre_px.x() * b.centre_px.y();
    const double half_trace = 0.5 * (cxx + cyy);
    const double root = std::sqrt(std::max(0.0, 0.25 * (cxx - cyy) * (cxx - cyy) + cxy * cxy));
    const double major = half_trace + root, minor = half_trace - root;
    b.roundness = major > 0.0 ? std::sqrt(std::max(0.0, minor) / major) : 0.0;
    if (box.x == 0 || box.y == 0 || box.x + box.width == gray.cols ||
        box.y + box.height == gray.rows) {
      b.rejection = BlobRejection::border;  // clipped: its centre would be biased inwards
    } else if (o.centre == CentreMethod::ellipse) {
      if (const auto c = ellipse_centre(labels, k, box)) b.centre_px = *c;
    }
    if (b.rejection == BlobRejection::none) areas.push_back(b.area_px);
    out.blobs.push_back(b);
  }
  const double typical = median(areas);
  for (Blob& b : out.blobs) {
    if (b.rejection != BlobRejection::none) continue;
    if (b.area_px < o.min_area_ratio * typical) {
      b.rejection = BlobRejection::too_small;
    } else if (b.area_px > o.max_area_ratio * typical) {
      b.rejection = BlobRejection::too_large;
    } else if (b.roundness < o.min_roundness) {
      b.rejection = BlobRejection::not_round;
    }
  }
  return out;
}

}  // namespace chutelab::calib
