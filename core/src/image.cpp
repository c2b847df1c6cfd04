#include "chutelab/core/image.hpp"

#include <string>

namespace chutelab {

std::string_view to_string(PixelType type) {
  switch (type) {
    case PixelType::u8:
      return "u8";
    case PixelType::u16:
      return "u16";
    case PixelType::f32:
      return "f32";
  }
  CHUTELAB_ASSERT(false);
  return {};
}

PixelType pixel_type_from_string(std::string_view name) {
  for (PixelType t : {PixelType::u8, PixelType::u16, PixelType::f32}) {
    if (to_string(t) == name) return t;
  }
  throw UserError("unknown pixel type '" + std::string(name) + "', expected u8, u16 or f32",
                  "pixel type");
}

std::size_t bytes_per_sample(PixelType type) {
  switch (type) {
    case PixelType::u8:
      return 1;
    case PixelType::u16:
      return 2;
    case PixelType::f32:
      return 4;
  }
  CHUTELAB_ASSERT(false);
  return 0;
}

Image::Image(int width, int height, int channels, PixelType type)
    : width_(width), height_(height), channels_(channels), type_(type) {
  CHUTELAB_ASSERT(width >= 0 && height >= 0);
  CHUTELAB_ASSERT(channels == 1 || channels == 3);
  data_.resize(sample_count() * bytes_per_sample(type));
}

namespace {

template <class T>
void copy_as_gray(const Image& in, std::span<float> dst) {
  const auto src = in.samples<T>();
  if (in.channels() == 1) {
    for (std::size_t k = 0; k < dst.size(); ++k) dst[k] = static_cast<float>(src[k]);
    return;
  }
  for (std::size_t k = 0; k < dst.size(); ++k) {
    // Rec. 601 luma, the weighting OpenCV's COLOR_RGB2GRAY uses.
    dst[k] = 0.299f * static_cast<float>(src[3 * k]) + 0.587f * static_cast<float>(src[3 * k + 1]) +
             0.114f * static_cast<float>(src[3 * k + 2]);
  }
}

}  // namespace

void to_gray_f32(const Image& image, std::span<float> out) {
  CHUTELAB_ASSERT(out.size() == static_cast<std::size_t>(image.width()) * image.height());
  switch (image.type()) {
    case PixelType::u8:
      copy_as_gray<std::uint8_t>(image, out);
      break;
    case PixelType::u16:
      copy_as_gray<std::uint16_t>(image, out);
      break;
    case PixelType::f32:
      copy_as_gray<float>(image, out);
      break;
  }
}

Image to_gray_f32(const Image& image) {
  Image out(image.width(), image.height(), 1, PixelType::f32);
  to_gray_f32(image, out.samples<float>());
  return out;
}

}  // namespace chutelab
