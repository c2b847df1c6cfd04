#include "chutelab/piv/mask.hpp"

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "chutelab/piv/piv_grid.hpp"

namespace chutelab::piv {

PixelMask pixel_mask_from_image(const Image& mask) {
  PixelMask out(static_cast<std::size_t>(mask.width()) * mask.height());
  const Image gray = to_gray_f32(mask);
  const auto s = gray.samples<float>();
  for (std::size_t k = 0; k < out.size(); ++k) out[k] = s[k] != 0.0f ? 1 : 0;
  return out;
}

std::vector<float> local_texture(std::span<const float> image, int width, int height, int window) {
  const cv::Mat src(height, width, CV_32F, const_cast<float*>(image.data()));
  cv::Mat mean, mean_sq;
  const cv::Size box(window, window);
  cv::boxFilter(src, mean, CV_32F, box, cv::Point(-1, -1), true, cv::BORDER_REFLECT);
  cv::boxFilter(src.mul(src), mean_sq, CV_32F, box, cv::Point(-1, -1), true, cv::BORDER_REFLECT);
  std::vector<float> out(static_cast<std::size_t>(width) * height);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const float m = mean.at<float>(y, x);
      out[static_cast<std::size_t>(y) * width + x] =
          std::sqrt(std::max(0.0f, mean_sq.at<float>(y, x) - m * m));
    }
  }
  return out;
}

PixelMask dry_pixels(std::span<const float> texture, double full_scale,
                     const DryMaskOptions& options) {
  const float threshold = static_cast<float>(options.min_std_fraction * full_scale);
  PixelMask out(texture.size());
  for (std::size_t k = 0; k < texture.size(); ++k) out[k] = texture[k] < threshold ? 1 : 0;
  return out;
}

PixelMask combine_masks(const PixelMask& a, const PixelMask& b) {
  if (a.empty()) return b;
  if (b.empty()) return a;
  PixelMask out(a.size());
  for (std::size_t k = 0; k < a.size(); ++k) out[k] = (a[k] || b[k]) ? 1 : 0;
  return out;
}

std::vector<std::uint8_t> node_mask(const PixelMask& pixels, int width, const Grid2D& grid,
                                    int window) {
  std::vector<std::uint8_t> out(grid.size(), 0);
  if (pixels.empty()) return out;
  for (int j = 0; j < grid.ny; ++j) {
    const int y0 = window_origin(grid.y(j), window);
    for (int i = 0; i < grid.nx; ++i) {
      const int x0 = window_origin(grid.x(i), window);
      int masked = 0;
      for (int y = y0; y < y0 + window; ++y) {
        const std::uint8_t* row = pixels.data() + static_cast<std::size_t>(y) * width + x0;
        for (int x = 0; x < window; ++x) masked += row[x] ? 1 : 0;
      }
      out[grid.index(i, j)] = 2 * masked > window * window ? 1 : 0;
    }
  }
  return out;
}

}  // namespace chutelab::piv
