// TIFF through libtiff. Read: gray, RGB and palette images of 1, 8, 16, 32 or 64-bit samples,
// in strips or tiles, interleaved or planar; other layouts (YCbCr, CMYK, 2- or 4-bit) through
// libtiff's RGBA reader, as 8-bit RGB. Written: one or more pages, uncompressed or LZW, in memory
// and then to disk by the caller's temporary-name-and-rename.

#include <tiffio.h>

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <mutex>
#include <type_traits>

#include "image_codecs.hpp"

namespace chutelab::codecs {
namespace {

// libtiff's handlers are process-wide; the last message is kept per thread, so frames read in
// parallel report their own errors.
thread_local std::string tiff_message;

void on_tiff_error(const char*, const char* format, va_list args) {
  char text[256];
  std::vsnprintf(text, sizeof text, format, args);
  tiff_message = text;
}

void on_tiff_warning(const char*, const char*, va_list) {}  // e.g. unknown tags

void install_tiff_handlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    TIFFSetErrorHandler(on_tiff_error);
    TIFFSetWarningHandler(on_tiff_warning);
  });
  tiff_message.clear();
}

std::string with_tiff_message(const std::string& problem) {
  return tiff_message.empty() ? problem : problem + ": " + tiff_message;
}

struct TiffCloser {
  void operator()(TIFF* tif) const { TIFFClose(tif); }
};
using TiffHandle = std::unique_ptr<TIFF, TiffCloser>;

TiffHandle open_for_reading(const std::filesystem::path& path) {
  install_tiff_handlers();
  TiffHandle tif(TIFFOpen(path.c_str(), "r"));
  if (!tif) throw UserError(with_tiff_message("unreadable TIFF"), path.string());
  return tif;
}

struct TiffLayout {
  std::uint32_t width = 0, height = 0;
  std::uint16_t bits = 1, samples = 1, format = SAMPLEFORMAT_UINT;
  std::uint16_t photometric = PHOTOMETRIC_MINISBLACK, planar = PLANARCONFIG_CONTIG;
  bool tiled = false;

  int planes() const { return planar == PLANARCONFIG_SEPARATE ? samples : 1; }
  int samples_per_plane() const { return planar == PLANARCONFIG_SEPARATE ? 1 : samples; }
  std::size_t row_bytes() const {
    return (static_cast<std::size_t>(width) * static_cast<std::size_t>(samples_per_plane()) * bits +
            7) /
           8;
  }
  std::size_t plane_bytes() const { return row_bytes() * height; }
};

TiffLayout layout_of(TIFF* tif, const std::string& name) {
  TiffLayout l;
  if (!TIFFGetField(tif, TIFFTAG_IMAGEWIDTH, &l.width) ||
      !TIFFGetField(tif, TIFFTAG_IMAGELENGTH, &l.height) || l.width == 0 || l.height == 0) {
    throw UserError("unreadable or empty image", name);
  }
  TIFFGetFieldDefaulted(tif, TIFFTAG_BITSPERSAMPLE, &l.bits);
  TIFFGetFieldDefaulted(tif, TIFFTAG_SAMPLESPERPIXEL, &l.samples);
  // Compressed strips have no bound on their ratio (zstd, LZW runs), so only the total is
  // capped; uncompressed samples must be in the file.
  std::uint16_t compression = COMPRESSION_NONE;
  TIFFGetFieldDefaulted(tif, TIFFTAG_COMPRESSION, &compression);
  const double file_bytes = static_cast<double>(TIFFGetSizeProc(tif)(TIFFClientdata(tif)));
  // The samples' own size (1/8 byte a pixel for bilevel), which an uncompressed file holds.
  require_plausible_size(l.width, l.height, l.samples * l.bits / 8.0, file_bytes,
                         compression == COMPRESSION_NONE ? 1.0 : 0.0, "TIFF", name);
  TIFFGetFieldDefaulted(tif, TIFFTAG_SAMPLEFORMAT, &l.format);
  TIFFGetFieldDefaulted(tif, TIFFTAG_PLANARCONFIG, &l.planar);
  if (!TIFFGetField(tif, TIFFTAG_PHOTOMETRIC, &l.photometric)) {
    l.photometric = l.samples >= 3 ? PHOTOMETRIC_RGB : PHOTOMETRIC_MINISBLACK;
  }
  l.tiled = TIFFIsTiled(tif) != 0;
  return l;
}

