#include "chutelab/core/image_io.hpp"

#include <glob.h>

#include <zlib.h>

#include <algorithm>
#include <cctype>
#include <cstring>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "chutelab/core/atomic_file.hpp"

namespace chutelab {
namespace {

// OpenCV prints its own warnings for unreadable files; we report those as one-line UserErrors.
void quiet_opencv() {
  static const bool once = [] {
    cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
    return true;
  }();
  (void)once;
}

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

bool is_tiff(const std::filesystem::path& path) {
  const auto ext = lower_extension(path);
  return ext == ".tif" || ext == ".tiff";
}

Image image_from_mat(const cv::Mat& input, const std::string& name) {
  if (input.empty()) throw UserError("empty image", name);
  cv::Mat mat = input;
  if (mat.channels() == 4) {
    cv::cvtColor(mat, mat, cv::COLOR_BGRA2BGR);
  } else if (mat.channels() != 1 && mat.channels() != 3) {
    throw UserError("unsupported number of channels " + std::to_string(mat.channels()), name);
  }
  PixelType type{};
  switch (mat.depth()) {
    case CV_8U:
      type = PixelType::u8;
      break;
    case CV_16U:
      type = PixelType::u16;
      break;
    case CV_32F:
      type = PixelType::f32;
      break;
    default:  // signed or 64-bit samples: keep their values as float
      mat.convertTo(mat, CV_MAKETYPE(CV_32F, mat.channels()));
      type = PixelType::f32;
  }
  if (type == PixelType::f32) {
    // One NaN would spread through every filter and correlation that touches it.
    cv::Point at;
    if (!cv::checkRange(mat, true, &at)) {
      throw UserError("pixel (" + std::to_string(at.x) + ", " + std::to_string(at.y) +
                          ") is not finite: float images must hold finite values",
                      name);
    }
  }
  if (mat.channels() == 3) cv::cvtColor(mat, mat, cv::COLOR_BGR2RGB);
  Image image(mat.cols, mat.rows, mat.channels(), type);
  const std::size_t row_bytes = static_cast<std::size_t>(mat.cols) * mat.elemSize();
  auto bytes = image.bytes();
  for (int y = 0; y < mat.rows; ++y) {
    std::memcpy(bytes.data() + static_cast<std::size_t>(y) * row_bytes, mat.ptr(y), row_bytes);
  }
  return image;
}

int cv_type_of(const Image& image) {
  const int depth = image.type() == PixelType::u8    ? CV_8U
                    : image.type() == PixelType::u16 ? CV_16U
                                                     : CV_32F;
  return CV_MAKETYPE(depth, image.channels());
}

// A BGR cv::Mat owning a copy of the image, ready for OpenCV's encoders.
cv::Mat mat_from_image(const Image& image) {
  cv::Mat mat(image.height(), image.width(), cv_type_of(image));
  const std::size_t row_bytes = static_cast<std::size_t>(mat.cols) * mat.elemSize();
  const auto bytes = image.bytes();
  for (int y = 0; y < mat.rows; ++y) {
    std::memcpy(mat.ptr(y), bytes.data() + static_cast<std::size_t>(y) * row_bytes, row_bytes);
  }
  if (image.channels() == 3) cv::cvtColor(mat, mat, cv::COLOR_RGB2BGR);
  return mat;
}

void require_readable_file(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw UserError("no such file", path.string());
  if (!std::filesystem::is_regular_file(path, ec)) throw UserError("not a file", path.string());
}

// libpng, under OpenCV, prints its own "libpng error: ..." on stderr before OpenCV gives up on
// a damaged file. The chunks of a PNG are checked here first (lengths, CRCs, IEND), so that a
// damaged file becomes our one-line error and libpng only ever sees whole files.
// The file's bytes, decoded from memory by the caller: a PNG is read once.
std::vector<unsigned char> checked_png_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  std::vector<unsigned char> bytes(
      static_cast<std::size_t>(std::max<std::streamoff>(0, in.tellg())));
  in.seekg(0);
  in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  static constexpr unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (bytes.size() < 8 || !std::equal(kSignature, kSignature + 8, bytes.begin())) {
    throw UserError("not a PNG file (no PNG signature)", path.string());
  }
  std::size_t at = 8;
  while (true) {
    if (bytes.size() - at < 12) throw UserError("damaged PNG: truncated", path.string());
    const std::uint32_t length = (std::uint32_t{bytes[at]} << 24) |
                                 (std::uint32_t{bytes[at + 1]} << 16) |
                                 (std::uint32_t{bytes[at + 2]} << 8) | bytes[at + 3];
    if (length > bytes.size() - at - 12) throw UserError("damaged PNG: truncated", path.string());
    const unsigned char* type = &bytes[at + 4];
    const uLong crc = crc32(crc32(0L, Z_NULL, 0), type, 4 + length);
    const unsigned char* stored = type + 4 + length;
    const uLong expected = (uLong{stored[0]} << 24) | (uLong{stored[1]} << 16) |
                           (uLong{stored[2]} << 8) | uLong{stored[3]};
    if (crc != expected) {
      throw UserError("damaged PNG: checksum of chunk '" + std::string(type, type + 4) +
                          "' at byte " + std::to_string(at) + " does not match",
                      path.string());
    }
    if (std::equal(type, type + 4, "IEND")) return bytes;
    at += 12 + length;
  }
}

Image read_page(const std::filesystem::path& path, int page) {
  quiet_opencv();
  require_readable_file(path);
  const bool png = lower_extension(path) == ".png";
  cv::Mat mat;
  try {
    if (png) {
      mat = cv::imdecode(checked_png_bytes(path), cv::IMREAD_UNCHANGED);
    } else if (page == 0) {
      mat = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
    } else {
      std::vector<cv::Mat> mats;
      if (cv::imreadmulti(path.string(), mats, page, 1, cv::IMREAD_UNCHANGED) && !mats.empty()) {
        mat = mats.front();
      }
    }
  } catch (const cv::Exception& e) {
    throw UserError("unreadable image: " + std::string(e.err), path.string());
  }
  if (mat.empty()) throw UserError("unreadable or empty image", path.string());
  return image_from_mat(mat, path.string());
}

std::size_t page_count(const std::filesystem::path& path) {
  if (!is_tiff(path)) return 1;
  quiet_opencv();
  try {
    return cv::imcount(path.string(), cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception&) {
    throw UserError("unreadable TIFF", path.string());
  }
}

}  // namespace

Image read_image(const std::filesystem::path& path) {
  return read_page(path, 0);
}

std::vector<Image> read_image_pages(const std::filesystem::path& path) {
  quiet_opencv();
  require_readable_file(path);
  if (!is_tiff(path)) return {read_image(path)};
  std::vector<cv::Mat> mats;
  bool ok = false;
  try {
    ok = cv::imreadmulti(path.string(), mats, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    throw UserError("unreadable TIFF: " + std::string(e.err), path.string());
  }
  if (!ok || mats.empty()) throw UserError("unreadable or empty TIFF", path.string());
  std::vector<Image> pages;
  pages.reserve(mats.size());
  for (const auto& m : mats) pages.push_back(image_from_mat(m, path.string()));
  return pages;
}

void write_image(const std::filesystem::path& path, const Image& image) {
  quiet_opencv();
  const std::string ext = lower_extension(path);
  if (!is_image_extension(ext)) {
    throw UserError("unknown image extension '" + ext + "', expected .png, .tif, .bmp or .jpg",
                    path.string());
  }
  if (image.empty()) throw UserError("refusing to write an empty image", path.string());
  std::vector<unsigned char> buffer;
  try {
    if (!cv::imencode(ext, mat_from_image(image), buffer)) {
      throw UserError("cannot encode image as " + ext, path.string());
    }
  } catch (const cv::Exception& e) {
    throw UserError("cannot encode image as " + ext + ": " + e.err, path.string());
  }
  write_bytes_atomically(path, {reinterpret_cast<const char*>(buffer.data()), buffer.size()});
}

void write_tiff_pages(const std::filesystem::path& path, const std::vector<Image>& pages) {
  quiet_opencv();
  if (!is_tiff(path)) throw UserError("multi-page images must be .tif or .tiff", path.string());
  if (pages.empty()) throw UserError("no pages to write", path.string());
  std::vector<cv::Mat> mats;
  for (const auto& page : pages) mats.push_back(mat_from_image(page));
  // imwritemulti has no in-memory variant: write to a temporary TIFF name, then rename.
  std::filesystem::path tmp = path;
  tmp.replace_extension(".tmp" + path.extension().string());
  bool ok = false;
  try {
    ok = cv::imwritemulti(tmp.string(), mats);
  } catch (const cv::Exception& e) {
    ok = false;
  }
  if (!ok) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw UserError("cannot write multi-page TIFF", path.string());
  }
  rename_into_place(tmp, path);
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
  if (is_tiff(f.path) &&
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
