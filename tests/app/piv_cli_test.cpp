// End-to-end tests of `chutelab piv`: files in, files out, and the error contract.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "../core/test_dir.hpp"
#include "../support/particle_images.hpp"
#include "chutelab/core/hdf5.hpp"
#include "chutelab/core/image_io.hpp"
#include "run_program.hpp"

namespace chutelab {
namespace {

using chutelab::testing::TempDir;

int run(const std::string& args, std::string* err = nullptr) {
  return chutelab::testing::run_chutelab(args, err);
}

Image to_u8(const std::vector<float>& v, int w, int h) {
  Image img(w, h, 1, PixelType::u8);
  auto s = img.samples<std::uint8_t>();
  for (std::size_t k = 0; k < v.size(); ++k) {
    s[k] = static_cast<std::uint8_t>(std::clamp(std::lround(v[k] + 10.0f), 0L, 255L));
  }
  return img;
}

constexpr double kU = 2.3, kV = -1.2;  // the uniform displacement of every test image
constexpr int kW = 160, kH = 96;

chutelab::testing::ImagePair uniform_pair(unsigned seed) {
  chutelab::testing::ParticleImageOptions io;
  io.width = kW;
  io.height = kH;
  io.seed = seed;
  return chutelab::testing::make_particle_pair(io, [](double, double) {
    return std::array<double, 2>{kU, kV};
  });
}

void write_pair(const TempDir& dir, unsigned seed = 1) {
  const auto p = uniform_pair(seed);
  write_image(dir / "a.png", to_u8(p.a, kW, kH));
  write_image(dir / "b.png", to_u8(p.b, kW, kH));
}

std::vector<std::string> lines_of(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

TEST(PivCli, PairToCsvAndHdf5) {
  TempDir dir;
  write_pair(dir);
  const std::string a = (dir / "a.png").string(), b = (dir / "b.png").string();
  const auto csv = dir / "f.csv", h5 = dir / "f.h5";
  std::string err;
  ASSERT_EQ(run("piv " + a + " " + b + " --window 32,16 --overlap 0.5 --out " + h5.string() +
                    " --csv " + csv.string(),
                &err),
            0)
      << err;
  const auto lines = lines_of(csv);
  ASSERT_GT(lines.size(), 10u);
  EXPECT_EQ(lines[0], "x,y,u,v,flag");  // the contract of DESIGN.md
  double su = 0, sv = 0;
  int n = 0;
  for (std::size_t k = 1; k < lines.size(); ++k) {
    double x, y, u, v;
    int flag;
    ASSERT_EQ(std::sscanf(lines[k].c_str(), "%lf,%lf,%lf,%lf,%d", &x, &y, &u, &v, &flag), 5);
    if (flag != 0) continue;
    su += u;
    sv += v;
    ++n;
  }
  EXPECT_GT(n, static_cast<int>(0.9 * (lines.size() - 1)));
  EXPECT_NEAR(su / n, kU, 0.02);  // 8-bit images: a little more noise than the float tests
  EXPECT_NEAR(sv / n, kV, 0.02);

  const H5Reader in(h5);
  const auto shape = in.shape("pairs/u");
  ASSERT_EQ(shape.size(), 3u);
  EXPECT_EQ(shape[0], 1u);
  EXPECT_EQ(shape[1] * shape[2], lines.size() - 1);
  EXPECT_EQ(in.info("pairs/u").unit, "px");
  EXPECT_NE(in.attribute_string("/", "parameters").find("window = [32, 16]"), std::string::npos);
  EXPECT_NE(in.attribute_string("/", "command_line").find("piv"), std::string::npos);
}

// Issue #15: the uncertainty of each vector, in the HDF5 file and as two more CSV columns.
TEST(PivCli, UncertaintyInCsvAndHdf5) {
  TempDir dir;
  write_pair(dir);
  const std::string a = (dir / "a.png").string(), b = (dir / "b.png").string();
  const auto csv = dir / "f.csv", h5 = dir / "f.h5";
  std::string err;
  ASSERT_EQ(run("piv " + a + " " + b + " --out " + h5.string() + " --csv " + csv.string() +
                    " --csv-uncertainty",
                &err),
            0)
      << err;
  const auto lines = lines_of(csv);
  ASSERT_GT(lines.size(), 10u);
  EXPECT_EQ(lines[0], "x,y,u,v,flag,sigma_u,sigma_v");  // the five first, as they were
  int with_sigma = 0, valid = 0;
  for (std::size_t k = 1; k < lines.size(); ++k) {
    double x, y, u, v, su, sv;
    int flag;
    if (std::sscanf(lines[k].c_str(), "%lf,%lf,%lf,%lf,%d,%lf,%lf", &x, &y, &u, &v, &flag, &su,
                    &sv) != 7 ||
        flag != 0) {
      continue;
    }
    ++valid;
    // 8-bit images of 2 % noise: a few hundredths of a pixel, never zero or a whole pixel.
    if (su > 0.002 && su < 0.3 && sv > 0.002 && sv < 0.3) ++with_sigma;
  }
  EXPECT_GT(valid, 0);
  EXPECT_EQ(with_sigma, valid);
  const H5Reader in(h5);
  EXPECT_EQ(in.shape("uncertainty/u"), in.shape("pairs/u"));
  EXPECT_EQ(in.info("uncertainty/v").unit, "px");
  EXPECT_EQ(in.attribute_string("uncertainty", "method"), "statistics");

  // The peak-ratio option: σ never below the model's floor.
  ASSERT_EQ(run("piv " + a + " " + b + " --out " + h5.string() + " --uncertainty peak-ratio", &err),
            0)
      << err;
  {
    const H5Reader pr(h5);
    EXPECT_EQ(pr.attribute_string("uncertainty", "method"), "peak-ratio");
    std::size_t finite = 0;
    for (float s : pr.read<float>("uncertainty/u")) {
      if (!std::isfinite(s)) continue;
      ++finite;
      EXPECT_GE(s, 0.0232f);  // kPeakRatioC (piv/uncertainty.hpp), 0.02325 px
    }
    EXPECT_GT(finite, 10u);
  }

  // Off: no uncertainty group; the CSV flag alone is an error naming it.
  ASSERT_EQ(run("piv " + a + " " + b + " --out " + h5.string() + " --uncertainty off", &err), 0)
      << err;
  EXPECT_FALSE(H5Reader(h5).exists("uncertainty/u"));
  EXPECT_EQ(run("piv " + a + " " + b + " --out " + h5.string() + " --csv-uncertainty", &err), 1);
  EXPECT_NE(err.find("--csv-uncertainty"), std::string::npos) << err;
  EXPECT_EQ(
      run("piv " + a + " " + b + " --csv " + csv.string() + " --uncertainty off --csv-uncertainty",
          &err),
      1);
  EXPECT_NE(err.find("--csv-uncertainty"), std::string::npos) << err;
}

TEST(PivCli, PeakRatioUncertaintyOfAnEnsembleIsRefused) {
  TempDir dir;
  write_pair(dir);
  std::string err;
  EXPECT_EQ(run("piv --sequence " + dir.path().string() + " --ensemble --uncertainty peak-ratio" +
                    " --out " + (dir / "e.h5").string(),
                &err),
            1);
  EXPECT_NE(err.find("--uncertainty"), std::string::npos) << err;
  EXPECT_FALSE(std::filesystem::exists(dir / "e.h5"));
}

TEST(PivCli, SequenceWithVelocitiesAndEnsemble) {
  TempDir dir;
  std::vector<Image> frames;
  for (unsigned s = 0; s < 3; ++s) {  // three double-frame pairs in one multi-page TIFF
    const auto p = uniform_pair(10 + s);
    frames.push_back(to_u8(p.a, kW, kH));
    frames.push_back(to_u8(p.b, kW, kH));
  }
  write_tiff_pages(dir / "run.tif", frames);
  constexpr double dt = 1.2e-3, scale = 7.0e-4;
  for (const std::string extra : {"", " --ensemble"}) {
    const auto h5 = dir / "run.h5";
    std::string err;
    ASSERT_EQ(run("piv --sequence " + (dir / "run.tif").string() + " --pairing ab --dt 1.2e-3" +
                      " --scale 7.0e-4 --out " + h5.string() + extra,
                  &err),
              0)
        << err;
    const H5Reader in(h5);
    EXPECT_EQ(in.read<std::int64_t>("pairs/frame_a"), (std::vector<std::int64_t>{0, 2, 4}));
    const auto vz = in.read<double>("velocity/mean_vz");
    const auto vx = in.read<double>("velocity/mean_vx");
    double mz = 0, mx = 0;
    for (std::size_t k = 0; k < vz.size(); ++k) {
      mz += vz[k];
      mx += vx[k];
    }
    mz /= vz.size();
    mx /= vx.size();
    // eq. 2.4: v = s/(M Δt); downstream to the right, so chute x (to the left wall) is −image y.
    EXPECT_NEAR(mz, kU * scale / dt, 0.02 * scale / dt) << extra;
    EXPECT_NEAR(mx, -kV * scale / dt, 0.02 * scale / dt) << extra;
    // The uncertainty of the mean velocity: finite, positive and small beside the velocity.
    const auto uz = in.read<double>("velocity/sigma_mean_vz");
    std::size_t finite = 0;
    for (double u : uz) finite += (std::isfinite(u) && u > 0.0 && u < 0.05 * mz) ? 1 : 0;
    EXPECT_GT(finite, uz.size() / 2) << extra;
    EXPECT_EQ(in.exists("ensemble/u"), !extra.empty());
    EXPECT_EQ(in.exists("pairs/u"), extra.empty());
  }
}

TEST(PivCli, MaskedHalfIsFlaggedTwo) {
  TempDir dir;
  write_pair(dir);
  Image mask(kW, kH, 1, PixelType::u8);
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW / 2; ++x) mask.at<std::uint8_t>(x, y) = 255;
  }
  write_image(dir / "mask.png", mask);
  const auto csv = dir / "m.csv";
  ASSERT_EQ(run("piv " + (dir / "a.png").string() + " " + (dir / "b.png").string() + " --mask " +
                (dir / "mask.png").string() + " --csv " + csv.string()),
            0);
  int masked_left = 0, valid_right = 0, rows = 0;
  for (const auto& line : lines_of(csv)) {
    if (rows++ == 0) continue;
    double x, y;
    char rest[64];
    ASSERT_EQ(std::sscanf(line.c_str(), "%lf,%lf,%63s", &x, &y, rest), 3);
    const int flag = line.back() - '0';
    if (x < kW / 2 - 8) masked_left += flag == 2 ? 1 : -1000;
    if (x > kW / 2 + 8) valid_right += flag == 0 ? 1 : 0;
  }
  EXPECT_GT(masked_left, 0);
  EXPECT_GT(valid_right, 0);
}

struct BadCase {
  const char* name;
  std::string args;      // after "piv"
  std::string expected;  // part of the one-line message
};

TEST(PivCli, BadInputIsOneLineExitOneAndNoOutput) {
  TempDir dir;
  write_pair(dir);
  const auto p = uniform_pair(2);
  write_image(dir / "small.png", to_u8(std::vector<float>(50 * 40, 0.0f), 50, 40));
  std::ofstream(dir / "broken.png") << "not a png";
  const std::string a = (dir / "a.png").string(), b = (dir / "b.png").string();
  const std::string out =
      " --out " + (dir / "o.h5").string() + " --csv " + (dir / "o.csv").string();
  const std::vector<BadCase> cases = {
      {"size mismatch", a + " " + (dir / "small.png").string(),
       "image B is 50x40 px but image A is 160x96 (" + (dir / "small.png").string() + ")"},
      {"window too large", a + " " + b + " --window 128",
       "passes[0].window: 128 px is larger than the 160x96 px image (--window)"},
      {"odd window", a + " " + b + " --window 32,15",
       "passes[1].window: 15 is odd: windows must be even (--window)"},
      {"zero window", a + " " + b + " --window 0", "passes[0].window: 0 is too small"},
      {"overlap 1", a + " " + b + " --overlap 1",
       "passes[0].overlap: 1 must be in [0, 1) (--overlap)"},
      {"empty glob", "--sequence '" + (dir / "*.tif").string() + "'", "no files match the pattern"},
      {"unreadable", a + " " + (dir / "broken.png").string(),
       "not a PNG file (no PNG signature) (" + (dir / "broken.png").string() + ")"},
      {"missing", a + " " + (dir / "none.png").string(), "no such file"},
      {"bad pairing", "--sequence " + a + " --pairing xy",
       "'xy' is not ab, consecutive or skip:N (--pairing)"},
  };
  for (const auto& c : cases) {
    std::string err;
    EXPECT_EQ(run("piv " + c.args + out, &err), 1) << c.name;
    EXPECT_EQ(err.rfind("chutelab piv: error: ", 0), 0u) << c.name << ": " << err;
    EXPECT_NE(err.find(c.expected), std::string::npos) << c.name << ": " << err;
    EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << c.name;
    EXPECT_FALSE(std::filesystem::exists(dir / "o.h5")) << c.name;
    EXPECT_FALSE(std::filesystem::exists(dir / "o.csv")) << c.name;
    EXPECT_FALSE(std::filesystem::exists(dir / "o.h5.tmp")) << c.name;
  }
  std::string err;
  EXPECT_EQ(run("piv " + a + " " + b, &err), 1);  // nothing to write
  EXPECT_NE(err.find("nothing to write"), std::string::npos) << err;
}

}  // namespace
}  // namespace chutelab
