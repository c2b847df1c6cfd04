// Windows BMP by hand (no Debian library for it): uncompressed 1/4/8-bit palette, 24-bit and
// 32-bit images with a BITMAPINFOHEADER or later header; written as 8-bit gray with a gray
// palette or as 24-bit RGB. Rows are padded to 4 bytes and stored bottom-up unless the height
// is negative.

#include <algorithm>
#include <cstdint>

#include "image_codecs.hpp"

namespace chutelab::codecs {
namespace {

std::uint32_t le32(std::span<const unsigned char> b, std::size_t at) {
  return std::uint32_t{b[at]} | std::uint32_t{b[at + 1]} << 8 | std::uint32_t{b[at + 2]} << 16 |
         std::uint32_t{b[at + 3]} << 24;
}
std::uint16_t le16(std::span<const unsigned char> b, std::size_t at) {
  return static_cast<std::uint16_t>(b[at] | b[at + 1] << 8);
}

void put32(std::vector<unsigned char>& out, std::uint32_t v) {
  for (int k = 0; k < 4; ++k) out.push_back(static_cast<unsigned char>(v >> (8 * k)));
}
void put16(std::vector<unsigned char>& out, std::uint16_t v) {
  out.push_back(static_cast<unsigned char>(v));
  out.push_back(static_cast<unsigned char>(v >> 8));
}

constexpr std::uint32_t kUncompressed = 0, kBitfields = 3;

struct BmpHeader {
  std::uint32_t data_at = 0, header_size = 0, compression = 0, colours = 0;
  std::int32_t width = 0, height = 0;
  std::uint16_t bits = 0;
};

BmpHeader read_bmp_header(std::span<const unsigned char> b, const std::string& name) {
  if (b.size() < 54 || b[0] != 'B' || b[1] != 'M') {
    throw UserError("not a BMP file (no BM signature)", name);
  }
  BmpHeader h;
  h.data_at = le32(b, 10);
  h.header_size = le32(b, 14);
  if (h.header_size < 40) throw UserError("unsupported BMP: OS/2 header", name);
  h.width = static_cast<std::int32_t>(le32(b, 18));
  h.height = static_cast<std::int32_t>(le32(b, 22));
  h.bits = le16(b, 28);
  h.compression = le32(b, 30);
  h.colours = le32(b, 46);
  if (h.width <= 0 || h.height == 0 || h.width > 1 << 20 || h.height > 1 << 20 ||
      h.height < -(1 << 20)) {
    throw UserError(
        "damaged BMP: image size " + std::to_string(h.width) + "x" + std::to_string(h.height),
        name);
  }
  const bool bits_ok = h.bits == 1 || h.bits == 4 || h.bits == 8 || h.bits == 24 || h.bits == 32;
  const bool plain =
      h.compression == kUncompressed ||
      (h.compression == kBitfields && h.bits == 32 && b.size() >= 66 && le32(b, 54) == 0x00ff0000 &&
       le32(b, 58) == 0x0000ff00 && le32(b, 62) == 0x000000ff);
  if (!bits_ok || !plain) {
    throw UserError("unsupported BMP: " + std::to_string(h.bits) + " bits per pixel, compression " +
                        std::to_string(h.compression),
                    name);
  }
  return h;
}

}  // namespace

Image decode_bmp(std::span<const unsigned char> b, const std::string& name) {
  const BmpHeader h = read_bmp_header(b, name);
  const int width = h.width, height = std::abs(h.height);
  const std::size_t stride = (static_cast<std::size_t>(width) * h.bits + 31) / 32 * 4;
  const std::uint64_t header_end = 14 + std::uint64_t{h.header_size};
  if (h.data_at < header_end) throw UserError("damaged BMP: pixel data inside the header", name);
  if (h.data_at > b.size() || stride * static_cast<std::size_t>(height) > b.size() - h.data_at) {
    throw UserError("damaged BMP: truncated", name);
  }
  // The palette (BGRX entries after the header); gray when every entry is.
  std::vector<std::uint32_t> palette;
  bool gray = h.bits <= 8;
  if (h.bits <= 8) {
    const std::size_t entries = h.colours ? h.colours : std::size_t{1} << h.bits;
    const std::uint64_t at = header_end;
    if (entries > 256 || at + 4 * entries > h.data_at) {
      throw UserError("damaged BMP: palette", name);
    }
    for (std::size_t k = 0; k < entries; ++k) {
      palette.push_back(le32(b, at + 4 * k));
      const unsigned char blue = b[at + 4 * k], green = b[at + 4 * k + 1], red = b[at + 4 * k + 2];
      gray = gray && blue == green && green == red;
    }
  }
  Image image(width, height, gray ? 1 : 3, PixelType::u8);
  for (int y = 0; y < height; ++y) {
    const int file_row = h.height > 0 ? height - 1 - y : y;
    const unsigned char* row = b.data() + h.data_at + static_cast<std::size_t>(file_row) * stride;
    auto out = image.row<std::uint8_t>(y);
    for (int x = 0; x < width; ++x) {
      std::uint32_t bgr = 0;
      if (h.bits <= 8) {
        const int per_byte = 8 / h.bits;
        const int shift = 8 - h.bits * (x % per_byte + 1);
        const std::size_t k = (row[x / per_byte] >> shift) & ((1u << h.bits) - 1);
        if (k >= palette.size())
          throw UserError("damaged BMP: colour index past the palette", name);
        bgr = palette[k];
      } else {
        const unsigned char* p = row + static_cast<std::size_t>(x) * (h.bits / 8);
        bgr = std::uint32_t{p[0]} | std::uint32_t{p[1]} << 8 | std::uint32_t{p[2]} << 16;
      }
      if (gray) {
        out[static_cast<std::size_t>(x)] = static_cast<std::uint8_t>(bgr & 0xff);
      } else {
        out[static_cast<std::size_t>(3 * x)] = static_cast<std::uint8_t>(bgr >> 16);
        out[static_cast<std::size_t>(3 * x + 1)] = static_cast<std::uint8_t>(bgr >> 8);
        out[static_cast<std::size_t>(3 * x + 2)] = static_cast<std::uint8_t>(bgr);
      }
    }
  }
  return image;
}

std::vector<unsigned char> encode_bmp(const Image& image, const std::string& name) {
  if (image.type() != PixelType::u8) {
    throw UserError("BMP holds 8-bit samples; write 16-bit or float images as .png or .tif", name);
  }
  const bool gray = image.channels() == 1;
  const int bits = gray ? 8 : 24;
  const std::size_t stride = (static_cast<std::size_t>(image.width()) * bits + 31) / 32 * 4;
  const std::uint32_t palette_bytes = gray ? 256 * 4 : 0;
  const std::uint32_t data_at = 54 + palette_bytes;
  const std::size_t data_bytes = stride * static_cast<std::size_t>(image.height());
  std::vector<unsigned char> out;
  out.reserve(data_at + data_bytes);
  out.push_back('B');
  out.push_back('M');
  put32(out, static_cast<std::uint32_t>(data_at + data_bytes));
  put32(out, 0);
  put32(out, data_at);
  put32(out, 40);
  put32(out, static_cast<std::uint32_t>(image.width()));
  put32(out, static_cast<std::uint32_t>(image.height()));  // bottom-up, the common order
  put16(out, 1);
  put16(out, static_cast<std::uint16_t>(bits));
  put32(out, kUncompressed);
  put32(out, static_cast<std::uint32_t>(data_bytes));
  put32(out, 2835);  // 72 dpi
  put32(out, 2835);
  put32(out, gray ? 256 : 0);
  put32(out, 0);
  for (std::uint32_t k = 0; gray && k < 256; ++k) put32(out, k | k << 8 | k << 16);
  for (int y = image.height() - 1; y >= 0; --y) {
    const auto row = image.row<std::uint8_t>(y);
    const std::size_t start = out.size();
    for (int x = 0; x < image.width(); ++x) {
      if (gray) {
        out.push_back(row[static_cast<std::size_t>(x)]);
      } else {  // BGR
        out.push_back(row[static_cast<std::size_t>(3 * x + 2)]);
        out.push_back(row[static_cast<std::size_t>(3 * x + 1)]);
        out.push_back(row[static_cast<std::size_t>(3 * x)]);
      }
    }
    out.resize(start + stride, 0);
  }
  return out;
}

}  // namespace chutelab::codecs
