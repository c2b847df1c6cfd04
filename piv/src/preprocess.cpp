#include "chutelab/piv/preprocess.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "chutelab/core/error.hpp"

namespace chutelab::piv {

BackgroundAccumulator::BackgroundAccumulator(int width, int height, bool mean)
    : mean_(mean),
      acc_(static_cast<std::size_t>(width) * height,
           mean ? 0.0 : std::numeric_limits<double>::infinity()) {}

void BackgroundAccumulator::add(std::span<const float> frame) {
  CHUTELAB_ASSERT(frame.size() == acc_.size());
  for (std::size_t k = 0; k < acc_.size(); ++k) {
    acc_[k] = mean_ ? acc_[k] + frame[k] : std::min(acc_[k], static_cast<double>(frame[k]));
  }
  ++frames_;
}

void BackgroundAccumulator::merge(const BackgroundAccumulator& other) {
  for (std::size_t k = 0; k < acc_.size(); ++k) {
    acc_[k] = mean_ ? acc_[k] + other.acc_[k] : std::min(acc_[k], other.acc_[k]);
  }
  frames_ += other.frames_;
}

std::vector<float> BackgroundAccumulator::background() const {
  std::vector<float> out(acc_.size(), 0.0f);
  if (frames_ == 0) return out;
  for (std::size_t k = 0; k < acc_.size(); ++k) {
    out[k] = static_cast<float>(mean_ ? acc_[k] / static_cast<double>(frames_) : acc_[k]);
  }
  return out;
}

void preprocess_frame(std::span<float> frame, int width, int height,
                      const PreprocessOptions& options, std::span<const float> background) {
  if (options.background != Background::off) {
    CHUTELAB_ASSERT(background.size() == frame.size());
    for (std::size_t k = 0; k < frame.size(); ++k)
      frame[k] = std::max(0.0f, frame[k] - background[k]);
  }
  cv::Mat mat(height, width, CV_32F, frame.data());
  if (options.highpass_sigma_px > 0.0) {
    // Removes illumination gradients and glare wider than particles (σ of a few px).
    cv::Mat low;
    cv::GaussianBlur(mat, low, cv::Size(0, 0), options.highpass_sigma_px, 0.0, cv::BORDER_REFLECT);
    mat -= low;
    cv::max(mat, 0.0, mat);
  }
  if (options.cap_k > 0.0) {
    // Intensity capping (Shavit, Lowe & Steinbuck 2007): bright specular highlights would
    // otherwise dominate the correlation.
    cv::Scalar mean, stddev;
    cv::meanStdDev(mat, mean, stddev);
    cv::min(mat, mean[0] + options.cap_k * stddev[0], mat);
  }
  if (options.clahe_clip > 0.0) {
    double lo = 0.0, hi = 0.0;
    cv::minMaxLoc(mat, &lo, &hi);
    if (hi > lo) {
      cv::Mat u16;
      mat.convertTo(u16, CV_16U, 65535.0 / (hi - lo), -lo * 65535.0 / (hi - lo));
      const cv::Size tiles(std::max(1, width / options.clahe_tile_px),
                           std::max(1, height / options.clahe_tile_px));
      cv::Ptr<cv::CLAHE> clahe = cv::createCLAHE(options.clahe_clip, tiles);
      cv::Mat out;
      clahe->apply(u16, out);
      out.convertTo(mat, CV_32F, (hi - lo) / 65535.0, lo);  // writes into frame's buffer
    }
  }
}

double intensity_scale(std::span<const float> frame) {
  std::vector<float> copy(frame.begin(), frame.end());
  if (copy.empty()) return 1.0;
  const std::size_t k = static_cast<std::size_t>(0.999 * static_cast<double>(copy.size() - 1));
  std::nth_element(copy.begin(), copy.begin() + static_cast<std::ptrdiff_t>(k), copy.end());
  return std::max(1e-6, static_cast<double>(copy[k]));
}

}  // namespace chutelab::piv
