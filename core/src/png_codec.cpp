// PNG through libpng's classic API (the simplified API converts 16-bit samples as linear light),
// with a direct path for what cameras and our own commands write (PNG spec §9, filtering).
// libpng reports errors by longjmp: the functions that call setjmp hold only trivially
// destructible locals, so the jump skips no destructor.

#include <libdeflate.h>
#include <png.h>

#include <algorithm>
#include <bit>
#include <csetjmp>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <optional>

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

// Paeth's predictor (PNG spec §9.4): whichever of left, up and up-left is nearest left + up −
// up-left.
unsigned char paeth(int a, int b, int c) {
  const int p = a + b - c, pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
  return static_cast<unsigned char>(pa <= pb && pa <= pc ? a : (pb <= pc ? b : c));
}

// Sub: each byte adds the byte a pixel to its left. The left pixel is carried in registers:
// through memory each step would wait for the store before it (most of the decoding time).
template <std::size_t Bpp>
void unfilter_sub(const unsigned char* in, unsigned char* out, std::size_t n) {
  unsigned char left[Bpp] = {};
  for (std::size_t i = 0; i + Bpp <= n; i += Bpp) {
    for (std::size_t k = 0; k < Bpp; ++k) {
      left[k] = static_cast<unsigned char>(left[k] + in[i + k]);
      out[i + k] = left[k];
    }
  }
}

// Undoes one row's filter from `in` into `out`; `up` is the row above, unfiltered (zeros for the
// first).
bool unfilter_row(int filter, const unsigned char* in, unsigned char* out, const unsigned char* up,
                  std::size_t n, std::size_t bpp) {
  switch (filter) {
    case 0:
      std::memcpy(out, in, n);
      return true;
    case 1:
      switch (bpp) {
        case 1:
          unfilter_sub<1>(in, out, n);
          return true;
        case 2:
          unfilter_sub<2>(in, out, n);
          return true;
        case 3:
          unfilter_sub<3>(in, out, n);
          return true;
        case 6:
          unfilter_sub<6>(in, out, n);
          return true;
        default:
          return false;
      }
    case 2:
      for (std::size_t i = 0; i < n; ++i) out[i] = static_cast<unsigned char>(in[i] + up[i]);
      return true;
    case 3:
      for (std::size_t i = 0; i < n; ++i) {
        const int left = i >= bpp ? out[i - bpp] : 0;
        out[i] = static_cast<unsigned char>(in[i] + ((left + up[i]) >> 1));
      }
      return true;
    case 4:
      for (std::size_t i = 0; i < n; ++i) {
        const int left = i >= bpp ? out[i - bpp] : 0, corner = i >= bpp ? up[i - bpp] : 0;
        out[i] = static_cast<unsigned char>(in[i] + paeth(left, up[i], corner));
      }
      return true;
    default:
      return false;
  }
}

// What the direct path reads of a PNG: its header, and its image data gathered from all its
// IDAT chunks.
struct PngLayout {
  std::uint32_t width = 0, height = 0;
  int depth = 0, channels = 0;
};

// The layout, if the file is of the direct path's kind: not interlaced, 8- or 16-bit gray or RGB
// without tRNS, no critical chunk but IHDR, PLTE (a suggested palette), IDAT and IEND, and
// within libpng's default limit of 10⁶ px a side. False otherwise: libpng judges the rest. The
// chunks' lengths and CRCs were checked by image_io.
bool read_png_layout(std::span<const unsigned char> bytes, PngLayout& layout,
                     std::vector<unsigned char>& idat) {
  constexpr std::uint32_t kMaxSide = 1000000;
  idat.clear();
  for (std::size_t at = 8; at + 12 <= bytes.size();) {
    const std::uint32_t length = big_endian32(&bytes[at]);
    const unsigned char* type = &bytes[at + 4];
    const unsigned char* data = type + 4;
    const auto is = [&](const char* name) { return std::equal(type, type + 4, name); };
    if (at == 8) {
      if (!is("IHDR") || length != 13) return false;
      layout.width = big_endian32(data);
      layout.height = big_endian32(data + 4);
      layout.depth = data[8];
      const int colour = data[9];
      // Compression and filter method 0, no interlace.
      if ((layout.depth != 8 && layout.depth != 16) || (colour != 0 && colour != 2) ||
          data[10] != 0 || data[11] != 0 || data[12] != 0 || layout.width == 0 ||
          layout.height == 0 || layout.width > kMaxSide || layout.height > kMaxSide)
        return false;
      layout.channels = colour == 2 ? 3 : 1;
    } else if (is("IDAT")) {
      idat.insert(idat.end(), data, data + length);
    } else if (is("IEND")) {
      return !idat.empty();
    } else if (is("tRNS") || ((type[0] & 0x20) == 0 && !is("PLTE"))) {  // §5.4: critical
      return false;
    }
    at += 12 + length;
  }
  return false;
}

