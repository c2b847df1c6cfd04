#include "chutelab/core/image_io.hpp"

#include <gtest/gtest.h>
#include <jpeglib.h>
#include <png.h>
#include <tiffio.h>
#include <zlib.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <random>

#include "../../core/src/image_codecs.hpp"
#include "test_dir.hpp"

namespace chutelab {
namespace {

using chutelab::testing::TempDir;

// A pattern that uses the full range of the type, so truncation to 8 bits would show.
cv::Mat gray_pattern(int type, int w, int h, int seed) {
  cv::Mat m(h, w, type);
  const double top = type == CV_16U ? 65535.0 : 255.0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const double value = std::fmod((x * 31 + y * 17 + seed * 101) * 97.0, top + 1);
      if (type == CV_16U) {
        m.at<std::uint16_t>(y, x) = static_cast<std::uint16_t>(value);
      } else {
        m.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(value);
      }
    }
  }
  return m;
}

template <class T>
void expect_same_pixels(const cv::Mat& expected, const Image& actual) {
  ASSERT_EQ(actual.width(), expected.cols);
  ASSERT_EQ(actual.height(), expected.rows);
  ASSERT_EQ(actual.channels(), 1);
  for (int y = 0; y < expected.rows; ++y) {
    for (int x = 0; x < expected.cols; ++x) {
      ASSERT_EQ(actual.at<T>(x, y), expected.at<T>(y, x)) << "pixel " << x << "," << y;
    }
  }
}

struct FormatCase {
  const char* extension;
  int cv_type;
};

class GrayRoundTrip : public ::testing::TestWithParam<FormatCase> {};

TEST_P(GrayRoundTrip, OpenCvWrittenFileReadsBackPixelForPixel) {
  TempDir dir;
  const auto [ext, type] = GetParam();
  const cv::Mat mat = gray_pattern(type, 37, 23, 1);
  const auto path = dir / (std::string("img") + ext);
  ASSERT_TRUE(cv::imwrite(path.string(), mat));
  const Image image = read_image(path);
  if (type == CV_16U) {
    EXPECT_EQ(image.type(), PixelType::u16);
    expect_same_pixels<std::uint16_t>(mat, image);
  } else {
    EXPECT_EQ(image.type(), PixelType::u8);
    expect_same_pixels<std::uint8_t>(mat, image);
  }
}

