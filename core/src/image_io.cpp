#include "chutelab/core/image_io.hpp"

#include <glob.h>

#include <libdeflate.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <new>

#include "chutelab/core/atomic_file.hpp"
#include "image_codecs.hpp"

namespace chutelab {
namespace {

std::string lower_extension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

bool is_image_extension(const std::string& ext) {
  return ext == ".png" || ext == ".tif" || ext == ".tiff" || ext == ".bmp" || ext == ".jpg" ||
         ext == ".jpeg";
}

bool has_tiff_extension(const std::filesystem::path& path) {
  const auto ext = lower_extension(path);
  return ext == ".tif" || ext == ".tiff";
}

void require_readable_file(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw UserError("no such file", path.string());
  if (!std::filesystem::is_regular_file(path, ec)) throw UserError("not a file", path.string());
}

std::vector<unsigned char> file_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw UserError("cannot open for reading", path.string());
  std::vector<unsigned char> bytes(
      static_cast<std::size_t>(std::max<std::streamoff>(0, in.tellg())));
  in.seekg(0);
  in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  if (!in) throw UserError("cannot read the file", path.string());
  return bytes;
}

enum class ImageFormat { png, tiff, jpeg, bmp, unknown };

// By the file's first bytes, so a file whose extension lies is still read.
ImageFormat format_of(const std::filesystem::path& path) {
  unsigned char m[4] = {};
  std::ifstream in(path, std::ios::binary);
  in.read(reinterpret_cast<char*>(m), 4);
  if (in.gcount() < 4) return ImageFormat::unknown;
  if (m[0] == 0x89 && m[1] == 'P' && m[2] == 'N' && m[3] == 'G') return ImageFormat::png;
  if ((m[0] == 'I' && m[1] == 'I' && (m[2] == 42 || m[2] == 43) && m[3] == 0) ||
      (m[0] == 'M' && m[1] == 'M' && m[2] == 0 && (m[3] == 42 || m[3] == 43))) {
    return ImageFormat::tiff;
  }
  if (m[0] == 0xff && m[1] == 0xd8 && m[2] == 0xff) return ImageFormat::jpeg;
  if (m[0] == 'B' && m[1] == 'M') return ImageFormat::bmp;
  return ImageFormat::unknown;
}

// A file none of the formats recognise, described by what its extension promised.
[[noreturn]] void throw_unrecognised(const std::filesystem::path& path) {
  const std::string ext = lower_extension(path);
  const std::string what = ext == ".png"                     ? "PNG"
                           : ext == ".tif" || ext == ".tiff" ? "TIFF"
                           : ext == ".jpg" || ext == ".jpeg" ? "JPEG"
                           : ext == ".bmp"                   ? "BMP"
                                                             : "";
  if (what.empty()) throw UserError("not an image file (PNG, TIFF, JPEG or BMP)", path.string());
  throw UserError("not a " + what + " file (no " + what + " signature)", path.string());
}

// 'IDAT', or its bytes in hex where they are not letters (a damaged type must not break the line).
std::string chunk_name(const unsigned char* type) {
  if (std::all_of(type, type + 4, [](unsigned char c) { return std::isalpha(c) != 0; })) {
    return "'" + std::string(type, type + 4) + "'";
  }
  char hex[16];
  std::snprintf(hex, sizeof hex, "0x%02x%02x%02x%02x", type[0], type[1], type[2], type[3]);
  return hex;
}

// libpng stops at the first damaged chunk with a terse message. The chunks of a PNG are checked
// here first (lengths, CRCs, IEND), so that a damaged file gets an error that says where.
std::vector<unsigned char> checked_png_bytes(const std::filesystem::path& path) {
  std::vector<unsigned char> bytes = file_bytes(path);
  static constexpr unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (bytes.size() < 8 || !std::equal(kSignature, kSignature + 8, bytes.begin())) {
    throw UserError("damaged PNG: truncated or altered signature", path.string());
  }
  std::size_t at = 8;
  while (true) {
    if (bytes.size() - at < 12) throw UserError("damaged PNG: truncated", path.string());
    const std::uint32_t length = codecs::big_endian32(&bytes[at]);
    if (length > bytes.size() - at - 12) throw UserError("damaged PNG: truncated", path.string());
    const unsigned char* type = &bytes[at + 4];
    const std::uint32_t crc = libdeflate_crc32(0, type, 4 + length);
    const unsigned char* stored = type + 4 + length;
    const std::uint32_t expected = codecs::big_endian32(stored);
    if (crc != expected) {
      throw UserError("damaged PNG: checksum of chunk " + chunk_name(type) + " at byte " +
                          std::to_string(at) + " does not match",
                      path.string());
    }
    if (std::equal(type, type + 4, "IEND")) return bytes;
    at += 12 + length;
  }
}

Image decode_page(const std::filesystem::path& path, int page) {
  const std::string name = path.string();
  switch (format_of(path)) {
    case ImageFormat::png:
      return codecs::decode_png(checked_png_bytes(path), name);
    case ImageFormat::tiff:
      return codecs::read_tiff_page(path, page);
    case ImageFormat::jpeg:
      return codecs::decode_jpeg(file_bytes(path), name);
    case ImageFormat::bmp:
      return codecs::decode_bmp(file_bytes(path), name);
    case ImageFormat::unknown:
      break;
  }
  throw_unrecognised(path);
}

// The codecs cap sizes, but the machine may have less memory than the cap.
template <class F>
auto out_of_memory_is_a_user_error(const std::filesystem::path& path, F&& decode) {
  try {
    return decode();
  } catch (const std::bad_alloc&) {
    throw UserError("image too large to decode (out of memory)", path.string());
  }
}

Image read_page(const std::filesystem::path& path, int page) {
  require_readable_file(path);
  return out_of_memory_is_a_user_error(path, [&] { return decode_page(path, page); });
}

std::size_t page_count(const std::filesystem::path& path) {
  require_readable_file(path);
  return format_of(path) == ImageFormat::tiff ? codecs::tiff_page_count(path) : 1;
}

std::vector<unsigned char> encode(const Image& image, const std::string& ext,
                                  const std::string& name) {
  if (ext == ".png") return codecs::encode_png(image, name);
  if (ext == ".tif" || ext == ".tiff") {
    return codecs::encode_tiff({&image, 1}, TiffCompression::none, name);
  }
  if (ext == ".jpg" || ext == ".jpeg") return codecs::encode_jpeg(image, name);
  return codecs::encode_bmp(image, name);
}

void write_encoded(const std::filesystem::path& path, const std::vector<unsigned char>& bytes) {
  write_bytes_atomically(path, {reinterpret_cast<const char*>(bytes.data()), bytes.size()});
}

}  // namespace

