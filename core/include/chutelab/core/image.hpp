#pragma once
// Image: a 2D array of gray or colour samples, the value type every image-processing stage takes.
// Pixel (column i, row j) has its centre at (x, y) = (i, j); x to the right, y down (DESIGN.md).

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "chutelab/core/error.hpp"

namespace chutelab {

enum class PixelType { u8, u16, f32 };

std::string_view to_string(PixelType type);
PixelType pixel_type_from_string(std::string_view name);  // throws UserError
std::size_t bytes_per_sample(PixelType type);

template <class T>
constexpr PixelType pixel_type_of();
template <>
constexpr PixelType pixel_type_of<std::uint8_t>() {
  return PixelType::u8;
}
template <>
constexpr PixelType pixel_type_of<std::uint16_t>() {
  return PixelType::u16;
}
template <>
constexpr PixelType pixel_type_of<float>() {
  return PixelType::f32;
}

// Samples are stored row-major, channels interleaved; colour images are RGB (converted from
// a file's own order, e.g. BMP's BGR, at the file boundary). Invariant: the buffer holds
// width*height*channels samples.
class Image {
 public:
  Image() = default;
  // A zero-filled image. channels is 1 (gray) or 3 (RGB).
  Image(int width, int height, int channels, PixelType type);

  int width() const { return width_; }
  int height() const { return height_; }
  int channels() const { return channels_; }
  PixelType type() const { return type_; }
  bool empty() const { return width_ == 0 || height_ == 0; }
  std::size_t sample_count() const {
    return static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_) *
           static_cast<std::size_t>(channels_);
  }

  template <class T>
  std::span<T> samples() {
    check_type<T>();
    return {reinterpret_cast<T*>(data_.data()), sample_count()};
  }
  template <class T>
  std::span<const T> samples() const {
    check_type<T>();
    return {reinterpret_cast<const T*>(data_.data()), sample_count()};
  }
  template <class T>
  std::span<T> row(int y) {
    const std::size_t n = static_cast<std::size_t>(width_) * static_cast<std::size_t>(channels_);
    return samples<T>().subspan(static_cast<std::size_t>(y) * n, n);
  }
  template <class T>
  std::span<const T> row(int y) const {
    const std::size_t n = static_cast<std::size_t>(width_) * static_cast<std::size_t>(channels_);
    return samples<T>().subspan(static_cast<std::size_t>(y) * n, n);
  }
  template <class T>
  T& at(int x, int y, int c = 0) {
    return row<T>(y)[static_cast<std::size_t>(x * channels_ + c)];
  }
  template <class T>
  const T& at(int x, int y, int c = 0) const {
    return row<T>(y)[static_cast<std::size_t>(x * channels_ + c)];
  }

  // Raw bytes, for I/O.
  std::span<std::byte> bytes() { return data_; }
  std::span<const std::byte> bytes() const { return data_; }

  friend bool operator==(const Image&, const Image&) = default;

 private:
  template <class T>
  void check_type() const {
    CHUTELAB_ASSERT(pixel_type_of<T>() == type_);
  }

  int width_ = 0;
  int height_ = 0;
  int channels_ = 1;
  PixelType type_ = PixelType::u8;
  std::vector<std::byte> data_;
};

// Single-channel float copy on the original intensity scale (0–255 for 8-bit, 0–65535 for
// 16-bit); colour is reduced to Rec. 601 luma. The input to PIV and particle detection.
Image to_gray_f32(const Image& image);
// The same into a buffer of width × height samples, for loops that reuse one.
void to_gray_f32(const Image& image, std::span<float> out);

}  // namespace chutelab