// Undoes every row's filter from the inflated stream (a filter byte, then the row) into `out`.
bool unfilter_rows(const unsigned char* raw, const PngLayout& layout, unsigned char* out) {
  const std::size_t bpp = static_cast<std::size_t>(layout.channels * layout.depth / 8);
  const std::size_t row_bytes = bpp * layout.width;
  thread_local std::vector<unsigned char> zeros;  // the row above the first
  zeros.assign(row_bytes, 0);
  for (std::size_t y = 0; y < layout.height; ++y) {
    const unsigned char* in = raw + y * (row_bytes + 1);
    unsigned char* row = out + y * row_bytes;
    if (!unfilter_row(in[0], in + 1, row, y == 0 ? zeros.data() : row - row_bytes, row_bytes, bpp))
      return false;
  }
  // PNG's 16-bit samples are big-endian.
  if (layout.depth == 16 && std::endian::native == std::endian::little) {
    for (std::size_t i = 0; i + 1 < layout.height * row_bytes; i += 2)
      std::swap(out[i], out[i + 1]);
  }
  return true;
}

struct DecompressorDeleter {
  void operator()(libdeflate_decompressor* d) const { libdeflate_free_decompressor(d); }
};

// A per-thread buffer is kept between frame-sized images; a large image's is let go after it.
struct ReleaseIfLarge {
  std::vector<unsigned char>& buffer;
  ~ReleaseIfLarge() {
    if (buffer.capacity() > (std::size_t{16} << 20)) std::vector<unsigned char>().swap(buffer);
  }
};

}  // namespace

std::optional<Image> decode_png_direct(std::span<const unsigned char> bytes,
                                       const std::string& name) {
  thread_local std::vector<unsigned char> idat, raw;
  const ReleaseIfLarge release_idat{idat}, release_raw{raw};
  PngLayout layout;
  if (!read_png_layout(bytes, layout, idat)) return std::nullopt;
  require_plausible_size(layout.width, layout.height, layout.channels * (layout.depth / 8),
                         static_cast<double>(bytes.size()), 1100.0, "PNG", name);
  const std::size_t row_bytes =
      static_cast<std::size_t>(layout.channels * layout.depth / 8) * layout.width;
  const std::size_t filtered = (row_bytes + 1) * layout.height;
  raw.resize(filtered);
  thread_local std::unique_ptr<libdeflate_decompressor, DecompressorDeleter> inflater(
      libdeflate_alloc_decompressor());
  std::size_t got = 0;
  if (!inflater ||
      libdeflate_zlib_decompress(inflater.get(), idat.data(), idat.size(), raw.data(), filtered,
                                 &got) != LIBDEFLATE_SUCCESS ||
      got != filtered)
    return std::nullopt;
  Image image(static_cast<int>(layout.width), static_cast<int>(layout.height), layout.channels,
              layout.depth == 16 ? PixelType::u16 : PixelType::u8);
  if (!unfilter_rows(raw.data(), layout, reinterpret_cast<unsigned char*>(image.bytes().data())))
    return std::nullopt;
  return image;
}

Image decode_png(std::span<const unsigned char> bytes, const std::string& name) {
  if (std::optional<Image> direct = decode_png_direct(bytes, name)) return std::move(*direct);
  PngErrors errors;
  PngReader r;
  r.png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &errors, on_png_error, on_png_warning);
  if (!r.png) throw UserError("out of memory reading PNG", name);
  r.info = png_create_info_struct(r.png);
  MemoryReader reader{bytes.data(), bytes.size(), 0};
  png_set_read_fn(r.png, &reader, read_from_memory);
  // image_io checked every chunk's CRC before decoding, to say where a file is damaged.
  png_set_crc_action(r.png, PNG_CRC_QUIET_USE, PNG_CRC_QUIET_USE);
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