Image read_image(const std::filesystem::path& path) {
  return read_page(path, 0);
}

std::vector<Image> read_image_pages(const std::filesystem::path& path) {
  require_readable_file(path);
  if (format_of(path) == ImageFormat::tiff) {
    return out_of_memory_is_a_user_error(path, [&] { return codecs::read_tiff_pages(path); });
  }
  return {read_image(path)};
}

std::vector<unsigned char> encode_png(const Image& image, const std::string& name) {
  return codecs::encode_png(image, name);
}

void write_image(const std::filesystem::path& path, const Image& image) {
  const std::string ext = lower_extension(path);
  if (!is_image_extension(ext)) {
    throw UserError("unknown image extension '" + ext + "', expected .png, .tif, .bmp or .jpg",
                    path.string());
  }
  if (image.empty()) throw UserError("refusing to write an empty image", path.string());
  write_encoded(path, encode(image, ext, path.string()));
}

void write_tiff_pages(const std::filesystem::path& path, const std::vector<Image>& pages,
                      TiffCompression compression) {
  if (!has_tiff_extension(path)) {
    throw UserError("multi-page images must be .tif or .tiff", path.string());
  }
  if (pages.empty()) throw UserError("no pages to write", path.string());
  write_encoded(path, codecs::encode_tiff(pages, compression, path.string()));
}

