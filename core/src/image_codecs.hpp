#pragma once
// The image file formats, each read and written through its own reference library (libpng,
// libtiff, libjpeg) or, for BMP, by hand. We do not go through OpenCV's imgcodecs: it links 141
// libraries (GDAL, GDCM and codecs we never use) and made every command start in 150 ms instead
// of 40 ms (issue #15). Private to core; image_io.cpp picks the codec by extension.
//
// Each decoder returns our Image (gray or RGB, u8/u16/f32); every failure is a UserError with
// `name` as its input. Encoders refuse sample types their format cannot hold.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "chutelab/core/image.hpp"
#include "chutelab/core/image_io.hpp"

namespace chutelab::codecs {

// A header of a few bytes must not make the program allocate gigabytes. Decoded images are
// refused above 2 GiB of samples, or above max_ratio times the bytes of the file they come from
// (deflate cannot compress by more than 1032:1, nor JPEG's Huffman codes much beyond 200:1; 0
// skips this check, for TIFF's codecs without such a bound).
inline void require_plausible_size(double width, double height, double bytes_per_pixel,
                                   double file_bytes, double max_ratio, const std::string& format,
                                   const std::string& name) {
  const double bytes = width * height * bytes_per_pixel;
  const std::string size = std::to_string(static_cast<long long>(width)) + "x" +
                           std::to_string(static_cast<long long>(height)) + " px";
  if (bytes > 2147483648.0) {
    throw UserError(format + " image of " + size + " is larger than 2 GiB decoded", name);
  }
  if (max_ratio > 0.0 && bytes > max_ratio * file_bytes + 1048576.0) {
    throw UserError("damaged " + format + ": a " + size + " image cannot come from " +
                        std::to_string(static_cast<long long>(file_bytes)) + " bytes",
                    name);
  }
}

// A 4-byte big-endian field (PNG's lengths, CRCs and sizes).
inline std::uint32_t big_endian32(const unsigned char* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) |
         p[3];
}

// The bytes of a PNG whose chunks image_io has checked (lengths, CRCs): not checked again.
Image decode_png(std::span<const unsigned char> bytes, const std::string& name);
// decode_png's direct path, which it tries first: non-interlaced 8- or 16-bit gray or RGB, the
// image data inflated by libdeflate (2–3× zlib's speed; decoding was most of a PTV command's
// time) and unfiltered here (PNG spec §9). Nothing where the file is of another kind or
// anything is amiss: libpng then decodes it, or says what is wrong.
std::optional<Image> decode_png_direct(std::span<const unsigned char> bytes,
                                       const std::string& name);
std::vector<unsigned char> encode_png(const Image& image, const std::string& name);

Image decode_jpeg(std::span<const unsigned char> bytes, const std::string& name);
std::vector<unsigned char> encode_jpeg(const Image& image, const std::string& name);

Image decode_bmp(std::span<const unsigned char> bytes, const std::string& name);
std::vector<unsigned char> encode_bmp(const Image& image, const std::string& name);

// TIFF is read from and written to files: libtiff seeks between a file's pages.
std::size_t tiff_page_count(const std::filesystem::path& path);
Image read_tiff_page(const std::filesystem::path& path, int page);
std::vector<Image> read_tiff_pages(const std::filesystem::path& path);
// All pages (one size and type each) as the bytes of one file.
std::vector<unsigned char> encode_tiff(std::span<const Image> pages, TiffCompression compression,
                                       const std::string& name);

}  // namespace chutelab::codecs