// The layouts read sample by sample; others go through the RGBA reader.
bool read_directly(const TiffLayout& l) {
  const bool bits_ok = l.bits == 8 || l.bits == 16 || l.bits == 32 || l.bits == 64 ||
                       (l.bits == 1 && !l.tiled && l.samples == 1);
  switch (l.photometric) {
    case PHOTOMETRIC_MINISBLACK:
    case PHOTOMETRIC_MINISWHITE:
      return bits_ok && l.samples >= 1;
    case PHOTOMETRIC_RGB:
      return bits_ok && l.samples >= 3 && l.bits != 1;
    case PHOTOMETRIC_PALETTE:
      return l.bits == 8 && l.samples == 1;
    default:
      return false;
  }
}

// The decoded samples of the page into raw (plane_bytes × planes), plane after plane, each row
// `row_bytes` long.
void read_raw(TIFF* tif, const TiffLayout& l, std::span<unsigned char> raw,
              const std::string& name) {
  CHUTELAB_ASSERT(raw.size() == l.plane_bytes() * static_cast<std::size_t>(l.planes()));
  const std::size_t row_bytes = l.row_bytes();
  if (!l.tiled) {
    std::uint32_t rows_per_strip = l.height;
    TIFFGetFieldDefaulted(tif, TIFFTAG_ROWSPERSTRIP, &rows_per_strip);
    rows_per_strip = std::clamp<std::uint32_t>(rows_per_strip, 1, l.height);
    for (int p = 0; p < l.planes(); ++p) {
      for (std::uint32_t row = 0; row < l.height; row += rows_per_strip) {
        const std::uint32_t rows = std::min(rows_per_strip, l.height - row);
        unsigned char* dest = raw.data() + static_cast<std::size_t>(p) * l.plane_bytes() +
                              static_cast<std::size_t>(row) * row_bytes;
        const tmsize_t want = static_cast<tmsize_t>(rows * row_bytes);
        const tmsize_t got = TIFFReadEncodedStrip(
            tif, TIFFComputeStrip(tif, row, static_cast<std::uint16_t>(p)), dest, want);
        if (got < want) {
          throw UserError(with_tiff_message("damaged TIFF: strip at row " + std::to_string(row) +
                                            " unreadable"),
                          name);
        }
      }
    }
    return;
  }
  std::uint32_t tile_w = 0, tile_h = 0;
  TIFFGetField(tif, TIFFTAG_TILEWIDTH, &tile_w);
  TIFFGetField(tif, TIFFTAG_TILELENGTH, &tile_h);
  if (tile_w == 0 || tile_h == 0) throw UserError("damaged TIFF: tile size 0", name);
  const std::size_t pixel_bytes = static_cast<std::size_t>(l.samples_per_plane()) * l.bits / 8;
  const std::size_t tile_row_bytes = tile_w * pixel_bytes;
  const tmsize_t tile_bytes = TIFFTileSize(tif);
  if (tile_bytes <= 0 || static_cast<std::size_t>(tile_bytes) < tile_row_bytes * tile_h ||
      (tile_bytes > (1 << 26) && static_cast<std::size_t>(tile_bytes) > l.plane_bytes())) {
    throw UserError("damaged TIFF: tiles of " + std::to_string(tile_w) + "x" +
                        std::to_string(tile_h) + " px for a " + std::to_string(l.width) + "x" +
                        std::to_string(l.height) + " px image",
                    name);
  }
  std::vector<unsigned char> tile(static_cast<std::size_t>(tile_bytes));
  for (int p = 0; p < l.planes(); ++p) {
    for (std::uint32_t ty = 0; ty < l.height; ty += tile_h) {
      for (std::uint32_t tx = 0; tx < l.width; tx += tile_w) {
        if (TIFFReadTile(tif, tile.data(), tx, ty, 0, static_cast<std::uint16_t>(p)) < 0) {
          throw UserError(with_tiff_message("damaged TIFF: tile at (" + std::to_string(tx) + ", " +
                                            std::to_string(ty) + ") unreadable"),
                          name);
        }
        const std::size_t copy = std::min(tile_w, l.width - tx) * pixel_bytes;
        for (std::uint32_t r = 0; r < tile_h && ty + r < l.height; ++r) {
          std::memcpy(raw.data() + static_cast<std::size_t>(p) * l.plane_bytes() +
                          (ty + r) * row_bytes + tx * pixel_bytes,
                      tile.data() + r * tile_row_bytes, copy);
        }
      }
    }
  }
}