bool natural_less(const std::string& a, const std::string& b) {
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    const bool da = std::isdigit(static_cast<unsigned char>(a[i])) != 0;
    const bool db = std::isdigit(static_cast<unsigned char>(b[j])) != 0;
    if (da && db) {
      std::size_t ie = i, je = j;
      while (ie < a.size() && std::isdigit(static_cast<unsigned char>(a[ie]))) ++ie;
      while (je < b.size() && std::isdigit(static_cast<unsigned char>(b[je]))) ++je;
      // Compare values without overflow: strip leading zeros, then by length, then by digits.
      std::size_t is = i, js = j;
      while (is + 1 < ie && a[is] == '0') ++is;
      while (js + 1 < je && b[js] == '0') ++js;
      if (ie - is != je - js) return ie - is < je - js;
      const int c = a.compare(is, ie - is, b, js, je - js);
      if (c != 0) return c < 0;
      if (ie - i != je - j) return ie - i < je - j;  // "01" before "001" only as a tie-break
      i = ie;
      j = je;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i;
      ++j;
    }
  }
  return a.size() - i < b.size() - j;
}

ImageSequence ImageSequence::open(const std::string& spec) {
  ImageSequence seq;
  seq.spec_ = spec;
  std::vector<std::string> files;
  std::error_code ec;
  const std::filesystem::path as_path(spec);
  if (std::filesystem::is_directory(as_path, ec)) {
    for (const auto& entry : std::filesystem::directory_iterator(as_path, ec)) {
      if (entry.is_regular_file() && is_image_extension(lower_extension(entry.path()))) {
        files.push_back(entry.path().string());
      }
    }
    if (files.empty()) throw UserError("directory holds no image files", spec);
  } else if (spec.find_first_of("*?[") != std::string::npos) {
    glob_t g{};
    const int rc = ::glob(spec.c_str(), 0, nullptr, &g);
    if (rc == 0) {
      for (std::size_t k = 0; k < g.gl_pathc; ++k) files.emplace_back(g.gl_pathv[k]);
    }
    globfree(&g);
    if (files.empty()) throw UserError("no files match the pattern", spec);
  } else {
    require_readable_file(as_path);
    files.push_back(spec);
  }
  std::sort(files.begin(), files.end(), natural_less);
  for (const auto& f : files) {
    const std::size_t pages = page_count(f);
    if (pages == 0) throw UserError("unreadable or empty image", f);
    for (std::size_t p = 0; p < pages; ++p) seq.frames_.push_back({f, static_cast<int>(p)});
  }
  const Image first = read_page(seq.frames_.front().path, 0);
  seq.width_ = first.width();
  seq.height_ = first.height();
  seq.channels_ = first.channels();
  seq.type_ = first.type();
  return seq;
}

std::string ImageSequence::frame_name(std::size_t index) const {
  const Frame& f = frames_.at(index);
  if (has_tiff_extension(f.path) &&
      (f.page > 0 || (index + 1 < frames_.size() && frames_[index + 1].path == f.path))) {
    return f.path.string() + "[" + std::to_string(f.page) + "]";
  }
  return f.path.string();
}

Image ImageSequence::read(std::size_t index) const {
  CHUTELAB_ASSERT(index < frames_.size());
  Image image = read_page(frames_[index].path, frames_[index].page);
  if (image.width() != width_ || image.height() != height_) {
    throw UserError("image is " + std::to_string(image.width()) + "x" +
                        std::to_string(image.height()) + " px but the sequence's first frame is " +
                        std::to_string(width_) + "x" + std::to_string(height_),
                    frame_name(index));
  }
  if (image.channels() != channels_ || image.type() != type_) {
    throw UserError("image type differs from the sequence's first frame", frame_name(index));
  }
  return image;
}

}  // namespace chutelab
