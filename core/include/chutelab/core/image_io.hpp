#pragma once
// Image files: PNG, TIFF (8/16-bit and float, multi-page), BMP, JPEG, told apart by their first
// bytes (core/src/image_codecs.hpp says through which libraries); and image sequences
// given as a directory, a glob or a multi-page TIFF, in natural sort order (frame2 < frame10).

#include <filesystem>
#include <string>
#include <vector>

#include "chutelab/core/image.hpp"

namespace chutelab {

// Reads the first page of an image file, keeping its bit depth (8 or 16 bit, or 32-bit float
// TIFF) and its channels (gray or RGB). Unreadable or empty files are UserErrors naming the file.
Image read_image(const std::filesystem::path& path);

// All pages of a (multi-page) TIFF, or the single image of another format.
std::vector<Image> read_image_pages(const std::filesystem::path& path);

// Writes by extension (.png, .tif/.tiff, .bmp, .jpg); temporary name, then rename.
void write_image(const std::filesystem::path& path, const Image& image);

// TIFFs are written uncompressed by default, as cameras write them: particle images are noise
// to a compressor (LZW made 1080 x 170 px 16-bit frames 11-23 % larger, Deflate 7-12 % smaller)
// and decoding either takes 5x as long as reading the samples.
enum class TiffCompression { none, lzw };

// Writes a multi-page TIFF (all pages of one size and type).
void write_tiff_pages(const std::filesystem::path& path, const std::vector<Image>& pages,
                      TiffCompression compression = TiffCompression::none);

// The bytes of a PNG file holding the image (8 or 16-bit; `name` for errors): for figures that
// are embedded or written by the caller.
std::vector<unsigned char> encode_png(const Image& image, const std::string& name);

// "a10" < "a9" lexically but not naturally: digit runs compare by value.
bool natural_less(const std::string& a, const std::string& b);

// An ordered list of frames resolved from a directory, a glob pattern or a (multi-page) image
// file. Frames are read one at a time; each must match the size and type of the first.
class ImageSequence {
 public:
  // spec: a directory (its image files), a glob ('run/*.tif'), or one image file (its pages).
  static ImageSequence open(const std::string& spec);

  std::size_t size() const { return frames_.size(); }
  int width() const { return width_; }
  int height() const { return height_; }
  int channels() const { return channels_; }
  PixelType type() const { return type_; }
  // "run/img_0003.tif" or "run.tif[3]", for messages and provenance.
  std::string frame_name(std::size_t index) const;
  Image read(std::size_t index) const;

 private:
  struct Frame {
    std::filesystem::path path;
    int page = 0;  // page within a multi-page TIFF
  };
  std::vector<Frame> frames_;
  std::string spec_;
  int width_ = 0;
  int height_ = 0;
  int channels_ = 1;
  PixelType type_ = PixelType::u8;
};

}  // namespace chutelab