// One NaN would spread through every filter and correlation that touches it.
void require_finite(const Image& image, const std::string& name) {
  const auto s = image.samples<float>();
  const auto bad = std::find_if(s.begin(), s.end(), [](float v) { return !std::isfinite(v); });
  if (bad == s.end()) return;
  const auto k =
      static_cast<std::size_t>(bad - s.begin()) / static_cast<std::size_t>(image.channels());
  const auto w = static_cast<std::size_t>(image.width());
  throw UserError("pixel (" + std::to_string(k % w) + ", " + std::to_string(k / w) +
                      ") is not finite: float images must hold finite values",
                  name);
}

PixelType pixel_type_for(const TiffLayout& l, const std::string& name) {
  if (l.format == SAMPLEFORMAT_IEEEFP && l.bits != 32 && l.bits != 64) {
    throw UserError(std::to_string(l.bits) +
                        "-bit floating-point TIFF samples are not supported (32 or 64 are)",
                    name);
  }
  if (l.format != SAMPLEFORMAT_UINT && l.format != SAMPLEFORMAT_INT &&
      l.format != SAMPLEFORMAT_IEEEFP) {
    throw UserError("unsupported TIFF sample format " + std::to_string(l.format), name);
  }
  if (l.format == SAMPLEFORMAT_UINT && (l.bits == 1 || l.bits == 8)) return PixelType::u8;
  if (l.format == SAMPLEFORMAT_UINT && l.bits == 16) return PixelType::u16;
  return PixelType::f32;  // float, signed, or 32/64-bit integer samples: kept by value
}

// Sample s of pixel x in row y of the raw page, as a double.
double raw_sample(const std::vector<unsigned char>& raw, const TiffLayout& l, int x, int y, int s) {
  const int plane = l.planar == PLANARCONFIG_SEPARATE ? s : 0;
  const int index = l.planar == PLANARCONFIG_SEPARATE ? x : x * l.samples + s;
  const unsigned char* row =
      raw.data() + static_cast<std::size_t>(plane) * l.plane_bytes() + y * l.row_bytes();
  if (l.bits == 1) return ((row[index / 8] >> (7 - index % 8)) & 1) ? 255.0 : 0.0;
  const unsigned char* at = row + static_cast<std::size_t>(index) * (l.bits / 8);
  const auto load = [at]<class T>(T) {
    T v;
    std::memcpy(&v, at, sizeof v);
    return static_cast<double>(v);
  };
  if (l.format == SAMPLEFORMAT_IEEEFP) return l.bits == 32 ? load(float{}) : load(double{});
  if (l.format == SAMPLEFORMAT_INT) {
    switch (l.bits) {
      case 8:
        return load(std::int8_t{});
      case 16:
        return load(std::int16_t{});
      case 32:
        return load(std::int32_t{});
      default:
        return load(std::int64_t{});
    }
  }
  switch (l.bits) {
    case 8:
      return load(std::uint8_t{});
    case 16:
      return load(std::uint16_t{});
    case 32:
      return load(std::uint32_t{});
    default:
      return load(std::uint64_t{});
  }
}

