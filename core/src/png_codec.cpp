// PNG through libpng's classic API (the simplified API converts 16-bit samples as linear light).
// libpng reports errors by longjmp: the functions that call setjmp hold only trivially
// destructible locals, so the jump skips no destructor.

#include <png.h>

#include <bit>
#include <csetjmp>
#include <cstdio>
#include <cstring>

#include "image_codecs.hpp"

namespace chutelab::codecs {
namespace {

struct PngErrors {
  char message[256] = "";
};

void on_png_error(png_structp png, png_const_charp text) {
  auto* errors = static_cast<PngErrors*>(png_get_error_ptr(png));
  std::snprintf(errors->message, sizeof errors->message, "%s", text);
  png_longjmp(png, 1);
}

void on_png_warning(png_structp, png_const_charp) {}  // e.g. unknown chunks: not the user's problem

struct MemoryReader {
  const unsigned char* data;
  std::size_t size;
  std::size_t at;
};

void read_from_memory(png_structp png, png_bytep out, png_size_t n) {
  auto* in = static_cast<MemoryReader*>(png_get_io_ptr(png));
  if (n > in->size - in->at) png_error(png, "truncated");
  std::memcpy(out, in->data + in->at, n);
  in->at += n;
}

struct PngShape {
  png_uint_32 width = 0, height = 0;
  int channels = 0, bit_depth = 0;
};

// Reads the header and sets the transforms to 8/16-bit gray or RGB, native byte order.
bool read_png_header(png_structp png, png_infop info, PngShape& shape) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_read_info(png, info);
  const int colour = png_get_color_type(png, info);
  const int depth = png_get_bit_depth(png, info);
  if (colour == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
  if (colour == PNG_COLOR_TYPE_GRAY && depth < 8) png_set_expand_gray_1_2_4_to_8(png);
  // Palette expansion turns a tRNS chunk into alpha too.
  if ((colour & PNG_COLOR_MASK_ALPHA) || png_get_valid(png, info, PNG_INFO_tRNS)) {
    png_set_strip_alpha(png);
  }
  if (depth == 16 && std::endian::native == std::endian::little) png_set_swap(png);  // big-endian
  png_set_interlace_handling(png);
  png_read_update_info(png, info);
  shape.width = png_get_image_width(png, info);
  shape.height = png_get_image_height(png, info);
  shape.channels = png_get_channels(png, info);
  shape.bit_depth = png_get_bit_depth(png, info);
  return true;
}

bool read_png_rows(png_structp png, png_bytepp rows) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_read_image(png, rows);
  png_read_end(png, nullptr);
  return true;
}

// libpng takes non-const rows for writing too, but copies each row before transforming it.
std::vector<png_bytep> row_pointers(std::span<const std::byte> bytes, int height) {
  std::vector<png_bytep> rows(static_cast<std::size_t>(height));
  const std::size_t stride = bytes.size() / rows.size();
  for (std::size_t y = 0; y < rows.size(); ++y) {
    rows[y] = const_cast<png_bytep>(reinterpret_cast<const png_byte*>(bytes.data() + y * stride));
  }
  return rows;
}

struct MemoryWriter {
  std::vector<unsigned char>* out;
};

void write_to_memory(png_structp png, png_bytep data, png_size_t n) {
  auto* w = static_cast<MemoryWriter*>(png_get_io_ptr(png));
  w->out->insert(w->out->end(), data, data + n);
}

void flush_nothing(png_structp) {}

bool write_png_rows(png_structp png, png_infop info, const Image& image, png_bytepp rows) {
  if (setjmp(png_jmpbuf(png))) return false;
  const int depth = image.type() == PixelType::u16 ? 16 : 8;
  const int colour = image.channels() == 3 ? PNG_COLOR_TYPE_RGB : PNG_COLOR_TYPE_GRAY;
  png_set_IHDR(png, info, static_cast<png_uint_32>(image.width()),
               static_cast<png_uint_32>(image.height()), depth, colour, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  // Level 1 with the Sub filter: particle images compress about as well as at level 9 and the
  // synthetic-image commands write many frames.
  png_set_compression_level(png, 1);
  png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_SUB);
  png_write_info(png, info);
  if (depth == 16 && std::endian::native == std::endian::little) png_set_swap(png);
  png_write_image(png, rows);
  png_write_end(png, info);
  return true;
}

// The read structs, destroyed however decode_png leaves (a size refused, bad_alloc).
struct PngReader {
  png_structp png = nullptr;
  png_infop info = nullptr;
  ~PngReader() { png_destroy_read_struct(&png, info ? &info : nullptr, nullptr); }
};

struct PngWriter {
  png_structp png = nullptr;
  png_infop info = nullptr;
  ~PngWriter() { png_destroy_write_struct(&png, info ? &info : nullptr); }
};

}  // namespace

Image decode_png(std::span<const unsigned char> bytes, const std::string& name) {
  PngErrors errors;
  PngReader r;
  r.png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &errors, on_png_error, on_png_warning);
  if (!r.png) throw UserError("out of memory reading PNG", name);
  r.info = png_create_info_struct(r.png);
  MemoryReader reader{bytes.data(), bytes.size(), 0};
  png_set_read_fn(r.png, &reader, read_from_memory);
  PngShape shape;
  if (!r.info || !read_png_header(r.png, r.info, shape)) {
    throw UserError(std::string("unreadable PNG: ") + errors.message, name);
  }
  if (shape.channels != 1 && shape.channels != 3) {
    throw UserError("unsupported PNG: " + std::to_string(shape.channels) + " channels", name);
  }
  require_plausible_size(shape.width, shape.height, shape.channels * (shape.bit_depth / 8),
                         static_cast<double>(bytes.size()), 1100.0, "PNG", name);
  Image image(static_cast<int>(shape.width), static_cast<int>(shape.height), shape.channels,
              shape.bit_depth == 16 ? PixelType::u16 : PixelType::u8);
  std::vector<png_bytep> rows = row_pointers(image.bytes(), image.height());
  if (!read_png_rows(r.png, rows.data())) {
    throw UserError(std::string("unreadable PNG: ") + errors.message, name);
  }
  return image;
}

std::vector<unsigned char> encode_png(const Image& image, const std::string& name) {
  if (image.type() == PixelType::f32) {
    throw UserError("PNG holds 8- or 16-bit samples; write float images as .tif", name);
  }
  if (image.empty()) throw UserError("refusing to write an empty image", name);
  PngErrors errors;
  PngWriter w;
  w.png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &errors, on_png_error, on_png_warning);
  if (!w.png) throw UserError("out of memory writing PNG", name);
  w.info = png_create_info_struct(w.png);
  std::vector<unsigned char> out;
  MemoryWriter writer{&out};
  png_set_write_fn(w.png, &writer, write_to_memory, flush_nothing);
  std::vector<png_bytep> rows = row_pointers(image.bytes(), image.height());
  if (!w.info || !write_png_rows(w.png, w.info, image, rows.data())) {
    throw UserError(std::string("cannot encode PNG: ") + errors.message, name);
  }
  return out;
}

}  // namespace chutelab::codecs