TEST_P(GrayRoundTrip, OurWrittenFileReadsBackInOpenCv) {
  TempDir dir;
  const auto [ext, type] = GetParam();
  const cv::Mat mat = gray_pattern(type, 19, 11, 2);
  const auto first = dir / (std::string("a") + ext);
  ASSERT_TRUE(cv::imwrite(first.string(), mat));
  const auto second = dir / (std::string("b") + ext);
  write_image(second, read_image(first));
  const cv::Mat back = cv::imread(second.string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(back.type(), mat.type());
  EXPECT_EQ(cv::norm(back, mat, cv::NORM_INF), 0.0);
  EXPECT_FALSE(std::filesystem::exists(dir / (std::string("b") + ext + ".tmp")));
}

INSTANTIATE_TEST_SUITE_P(Formats, GrayRoundTrip,
                         ::testing::Values(FormatCase{".png", CV_8U}, FormatCase{".png", CV_16U},
                                           FormatCase{".tif", CV_8U}, FormatCase{".tif", CV_16U},
                                           FormatCase{".bmp", CV_8U}),
                         [](const ::testing::TestParamInfo<FormatCase>& info) {
                           return std::string(info.param.extension + 1) +
                                  (info.param.cv_type == CV_16U ? "16" : "8");
                         });

TEST(ImageIo, ColourIsStoredAsRgb) {
  TempDir dir;
  cv::Mat bgr(4, 5, CV_8UC3, cv::Scalar(10, 20, 30));  // OpenCV order: blue, green, red
  const auto path = dir / "c.png";
  ASSERT_TRUE(cv::imwrite(path.string(), bgr));
  const Image image = read_image(path);
  ASSERT_EQ(image.channels(), 3);
  EXPECT_EQ(image.at<std::uint8_t>(2, 1, 0), 30);  // red
  EXPECT_EQ(image.at<std::uint8_t>(2, 1, 1), 20);
  EXPECT_EQ(image.at<std::uint8_t>(2, 1, 2), 10);  // blue
  const Image gray = to_gray_f32(image);
  EXPECT_NEAR(gray.at<float>(2, 1), 0.299f * 30 + 0.587f * 20 + 0.114f * 10, 1e-4);
}

TEST(ImageIo, JpegIsReadable) {
  TempDir dir;
  const cv::Mat mat(16, 16, CV_8U, cv::Scalar(128));
  const auto path = dir / "flat.jpg";
  ASSERT_TRUE(cv::imwrite(path.string(), mat));
  const Image image = read_image(path);
  EXPECT_NEAR(image.at<std::uint8_t>(8, 8), 128, 2);  // lossy, but a flat image stays flat
}

// Our encoders, checked by OpenCV's decoders: every pixel, colour order included.
TEST(ImageIo, OurColourAnd16BitFilesReadBackInOpenCv) {
  TempDir dir;
  struct Case {
    const char* name;
    PixelType type;
  };
  for (const Case c : {Case{"rgb8.png", PixelType::u8}, Case{"rgb16.png", PixelType::u16},
                       Case{"rgb8.tif", PixelType::u8}, Case{"rgb16.tif", PixelType::u16},
                       Case{"rgb8.bmp", PixelType::u8}}) {
    Image image(13, 7, 3, PixelType::u8);
    if (c.type == PixelType::u16) image = Image(13, 7, 3, PixelType::u16);
    for (int y = 0; y < 7; ++y) {
      for (int x = 0; x < 13; ++x) {
        for (int ch = 0; ch < 3; ++ch) {
          const int v = (x * 37 + y * 101 + ch * 59) * 211;
          if (c.type == PixelType::u16) {
            image.at<std::uint16_t>(x, y, ch) = static_cast<std::uint16_t>(v % 65536);
          } else {
            image.at<std::uint8_t>(x, y, ch) = static_cast<std::uint8_t>(v % 256);
          }
        }
      }
    }
    write_image(dir / c.name, image);
    const cv::Mat back = cv::imread((dir / c.name).string(), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(back.channels(), 3) << c.name;
    ASSERT_EQ(back.depth(), c.type == PixelType::u16 ? CV_16U : CV_8U) << c.name;
    for (int y = 0; y < 7; ++y) {
      for (int x = 0; x < 13; ++x) {
        for (int ch = 0; ch < 3; ++ch) {  // OpenCV holds blue, green, red
          const double ours = c.type == PixelType::u16 ? image.at<std::uint16_t>(x, y, ch)
                                                       : image.at<std::uint8_t>(x, y, ch);
          const double theirs = c.type == PixelType::u16
                                    ? back.at<cv::Vec<std::uint16_t, 3>>(y, x)[2 - ch]
                                    : back.at<cv::Vec3b>(y, x)[2 - ch];
          ASSERT_EQ(ours, theirs) << c.name << " pixel " << x << "," << y << " channel " << ch;
        }
      }
    }
    EXPECT_EQ(read_image(dir / c.name), image) << c.name;
  }
}

TEST(ImageIo, FloatTiffKeepsItsValuesAndRefusesNonFinite) {
  TempDir dir;
  Image image(9, 5, 1, PixelType::f32);
  for (int y = 0; y < 5; ++y) {
    for (int x = 0; x < 9; ++x) image.at<float>(x, y) = -3.25f + 0.1f * static_cast<float>(x * y);
  }
  write_image(dir / "f.tif", image);
  const cv::Mat back = cv::imread((dir / "f.tif").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(back.type(), CV_32F);
  EXPECT_EQ(back.at<float>(4, 8), image.at<float>(8, 4));
  EXPECT_EQ(read_image(dir / "f.tif"), image);
  EXPECT_THROW(write_image(dir / "f.png", image), UserError);  // PNG holds no floats
  image.at<float>(3, 2) = std::numeric_limits<float>::quiet_NaN();
  write_image(dir / "nan.tif", image);
  try {
    read_image(dir / "nan.tif");
    FAIL() << "NaN accepted";
  } catch (const UserError& e) {
    EXPECT_EQ(e.problem(), "pixel (3, 2) is not finite: float images must hold finite values");
  }
}

// A JPEG far larger than the encoder's first 64 KB buffer (gray noise compresses badly: over
// 1 MB here, five doublings at least): every byte kept through the growths, so OpenCV decodes
// the whole image, and both decoders agree with each other and, within JPEG's loss, with the
// original.
TEST(ImageIo, LargeJpegSurvivesTheEncodersBufferGrowing) {
  TempDir dir;
  Image image(1600, 1000, 1, PixelType::u8);
  std::mt19937 rng(9);
  std::uniform_int_distribution<int> level(0, 255);
  for (std::uint8_t& v : image.samples<std::uint8_t>()) v = static_cast<std::uint8_t>(level(rng));
  write_image(dir / "noise.jpg", image);
  EXPECT_GT(std::filesystem::file_size(dir / "noise.jpg"), std::uintmax_t{1} << 20);
  const cv::Mat back = cv::imread((dir / "noise.jpg").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(back.type(), CV_8U);
  ASSERT_EQ(back.rows, 1000);
  ASSERT_EQ(back.cols, 1600);
  const Image ours = read_image(dir / "noise.jpg");
  double error = 0.0;
  int disagree = 0;
  for (int y = 0; y < 1000; ++y) {
    for (int x = 0; x < 1600; ++x) {
      const int theirs = back.at<std::uint8_t>(y, x);
      disagree += std::abs(ours.at<std::uint8_t>(x, y) - theirs) > 1;
      error += std::abs(theirs - image.at<std::uint8_t>(x, y));
    }
  }
  EXPECT_EQ(disagree, 0);
  // Uniform noise at quality 95: a few levels on average; a lost or shuffled buffer, ~85.
  EXPECT_LT(error / (1600.0 * 1000.0), 10.0);
}

TEST(ImageIo, OurJpegReadsBackInOpenCvWithinItsLoss) {
  TempDir dir;
  Image image(32, 16, 1, PixelType::u8);
  for (int y = 0; y < 16; ++y) {
    for (int x = 0; x < 32; ++x) image.at<std::uint8_t>(x, y) = static_cast<std::uint8_t>(4 * x);
  }
  write_image(dir / "ramp.jpg", image);
  const cv::Mat back = cv::imread((dir / "ramp.jpg").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(back.type(), CV_8U);
  const Image ours = read_image(dir / "ramp.jpg");
  for (int y = 0; y < 16; ++y) {
    for (int x = 0; x < 32; ++x) {
      // Quality 95 on a smooth ramp: a few grey levels; both decoders agree to one level.
      EXPECT_NEAR(back.at<std::uint8_t>(y, x), 4 * x, 4);
      EXPECT_NEAR(ours.at<std::uint8_t>(x, y), back.at<std::uint8_t>(y, x), 1);
    }
  }
}

// Layouts OpenCV does not write but cameras and ImageJ do: tiles, planes, min-is-white, 1 bit.
void write_tiff_with(const std::filesystem::path& path, std::uint16_t bits, std::uint16_t samples,
                     std::uint16_t photometric, std::uint16_t planar, bool tiled,
                     const std::vector<unsigned char>& raw_rows, std::uint32_t w, std::uint32_t h) {
  TIFF* tif = TIFFOpen(path.c_str(), "w");
  ASSERT_NE(tif, nullptr);
  TIFFSetField(tif, TIFFTAG_IMAGEWIDTH, w);
  TIFFSetField(tif, TIFFTAG_IMAGELENGTH, h);
  TIFFSetField(tif, TIFFTAG_BITSPERSAMPLE, bits);
  TIFFSetField(tif, TIFFTAG_SAMPLESPERPIXEL, samples);
  TIFFSetField(tif, TIFFTAG_PHOTOMETRIC, photometric);
  TIFFSetField(tif, TIFFTAG_PLANARCONFIG, planar);
  const std::size_t row = raw_rows.size() / (planar == PLANARCONFIG_SEPARATE ? samples : 1) / h;
  if (tiled) {
    TIFFSetField(tif, TIFFTAG_TILEWIDTH, 16);
    TIFFSetField(tif, TIFFTAG_TILELENGTH, 16);
    const std::size_t px = row / w;
    std::vector<unsigned char> tile(16 * 16 * px);
    for (std::uint32_t ty = 0; ty < h; ty += 16) {
      for (std::uint32_t tx = 0; tx < w; tx += 16) {
        std::fill(tile.begin(), tile.end(), 0);
        for (std::uint32_t r = 0; r < 16 && ty + r < h; ++r) {
          for (std::uint32_t c = 0; c < 16 && tx + c < w; ++c) {
            std::memcpy(&tile[(r * 16 + c) * px], &raw_rows[(ty + r) * row + (tx + c) * px], px);
          }
        }
        ASSERT_GE(TIFFWriteTile(tif, tile.data(), tx, ty, 0, 0), 0);
      }
    }
  } else {
    TIFFSetField(tif, TIFFTAG_ROWSPERSTRIP, 3);
    std::vector<unsigned char> line(row);
    for (std::uint16_t p = 0; p < (planar == PLANARCONFIG_SEPARATE ? samples : 1); ++p) {
      for (std::uint32_t y = 0; y < h; ++y) {
        std::memcpy(line.data(), &raw_rows[(p * h + y) * row], row);
        ASSERT_GE(TIFFWriteScanline(tif, line.data(), y, p), 0);
      }
    }
  }
  TIFFClose(tif);
}

TEST(ImageIo, TiledPlanarMinIsWhiteAndBilevelTiffsAreRead) {
  TempDir dir;
  const std::uint32_t w = 21, h = 18;  // not a whole number of tiles or strips
  std::vector<unsigned char> gray(w * h);
  for (std::size_t k = 0; k < gray.size(); ++k) gray[k] = static_cast<unsigned char>(k * 7);
  write_tiff_with(dir / "tiled.tif", 8, 1, PHOTOMETRIC_MINISBLACK, PLANARCONFIG_CONTIG, true, gray,
                  w, h);
  write_tiff_with(dir / "white.tif", 8, 1, PHOTOMETRIC_MINISWHITE, PLANARCONFIG_CONTIG, false, gray,
                  w, h);
  std::vector<unsigned char> planes(3 * w * h);  // red plane, green plane, blue plane
  for (std::size_t k = 0; k < planes.size(); ++k) planes[k] = static_cast<unsigned char>(k * 3);
  write_tiff_with(dir / "planar.tif", 8, 3, PHOTOMETRIC_RGB, PLANARCONFIG_SEPARATE, false, planes,
                  w, h);
  const std::size_t bit_row = (w + 7) / 8;
  std::vector<unsigned char> bits(bit_row * h, 0);
  for (std::uint32_t y = 0; y < h; ++y) {
    for (std::uint32_t x = 0; x < w; ++x) {
      if ((x + y) % 3 == 0)
        bits[y * bit_row + x / 8] |= static_cast<unsigned char>(0x80 >> (x % 8));
    }
  }
  write_tiff_with(dir / "bilevel.tif", 1, 1, PHOTOMETRIC_MINISBLACK, PLANARCONFIG_CONTIG, false,
                  bits, w, h);
  // A large uncompressed bilevel page holds an eighth of a byte a pixel: not implausibly small.
  const std::uint32_t big_w = 4096, big_h = 2048;
  std::vector<unsigned char> big_bits(big_w / 8 * big_h, 0x0f);
  write_tiff_with(dir / "big_bilevel.tif", 1, 1, PHOTOMETRIC_MINISBLACK, PLANARCONFIG_CONTIG, false,
                  big_bits, big_w, big_h);
  const Image big = read_image(dir / "big_bilevel.tif");
  EXPECT_EQ(big.at<std::uint8_t>(4095, 2047), 255);
  EXPECT_EQ(big.at<std::uint8_t>(4088, 2047), 0);
  const Image tiled = read_image(dir / "tiled.tif");
  const Image white = read_image(dir / "white.tif");
  const Image planar = read_image(dir / "planar.tif");
  const Image bilevel = read_image(dir / "bilevel.tif");
  ASSERT_EQ(planar.channels(), 3);
  for (std::uint32_t y = 0; y < h; ++y) {
    for (std::uint32_t x = 0; x < w; ++x) {
      const int xi = static_cast<int>(x), yi = static_cast<int>(y);
      ASSERT_EQ(tiled.at<std::uint8_t>(xi, yi), gray[y * w + x]) << x << "," << y;
      ASSERT_EQ(white.at<std::uint8_t>(xi, yi), 255 - gray[y * w + x]) << x << "," << y;
      for (int c = 0; c < 3; ++c) {
        ASSERT_EQ(planar.at<std::uint8_t>(xi, yi, c), planes[(c * h + y) * w + x]);
      }
      ASSERT_EQ(bilevel.at<std::uint8_t>(xi, yi), (x + y) % 3 == 0 ? 255 : 0) << x << "," << y;
    }
  }
}

TEST(ImageIo, FormatIsTakenFromTheFileNotItsName) {
  TempDir dir;
  const cv::Mat mat = gray_pattern(CV_16U, 10, 6, 3);
  ASSERT_TRUE(cv::imwrite((dir / "really_png.png").string(), mat));
  std::filesystem::copy_file(dir / "really_png.png", dir / "named.tif");
  expect_same_pixels<std::uint16_t>(mat, read_image(dir / "named.tif"));
  std::ofstream(dir / "text.tif") << "II but not a TIFF";
  try {
    read_image(dir / "text.tif");
    FAIL() << "text accepted";
  } catch (const UserError& e) {
    EXPECT_EQ(e.problem(), "not a TIFF file (no TIFF signature)");
  }
  std::ofstream(dir / "fake.tif", std::ios::binary) << std::string("II*\0garbage", 11);
  try {
    read_image(dir / "fake.tif");
    FAIL() << "a TIFF signature without a TIFF accepted";
  } catch (const UserError& e) {
    EXPECT_EQ(e.problem().rfind("unreadable TIFF", 0), 0u) << e.problem();
  }
}

std::string file_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

std::string problem_reading(const std::filesystem::path& path) {
  try {
    read_image_pages(path);
  } catch (const UserError& e) {
    EXPECT_EQ(e.input(), path.string());
    return e.problem();
  }
  return "accepted";
}

// A palette PNG with a transparent entry: libpng expands the tRNS chunk to alpha with the
// palette, which must be dropped like any other alpha.
TEST(ImageIo, PalettePngWithTransparencyIsRgb) {
  TempDir dir;
  const auto path = dir / "palette.png";
  FILE* f = std::fopen(path.c_str(), "wb");
  ASSERT_NE(f, nullptr);
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  png_init_io(png, f);
  png_set_IHDR(png, info, 3, 2, 8, PNG_COLOR_TYPE_PALETTE, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_color palette[2] = {{200, 10, 20}, {5, 6, 7}};
  png_set_PLTE(png, info, palette, 2);
  png_byte alpha[1] = {0};
  png_set_tRNS(png, info, alpha, 1, nullptr);
  png_write_info(png, info);
  png_byte rows[2][3] = {{0, 1, 0}, {1, 1, 0}};
  for (auto& row : rows) png_write_row(png, row);
  png_write_end(png, info);
  png_destroy_write_struct(&png, &info);
  std::fclose(f);
  const Image image = read_image(path);
  ASSERT_EQ(image.channels(), 3);
  EXPECT_EQ(image.at<std::uint8_t>(0, 0, 0), 200);
  EXPECT_EQ(image.at<std::uint8_t>(1, 0, 2), 7);
  EXPECT_EQ(image.at<std::uint8_t>(0, 1, 1), 6);
}

// A PNG written by libpng with one filter choice, bit depth, gray or RGB and interlacing; the
// samples are a full-range pattern. IDAT is split into 100-byte chunks, as cameras' writers and
// libpng's default 8 kB buffer split larger images.
struct PngKind {
  int filters, depth, channels, interlace;
};

Image write_png_with(const std::filesystem::path& path, const PngKind& k, int w, int h) {
  Image image(w, h, k.channels, k.depth == 16 ? PixelType::u16 : PixelType::u8);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      for (int c = 0; c < k.channels; ++c) {
        // A hash, not a linear ramp: Paeth's predictor is exact on ramps, hiding its ties.
        std::uint32_t v = (x * 73856093u) ^ (y * 19349663u) ^ (c * 83492791u);
        v ^= v >> 13;
        v *= 0x5bd1e995u;
        v ^= v >> 15;
        if (k.depth == 16) {
          image.at<std::uint16_t>(x, y, c) = static_cast<std::uint16_t>(v);
        } else {
          image.at<std::uint8_t>(x, y, c) = static_cast<std::uint8_t>(v);
        }
      }
    }
  }
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return {};
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  png_init_io(png, f);
  png_set_compression_buffer_size(png, 100);
  png_set_IHDR(png, info, w, h, k.depth, k.channels == 3 ? PNG_COLOR_TYPE_RGB : PNG_COLOR_TYPE_GRAY,
               k.interlace, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_filter(png, PNG_FILTER_TYPE_BASE, k.filters);
  png_write_info(png, info);
  if (k.depth == 16) png_set_swap(png);  // our samples are little-endian, PNG's big-endian
  std::vector<png_bytep> rows;
  const std::size_t stride = image.bytes().size() / static_cast<std::size_t>(h);
  for (int y = 0; y < h; ++y)
    rows.push_back(reinterpret_cast<png_bytep>(const_cast<std::byte*>(image.bytes().data())) +
                   y * stride);
  png_write_image(png, rows.data());
  png_write_end(png, info);
  png_destroy_write_struct(&png, &info);
  std::fclose(f);
  return image;
}

// Every row filter, both depths, gray and RGB, one IDAT chunk or many: the file reads back to
// the samples written. Interlaced files (which libpng decodes) too.
TEST(ImageIo, PngOfEveryFilterDepthAndColourReadsBackExactly) {
  TempDir dir;
  const int filters[] = {PNG_FILTER_NONE, PNG_FILTER_SUB,   PNG_FILTER_UP,
                         PNG_FILTER_AVG,  PNG_FILTER_PAETH, PNG_ALL_FILTERS};
  int n = 0;
  for (int interlace : {PNG_INTERLACE_NONE, PNG_INTERLACE_ADAM7}) {
    for (int filter : filters) {
      for (int depth : {8, 16}) {
        for (int channels : {1, 3}) {
          const PngKind kind{filter, depth, channels, interlace};
          const auto path = dir / ("k" + std::to_string(n++) + ".png");
          const Image written = write_png_with(path, kind, 53, 17);
          ASSERT_FALSE(written.empty());
          const Image read = read_image(path);
          // Non-interlaced files take the direct path (libdeflate and our unfilter) and give the
          // same image; interlaced ones are left to libpng.
          std::ifstream in(path, std::ios::binary);
          const std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)), {});
          const std::optional<Image> direct = codecs::decode_png_direct(bytes, path.string());
          EXPECT_EQ(direct.has_value(), interlace == PNG_INTERLACE_NONE);
          if (direct) {
            EXPECT_EQ(*direct, written);
          }
          ASSERT_EQ(read.width(), 53);
          ASSERT_EQ(read.channels(), channels);
          ASSERT_EQ(read.type(), written.type());
          EXPECT_TRUE(std::equal(read.bytes().begin(), read.bytes().end(), written.bytes().begin()))
              << "filter " << filter << ", " << depth << " bit, " << channels << " channels"
              << (interlace ? ", interlaced" : "");
        }
      }
    }
  }
}

// Files a reviewer damaged by hand: each is one clear error, never a crash, a gigabyte
// allocation or an image quietly made up from what was left.
TEST(ImageIo, DamagedAndImplausibleFilesAreRefused) {
  TempDir dir;
  std::ofstream(dir / "four.png", std::ios::binary) << std::string("\x89PNG", 4);
  EXPECT_EQ(problem_reading(dir / "four.png"), "damaged PNG: truncated or altered signature");

  // A PNG whose (checksummed) header claims 60000 x 60000 px.
  Image small(8, 8, 1, PixelType::u8);
  write_image(dir / "small.png", small);
  std::string png = file_text(dir / "small.png");
  const std::size_t ihdr = png.find("IHDR");
  for (std::size_t k : {ihdr + 4, ihdr + 8}) {
    png[k] = 0;
    png[k + 1] = 0;
    png[k + 2] = static_cast<char>(0xea);
    png[k + 3] = 0x60;
  }
  const uLong crc = crc32(crc32(0L, Z_NULL, 0), reinterpret_cast<const Bytef*>(&png[ihdr]), 17);
  for (int b = 0; b < 4; ++b) png[ihdr + 17 + b] = static_cast<char>(crc >> (24 - 8 * b));
  std::ofstream(dir / "huge.png", std::ios::binary) << png;
  EXPECT_EQ(problem_reading(dir / "huge.png"),
            "PNG image of 60000x60000 px is larger than 2 GiB decoded");
  // 1 x 2 000 000 px: under 2 GiB, but over libpng's 10⁶ px a side, which the direct path keeps
  // (it would otherwise inflate into a 4 MB stream the file cannot fill).
  std::string tall = png;
  const char one[4] = {0, 0, 0, 1},
             rows[4] = {0, 0x1e, static_cast<char>(0x84), static_cast<char>(0x80)};
  std::copy(one, one + 4, tall.begin() + static_cast<std::ptrdiff_t>(ihdr + 4));
  std::copy(rows, rows + 4, tall.begin() + static_cast<std::ptrdiff_t>(ihdr + 8));
  const uLong tall_crc = crc32(0L, reinterpret_cast<const Bytef*>(&tall[ihdr]), 17);
  for (int b = 0; b < 4; ++b) tall[ihdr + 17 + b] = static_cast<char>(tall_crc >> (24 - 8 * b));
  std::ofstream(dir / "tall.png", std::ios::binary) << tall;
  EXPECT_EQ(problem_reading(dir / "tall.png").rfind("unreadable PNG: ", 0), 0u)
      << problem_reading(dir / "tall.png");

  // A JPEG cut in half: libjpeg would fill the missing rows with gray.
  Image texture(64, 64, 1, PixelType::u8);
  for (int y = 0; y < 64; ++y) {
    for (int x = 0; x < 64; ++x)
      texture.at<std::uint8_t>(x, y) = static_cast<std::uint8_t>(x * y * 37);
  }
  write_image(dir / "whole.jpg", texture);
  const std::string jpeg = file_text(dir / "whole.jpg");
  std::ofstream(dir / "half.jpg", std::ios::binary) << jpeg.substr(0, jpeg.size() / 2);
  EXPECT_EQ(problem_reading(dir / "half.jpg"), "unreadable JPEG: Premature end of JPEG file");

  // 8-bit floating-point samples (no such thing): refused before a sample is read as a double.
  TIFF* tif = TIFFOpen((dir / "float8.tif").c_str(), "w");
  ASSERT_NE(tif, nullptr);
  TIFFSetField(tif, TIFFTAG_IMAGEWIDTH, 4);
  TIFFSetField(tif, TIFFTAG_IMAGELENGTH, 2);
  TIFFSetField(tif, TIFFTAG_BITSPERSAMPLE, 8);
  TIFFSetField(tif, TIFFTAG_SAMPLEFORMAT, SAMPLEFORMAT_IEEEFP);
  TIFFSetField(tif, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_MINISBLACK);
  unsigned char row[4] = {1, 2, 3, 4};
  for (std::uint32_t y = 0; y < 2; ++y) TIFFWriteScanline(tif, row, y, 0);
  TIFFClose(tif);
  EXPECT_EQ(problem_reading(dir / "float8.tif"),
            "8-bit floating-point TIFF samples are not supported (32 or 64 are)");

  // Two pages whose link to the second is cut: not a one-page file.
  std::vector<Image> pages(2, Image(6, 4, 1, PixelType::u8));
  write_tiff_pages(dir / "two.tif", pages);
  std::string two = file_text(dir / "two.tif");
  std::ofstream(dir / "cut.tif", std::ios::binary) << two.substr(0, two.size() - 60);
  EXPECT_EQ(problem_reading(dir / "cut.tif").rfind("damaged TIFF: ", 0), 0u);
  // As a sequence it is refused when opened, or its second frame when read: never one frame.
  try {
    const ImageSequence seq = ImageSequence::open((dir / "cut.tif").string());
    ASSERT_EQ(seq.size(), 2u);
    EXPECT_THROW(seq.read(1), UserError);
  } catch (const UserError& e) {
    EXPECT_EQ(e.problem().rfind("damaged TIFF: ", 0), 0u) << e.problem();
  }
}

TEST(ImageSequence, MultiPageTiffPagesAreFramesInOrder) {
  TempDir dir;
  std::vector<cv::Mat> pages;
  for (int p = 0; p < 5; ++p) pages.push_back(gray_pattern(CV_16U, 12, 7, p));
  const auto path = dir / "run.tif";
  ASSERT_TRUE(cv::imwritemulti(path.string(), pages));
  const ImageSequence seq = ImageSequence::open(path.string());
  ASSERT_EQ(seq.size(), 5u);
  EXPECT_EQ(seq.width(), 12);
  EXPECT_EQ(seq.height(), 7);
  for (std::size_t p = 0; p < 5; ++p) expect_same_pixels<std::uint16_t>(pages[p], seq.read(p));
  EXPECT_EQ(seq.frame_name(3), path.string() + "[3]");
  EXPECT_EQ(read_image_pages(path).size(), 5u);
}

TEST(ImageSequence, OurMultiPageWriterRoundTrips) {
  TempDir dir;
  std::vector<Image> pages;
  for (int p = 0; p < 3; ++p) {
    Image page(6, 4, 1, PixelType::u8);
    page.at<std::uint8_t>(1, 2) = static_cast<std::uint8_t>(p + 1);
    pages.push_back(page);
  }
  write_tiff_pages(dir / "s.tif", pages);
  EXPECT_EQ(read_image_pages(dir / "s.tif"), pages);
  std::vector<cv::Mat> theirs;
  ASSERT_TRUE(cv::imreadmulti((dir / "s.tif").string(), theirs, cv::IMREAD_UNCHANGED));
  ASSERT_EQ(theirs.size(), 3u);
  EXPECT_EQ(theirs[2].at<std::uint8_t>(2, 1), 3);
  EXPECT_FALSE(std::filesystem::exists(dir / "s.tif.tmp"));
}

TEST(ImageSequence, DirectoryAndGlobAreInNaturalOrder) {
  TempDir dir;
  for (int k : {10, 2, 1, 33, 9}) {
    cv::Mat m(3, 3, CV_8U, cv::Scalar(k));
    ASSERT_TRUE(cv::imwrite((dir / ("frame" + std::to_string(k) + ".png")).string(), m));
  }
  std::ofstream(dir / "notes.txt") << "not an image";
  for (const std::string& spec : {dir.path().string(), (dir / "frame*.png").string()}) {
    const ImageSequence seq = ImageSequence::open(spec);
    ASSERT_EQ(seq.size(), 5u) << spec;
    const int expected[] = {1, 2, 9, 10, 33};
    for (std::size_t k = 0; k < 5; ++k) EXPECT_EQ(seq.read(k).at<std::uint8_t>(0, 0), expected[k]);
  }
}

TEST(ImageSequence, BadInputsAreUserErrorsNamingTheInput) {
  TempDir dir;
  const std::string empty_glob = (dir / "*.tif").string();
  try {
    ImageSequence::open(empty_glob);
    FAIL() << "empty glob accepted";
  } catch (const UserError& e) {
    EXPECT_EQ(e.input(), empty_glob);
    EXPECT_EQ(e.problem(), "no files match the pattern");
  }
  const auto garbage = dir / "bad.png";
  std::ofstream(garbage) << "this is not a PNG";
  try {
    read_image(garbage);
    FAIL() << "garbage accepted";
  } catch (const UserError& e) {
    EXPECT_EQ(e.input(), garbage.string());
    EXPECT_EQ(e.problem(), "not a PNG file (no PNG signature)");
  }
  // A whole PNG cut short, and one with a byte of its image data changed: refused by their
  // chunk lengths and CRCs before libpng sees them (it would print its own line first).
  Image image(32, 16, 1, PixelType::u8);
  for (int x = 0; x < 32; ++x) image.at<std::uint8_t>(x, x % 16) = 200;
  write_image(dir / "whole.png", image);
  std::ifstream in(dir / "whole.png", std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), {});
  std::ofstream(dir / "cut.png", std::ios::binary) << bytes.substr(0, bytes.size() - 20);
  std::string flipped = bytes;
  flipped[bytes.find("IDAT") + 8] ^= 0x10;
  std::ofstream(dir / "flipped.png", std::ios::binary) << flipped;
  for (const char* name : {"cut.png", "flipped.png"}) {
    try {
      read_image(dir / name);
      FAIL() << name << " accepted";
    } catch (const UserError& e) {
      EXPECT_EQ(e.problem().rfind("damaged PNG", 0), 0u) << e.problem();
    }
  }
  // Image data damaged with its CRC made to match (so only the zlib stream can tell), and a row
  // with a filter type PNG does not have: errors too, not images made up.
  const std::size_t idat = bytes.find("IDAT");
  const std::uint32_t length = (std::uint32_t(std::uint8_t(bytes[idat - 4])) << 24) |
                               (std::uint32_t(std::uint8_t(bytes[idat - 3])) << 16) |
                               (std::uint32_t(std::uint8_t(bytes[idat - 2])) << 8) |
                               std::uint8_t(bytes[idat - 1]);
  const auto with_crc = [&](std::string b) {
    const uLong crc = crc32(0L, reinterpret_cast<const Bytef*>(&b[idat]), 4 + length);
    for (int k = 0; k < 4; ++k) b[idat + 4 + length + k] = static_cast<char>(crc >> (24 - 8 * k));
    return b;
  };
  std::string forged = bytes;
  forged[idat + 4 + length / 2] ^= 0x5a;
  std::ofstream(dir / "forged.png", std::ios::binary) << with_crc(forged);
  EXPECT_THROW(read_image(dir / "forged.png"), UserError);
  // A 4 × 1 image whose IDAT is one stored (uncompressed) deflate block, so its filter byte is
  // as given: type 9 does not exist; type 0 is the same file made valid (the test builds it
  // right).
  Image one_row(4, 1, 1, PixelType::u8);
  write_image(dir / "row.png", one_row);
  std::ifstream row_in(dir / "row.png", std::ios::binary);
  const std::string row_file((std::istreambuf_iterator<char>(row_in)), {});
  const auto big_endian = [](std::uint32_t v) {
    std::string out(4, '\0');
    for (int k = 0; k < 4; ++k) out[k] = static_cast<char>(v >> (24 - 8 * k));
    return out;
  };
  const auto with_filter = [&](char filter) {
    const std::string raw = std::string(1, filter) + std::string(4, '\0');
    const uLong adler = adler32(1L, reinterpret_cast<const Bytef*>(raw.data()), 5);
    const std::string stream = std::string("\x78\x01\x01\x05\x00\xfa\xff", 7) + raw +
                               big_endian(static_cast<std::uint32_t>(adler));
    const std::string chunk = "IDAT" + stream;
    const uLong crc = crc32(0L, reinterpret_cast<const Bytef*>(chunk.data()), chunk.size());
    return row_file.substr(0, row_file.find("IDAT") - 4) +
           big_endian(static_cast<std::uint32_t>(stream.size())) + chunk +
           big_endian(static_cast<std::uint32_t>(crc)) + row_file.substr(row_file.find("IEND") - 4);
  };
  std::ofstream(dir / "bad_filter.png", std::ios::binary) << with_filter(9);
  std::ofstream(dir / "good_filter.png", std::ios::binary) << with_filter(0);
  EXPECT_THROW(read_image(dir / "bad_filter.png"), UserError);
  EXPECT_EQ(read_image(dir / "good_filter.png").width(), 4);
  EXPECT_EQ(read_image(dir / "whole.png").width(), 32);
  EXPECT_THROW(read_image(dir / "missing.png"), UserError);
  EXPECT_THROW(ImageSequence::open(dir.path().string()), UserError);  // no images in it
}

TEST(ImageSequence, FrameOfAnotherSizeIsAnErrorNamingIt) {
  TempDir dir;
  ASSERT_TRUE(cv::imwrite((dir / "a1.png").string(), cv::Mat(8, 8, CV_8U, cv::Scalar(0))));
  ASSERT_TRUE(cv::imwrite((dir / "a2.png").string(), cv::Mat(8, 9, CV_8U, cv::Scalar(0))));
  const ImageSequence seq = ImageSequence::open((dir / "a*.png").string());
  EXPECT_NO_THROW(seq.read(0));
  try {
    seq.read(1);
    FAIL() << "size mismatch accepted";
  } catch (const UserError& e) {
    EXPECT_EQ(e.input(), (dir / "a2.png").string());
    EXPECT_EQ(e.problem(), "image is 9x8 px but the sequence's first frame is 8x8");
  }
}

TEST(NaturalLess, ComparesDigitRunsByValue) {
  EXPECT_TRUE(natural_less("img2.tif", "img10.tif"));
  EXPECT_FALSE(natural_less("img10.tif", "img2.tif"));
  EXPECT_TRUE(natural_less("a", "b"));
  EXPECT_TRUE(natural_less("run1/img9", "run2/img1"));
  EXPECT_TRUE(natural_less("img007", "img8"));
  EXPECT_FALSE(natural_less("x", "x"));
  EXPECT_TRUE(natural_less("x", "x1"));
  // Longer than any integer type: still compared by value.
  EXPECT_TRUE(natural_less("f99999999999999999999999", "f100000000000000000000000"));
}

}  // namespace
}  // namespace chutelab