template <class T>
void store_samples(const std::vector<unsigned char>& raw, const TiffLayout& l, Image& image) {
  const int channels = image.channels();
  // Min-is-white integer images are turned into the usual min-is-black.
  const bool invert = l.photometric == PHOTOMETRIC_MINISWHITE && image.type() != PixelType::f32;
  const double top = image.type() == PixelType::u16 ? 65535.0 : 255.0;
  for (int y = 0; y < image.height(); ++y) {
    auto row = image.row<T>(y);
    for (int x = 0; x < image.width(); ++x) {
      for (int c = 0; c < channels; ++c) {
        double v = raw_sample(raw, l, x, y, c);
        if (invert) v = top - v;
        // Doubles beyond float's range become ±∞, for require_finite to refuse (a cast is UB).
        if constexpr (std::is_same_v<T, float>) {
          if (std::abs(v) > std::numeric_limits<float>::max()) {
            v = std::copysign(std::numeric_limits<double>::infinity(), v);
          }
        }
        row[static_cast<std::size_t>(x * channels + c)] = static_cast<T>(v);
      }
    }
  }
}

// 8- and 16-bit interleaved gray or RGB, the cameras' own layout: the samples as they are.
bool is_native_layout(const TiffLayout& l) {
  const int channels = l.photometric == PHOTOMETRIC_RGB ? 3 : 1;
  return l.planar == PLANARCONFIG_CONTIG && l.format == SAMPLEFORMAT_UINT &&
         (l.bits == 8 || l.bits == 16) && l.samples == channels &&
         l.photometric != PHOTOMETRIC_MINISWHITE && l.photometric != PHOTOMETRIC_PALETTE;
}

Image expand_palette(TIFF* tif, const std::vector<unsigned char>& raw, const TiffLayout& l,
                     const std::string& name) {
  std::uint16_t *red = nullptr, *green = nullptr, *blue = nullptr;
  if (!TIFFGetField(tif, TIFFTAG_COLORMAP, &red, &green, &blue)) {
    throw UserError("damaged TIFF: palette image without a colour map", name);
  }
  Image image(static_cast<int>(l.width), static_cast<int>(l.height), 3, PixelType::u8);
  for (int y = 0; y < image.height(); ++y) {
    auto row = image.row<std::uint8_t>(y);
    for (int x = 0; x < image.width(); ++x) {
      const unsigned char k = raw[y * l.row_bytes() + static_cast<std::size_t>(x)];
      row[static_cast<std::size_t>(3 * x)] = static_cast<std::uint8_t>(red[k] >> 8);
      row[static_cast<std::size_t>(3 * x + 1)] = static_cast<std::uint8_t>(green[k] >> 8);
      row[static_cast<std::size_t>(3 * x + 2)] = static_cast<std::uint8_t>(blue[k] >> 8);
    }
  }
  return image;
}

Image read_through_rgba(TIFF* tif, const TiffLayout& l, const std::string& name) {
  char why[1024] = "";
  if (!TIFFRGBAImageOK(tif, why)) throw UserError(std::string("unsupported TIFF: ") + why, name);
  std::vector<std::uint32_t> rgba(static_cast<std::size_t>(l.width) * l.height);
  // Stop at a damaged strip: carrying on would repeat the previous strip's rows.
  if (!TIFFReadRGBAImageOriented(tif, l.width, l.height, rgba.data(), ORIENTATION_TOPLEFT, 1)) {
    throw UserError(with_tiff_message("unreadable TIFF"), name);
  }
  Image image(static_cast<int>(l.width), static_cast<int>(l.height), 3, PixelType::u8);
  auto out = image.samples<std::uint8_t>();
  for (std::size_t k = 0; k < rgba.size(); ++k) {
    out[3 * k] = static_cast<std::uint8_t>(TIFFGetR(rgba[k]));
    out[3 * k + 1] = static_cast<std::uint8_t>(TIFFGetG(rgba[k]));
    out[3 * k + 2] = static_cast<std::uint8_t>(TIFFGetB(rgba[k]));
  }
  return image;
}

Image read_current_page(TIFF* tif, const std::string& name) {
  tiff_message.clear();  // a message belongs to this page's calls only
  const TiffLayout l = layout_of(tif, name);
  if (!read_directly(l)) return read_through_rgba(tif, l, name);
  const PixelType type = pixel_type_for(l, name);
  const int channels = l.photometric == PHOTOMETRIC_RGB ? 3 : 1;  // extra samples (alpha) dropped
  Image image(static_cast<int>(l.width), static_cast<int>(l.height), channels, type);
  if (is_native_layout(l)) {  // decoded straight into the image
    const auto bytes = image.bytes();
    read_raw(tif, l, {reinterpret_cast<unsigned char*>(bytes.data()), bytes.size()}, name);
    return image;
  }
  std::vector<unsigned char> raw(l.plane_bytes() * static_cast<std::size_t>(l.planes()));
  read_raw(tif, l, raw, name);
  if (l.photometric == PHOTOMETRIC_PALETTE) return expand_palette(tif, raw, l, name);
  switch (type) {
    case PixelType::u8:
      store_samples<std::uint8_t>(raw, l, image);
      break;
    case PixelType::u16:
      store_samples<std::uint16_t>(raw, l, image);
      break;
    case PixelType::f32:
      store_samples<float>(raw, l, image);
      require_finite(image, name);
      break;
  }
  return image;
}

// An in-memory file for TIFFClientOpen: libtiff seeks back to patch offsets while writing.
struct MemoryFile {
  std::vector<unsigned char> bytes;
  std::size_t at = 0;
};

tmsize_t memory_read(thandle_t h, void* out, tmsize_t n) {
  auto* f = static_cast<MemoryFile*>(h);
  const std::size_t count =
      std::min(static_cast<std::size_t>(n), f->bytes.size() - std::min(f->at, f->bytes.size()));
  if (count > 0) std::memcpy(out, f->bytes.data() + f->at, count);
  f->at += count;
  return static_cast<tmsize_t>(count);
}

tmsize_t memory_write(thandle_t h, void* data, tmsize_t n) {
  auto* f = static_cast<MemoryFile*>(h);
  const std::size_t count = static_cast<std::size_t>(n);
  if (f->at + count > f->bytes.size()) f->bytes.resize(f->at + count);
  std::memcpy(f->bytes.data() + f->at, data, count);
  f->at += count;
  return n;
}

toff_t memory_seek(thandle_t h, toff_t offset, int whence) {
  auto* f = static_cast<MemoryFile*>(h);
  const toff_t base = whence == SEEK_CUR ? f->at : whence == SEEK_END ? f->bytes.size() : 0;
  f->at = static_cast<std::size_t>(base + offset);
  return f->at;
}

int memory_close(thandle_t) {
  return 0;
}
toff_t memory_size(thandle_t h) {
  return static_cast<MemoryFile*>(h)->bytes.size();
}
int memory_map(thandle_t, void**, toff_t*) {
  return 0;
}
void memory_unmap(thandle_t, void*, toff_t) {}

bool write_page(TIFF* tif, const Image& page, TiffCompression compression, int index, int count) {
  const int bits = static_cast<int>(bytes_per_sample(page.type()) * 8);
  TIFFSetField(tif, TIFFTAG_IMAGEWIDTH, static_cast<std::uint32_t>(page.width()));
  TIFFSetField(tif, TIFFTAG_IMAGELENGTH, static_cast<std::uint32_t>(page.height()));
  TIFFSetField(tif, TIFFTAG_BITSPERSAMPLE, bits);
  TIFFSetField(tif, TIFFTAG_SAMPLESPERPIXEL, page.channels());
  TIFFSetField(tif, TIFFTAG_SAMPLEFORMAT,
               page.type() == PixelType::f32 ? SAMPLEFORMAT_IEEEFP : SAMPLEFORMAT_UINT);
  TIFFSetField(tif, TIFFTAG_PHOTOMETRIC,
               page.channels() == 3 ? PHOTOMETRIC_RGB : PHOTOMETRIC_MINISBLACK);
  TIFFSetField(tif, TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG);
  if (compression == TiffCompression::lzw) {
    TIFFSetField(tif, TIFFTAG_COMPRESSION, COMPRESSION_LZW);
    TIFFSetField(tif, TIFFTAG_PREDICTOR,
                 page.type() == PixelType::f32 ? PREDICTOR_FLOATINGPOINT : PREDICTOR_HORIZONTAL);
  } else {
    TIFFSetField(tif, TIFFTAG_COMPRESSION, COMPRESSION_NONE);
  }
  TIFFSetField(tif, TIFFTAG_ROWSPERSTRIP, TIFFDefaultStripSize(tif, 0));
  if (count > 1) {
    TIFFSetField(tif, TIFFTAG_SUBFILETYPE, FILETYPE_PAGE);
    TIFFSetField(tif, TIFFTAG_PAGENUMBER, index, count);
  }
  const std::size_t row_bytes = page.bytes().size() / static_cast<std::size_t>(page.height());
  std::vector<unsigned char> row(row_bytes);  // libtiff may encode the row in place
  for (int y = 0; y < page.height(); ++y) {
    std::memcpy(row.data(), page.bytes().data() + static_cast<std::size_t>(y) * row_bytes,
                row_bytes);
    if (TIFFWriteScanline(tif, row.data(), static_cast<std::uint32_t>(y), 0) < 0) return false;
  }
  return TIFFWriteDirectory(tif) != 0;
}

}  // namespace

std::size_t tiff_page_count(const std::filesystem::path& path) {
  const TiffHandle tif = open_for_reading(path);
  // Each page's directory is read, not only the links between them (TIFFNumberOfDirectories):
  // a damaged page must be an error here, not the end of a shorter sequence.
  std::size_t pages = 1;
  while (!TIFFLastDirectory(tif.get())) {
    if (!TIFFReadDirectory(tif.get())) {
      throw UserError(
          with_tiff_message("damaged TIFF: page " + std::to_string(pages) + " unreadable"),
          path.string());
    }
    ++pages;
  }
  return pages;
}

Image read_tiff_page(const std::filesystem::path& path, int page) {
  const TiffHandle tif = open_for_reading(path);
  if (!TIFFSetDirectory(tif.get(), static_cast<tdir_t>(page))) {
    throw UserError(with_tiff_message("TIFF has no page " + std::to_string(page)), path.string());
  }
  return read_current_page(tif.get(), path.string());
}

std::vector<Image> read_tiff_pages(const std::filesystem::path& path) {
  const TiffHandle tif = open_for_reading(path);
  std::vector<Image> pages{read_current_page(tif.get(), path.string())};
  while (!TIFFLastDirectory(tif.get())) {
    // A damaged later directory is an error, not the end of the file.
    if (!TIFFReadDirectory(tif.get())) {
      throw UserError(
          with_tiff_message("damaged TIFF: page " + std::to_string(pages.size()) + " unreadable"),
          path.string());
    }
    pages.push_back(read_current_page(tif.get(), path.string()));
  }
  return pages;
}

std::vector<unsigned char> encode_tiff(std::span<const Image> pages, TiffCompression compression,
                                       const std::string& name) {
  install_tiff_handlers();
  double total = 0;
  for (const Image& page : pages) {
    if (page.empty()) throw UserError("refusing to write an empty page", name);
    total += static_cast<double>(page.bytes().size());
  }
  // Classic TIFF addresses 4 GiB; BigTIFF only when the pages need it (fewer readers know it).
  const char* mode = total > 3.5e9 ? "w8" : "w";
  MemoryFile file;
  TiffHandle tif(TIFFClientOpen(name.c_str(), mode, &file, memory_read, memory_write, memory_seek,
                                memory_close, memory_size, memory_map, memory_unmap));
  if (!tif) throw UserError(with_tiff_message("cannot encode TIFF"), name);
  for (std::size_t p = 0; p < pages.size(); ++p) {
    if (!write_page(tif.get(), pages[p], compression, static_cast<int>(p),
                    static_cast<int>(pages.size()))) {
      throw UserError(with_tiff_message("cannot encode TIFF"), name);
    }
  }
  tif.reset();  // flushes the last directory
  return std::move(file.bytes);
}

}  // namespace chutelab::codecs
