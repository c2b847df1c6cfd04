// Particle detection (ptv/detect.hpp): sub-pixel centres of isolated images, overlapping images
// split, the tracer signal of colour images, the temporal background.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include <opencv2/imgproc.hpp>
#include "../support/particle_images.hpp"
#include "chutelab/ptv/detect.hpp"
#include "chutelab/ptv/preprocess.hpp"

namespace chutelab::ptv {
namespace {

Image float_image(const std::vector<float>& v, int w, int h) {
  Image im(w, h, 1, PixelType::f32);
  std::copy(v.begin(), v.end(), im.samples<float>().begin());
  return im;
}

DetectionOptions plain_detection(CentreKind centre) {
  DetectionOptions o;
  o.tracers = TracerKind::bright;
  o.background = BackgroundKind::off;
  o.highpass_block_px = 0;
  o.centre = centre;
  return o;
}

// 3 px particle images (e⁻² diameter) at random sub-pixel positions on a grid, far apart, with
// 1 % noise: each estimator's centre within 0.05 px RMS (issue #12).
TEST(Detect, IsolatedCentresWithinFiveHundredthsOfAPixel) {
  const int w = 256, h = 128;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> frac(-0.5, 0.5);
  std::normal_distribution<double> noise(0.0, 2.0);
  std::vector<float> img(static_cast<std::size_t>(w) * h, 0.0f);
  std::vector<Eigen::Vector2d> truth;
  for (int gy = 12; gy < h - 8; gy += 16) {
    for (int gx = 12; gx < w - 8; gx += 16) {
      truth.emplace_back(gx + frac(rng), gy + frac(rng));
      testing::add_particle(img, w, h, truth.back().x(), truth.back().y(), 0.75, 200.0);
    }
  }
  for (float& v : img) v += static_cast<float>(noise(rng));
  const Image signal = float_image(img, w, h);
  for (CentreKind centre : {CentreKind::gaussian3, CentreKind::centroid, CentreKind::fit}) {
    const Particles2D found = detect_particles(signal, plain_detection(centre));
    ASSERT_EQ(found.size(), truth.size()) << enum_to_string(centre);
    double worst = 0.0, sum2 = 0.0;
    for (const auto& t : truth) {
      double best = INFINITY;
      for (std::size_t i = 0; i < found.size(); ++i)
        best = std::min(best, (found.at(i) - t).norm());
      worst = std::max(worst, best);
      sum2 += best * best;
    }
    const double rms = std::sqrt(sum2 / truth.size());
    EXPECT_LE(rms, 0.05) << enum_to_string(centre);
    // The fits also bound the worst case; the centroid (the default, for lit beads whose
    // shading is no Gaussian) sums noise over its window: 0.035 px RMS here.
    if (centre != CentreKind::centroid) {
      EXPECT_LE(worst, 0.05) << enum_to_string(centre);
    }
  }
}

// Two images 2.4–3.2 px apart make one blob above threshold; its two maxima are split by the
// Gaussian mixture, each centre within 0.1 px, where the blob's centroid would be a pixel off.
TEST(Detect, OverlappingImagesAreSplit) {
  const int w = 64, h = 64;
  for (double sep : {2.4, 2.8, 3.2}) {
    std::vector<float> img(static_cast<std::size_t>(w) * h, 0.0f);
    const Eigen::Vector2d a(30.3, 31.6), b = a + Eigen::Vector2d(sep * 0.8, sep * 0.6);
    testing::add_particle(img, w, h, a.x(), a.y(), 0.75, 200.0);
    testing::add_particle(img, w, h, b.x(), b.y(), 0.75, 150.0);
    DetectionStats st;
    const Particles2D found =
        detect_particles(float_image(img, w, h), plain_detection(CentreKind::centroid), &st);
    ASSERT_EQ(found.size(), 2u) << sep;
    EXPECT_EQ(st.blobs, 1u) << sep;
    EXPECT_EQ(st.split_blobs, 1u) << sep;
    EXPECT_EQ(found.blob[0], found.blob[1]);
    for (const Eigen::Vector2d& t : {a, b}) {
      const double d = std::min((found.at(0) - t).norm(), (found.at(1) - t).norm());
      EXPECT_LE(d, 0.1) << sep;
    }
  }
}

// The mixture's own model, sampled without noise: 1–4 round Gaussians of a shared width, the
// fit started 0.3 px and 20 % off, ends on the true centres, amplitudes and width. The box is
// wider than the images so that each Gaussian's tails, down to 10⁻¹⁷ of its peak, enter the fit.
TEST(Detect, MixtureFitEndsOnExactGaussians) {
  const int w = 40, h = 24;
  const std::vector<Eigen::Vector2d> centres = {
      {12.3, 10.6}, {15.1, 12.2}, {13.4, 14.4}, {16.7, 9.3}};
  const std::vector<double> amplitudes = {180.0, 120.0, 150.0, 90.0};
  const double sigma = 0.9;
  for (std::size_t k = 1; k <= centres.size(); ++k) {
    Image im(w, h, 1, PixelType::f32);
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        double v = 0.0;
        for (std::size_t j = 0; j < k; ++j)
          v += amplitudes[j] *
               std::exp(-(Eigen::Vector2d(x, y) - centres[j]).squaredNorm() / (2 * sigma * sigma));
        im.at<float>(x, y) = static_cast<float>(v);
      }
    }
    MixtureFit fit;
    for (std::size_t j = 0; j < k; ++j) {
      fit.centres.push_back(centres[j] + Eigen::Vector2d(0.3, -0.2));
      fit.amplitudes.push_back(0.8 * amplitudes[j]);
    }
    fit.sigma_px = 0.8 * sigma;
    ASSERT_TRUE(fit_gaussian_mixture(im, 2, 1, 36, 22, fit)) << k;
    for (std::size_t j = 0; j < k; ++j) {
      // The fit stops once no centre moves by 0.01 px; Gauss–Newton's last step is far smaller.
      EXPECT_LT((fit.centres[j] - centres[j]).norm(), 0.01) << k << " " << j;
      EXPECT_NEAR(fit.amplitudes[j], amplitudes[j], 0.01 * amplitudes[j]) << k << " " << j;
    }
    EXPECT_NEAR(fit.sigma_px, sigma, 0.01) << k;
  }
}

// An image's flux is its integral, peak · 2πσ² for these Gaussians: the ring around the blob
// takes in what the threshold cut off. An image half hidden behind a straight edge through its
// centre has half the flux; the two images of a split blob each have their own.
TEST(Detect, FluxIsTheImagesIntegral) {
  const int w = 64, h = 64;
  const double sigma = 0.75, peak = 200.0, integral = peak * 2.0 * M_PI * sigma * sigma;
  std::mt19937 rng(9);
  std::normal_distribution<double> noise(0.0, 2.0);
  const auto with_noise = [&](std::vector<float> img) {
    for (float& v : img) v += static_cast<float>(noise(rng));
    return float_image(img, w, h);
  };
  std::vector<float> whole(static_cast<std::size_t>(w) * h, 0.0f);
  testing::add_particle(whole, w, h, 30.3, 31.6, sigma, peak);
  std::vector<float> half = whole;
  for (int y = 0; y < h; ++y)
    for (int x = 31; x < w; ++x) half[static_cast<std::size_t>(y) * w + x] = 0.0f;
  // The edge x = 30.5 is 0.2 px from the centre: the part left of it holds Φ(0.2/σ) of the flux.
  const double left = 0.5 * std::erfc(-(30.5 - 30.3) / (std::sqrt(2.0) * sigma));
  // The flux sums the blob and its ring, about 25 px of noise σ = 2, clipped at 0: a bias of
  // about 0.4σ a ring pixel, 1.5–2 % of the integral, and a spread of about 1.4 %; 5 % holds
  // both with room. The silhouette centre clips its weights, but not the flux.
  for (CentreKind centre : {CentreKind::centroid, CentreKind::gaussian3, CentreKind::silhouette}) {
    const Particles2D a = detect_particles(with_noise(whole), plain_detection(centre));
    ASSERT_EQ(a.size(), 1u);
    EXPECT_NEAR(a.flux[0], integral, 0.05 * integral) << enum_to_string(centre);
    const Particles2D b = detect_particles(with_noise(half), plain_detection(centre));
    ASSERT_EQ(b.size(), 1u);
    EXPECT_NEAR(b.flux[0], left * integral, 0.05 * integral) << enum_to_string(centre);
  }
  std::vector<float> pair(static_cast<std::size_t>(w) * h, 0.0f);
  testing::add_particle(pair, w, h, 30.3, 31.6, sigma, peak);
  testing::add_particle(pair, w, h, 32.7, 33.4, sigma, 0.6 * peak);
  const Particles2D p = detect_particles(with_noise(pair), plain_detection(CentreKind::centroid));
  ASSERT_EQ(p.size(), 2u);
  ASSERT_EQ(p.blob[0], p.blob[1]);
  const std::size_t bright = p.peak[0] > p.peak[1] ? 0 : 1;
  EXPECT_NEAR(p.flux[bright], integral, 0.1 * integral);
  EXPECT_NEAR(p.flux[1 - bright], 0.6 * integral, 0.1 * integral);
}

// A noise ripple on one image's flank is no second particle: maxima without a dip are merged.
TEST(Detect, NoiseOnAFlankIsNotSplit) {
  const int w = 32, h = 32;
  std::vector<float> img(static_cast<std::size_t>(w) * h, 0.0f);
  testing::add_particle(img, w, h, 15.2, 15.7, 1.2, 200.0);
  img[16 * w + 18] += 6.0f;  // a bump beside the peak, smaller than 2σ of the dip test
  const Particles2D found =
      detect_particles(float_image(img, w, h), plain_detection(CentreKind::centroid));
  EXPECT_EQ(found.size(), 1u);
}

// Blue minus the mean of red and green: zero for any gray, whatever its brightness.
TEST(Preprocess, BlueSignalIgnoresGray) {
  Image rgb(4, 1, 3, PixelType::u8);
  const std::uint8_t px[4][3] = {{230, 230, 230}, {160, 160, 160}, {25, 60, 230}, {0, 0, 0}};
  for (int x = 0; x < 4; ++x)
    for (int c = 0; c < 3; ++c) rgb.at<std::uint8_t>(x, 0, c) = px[x][c];
  const Image s = tracer_signal(rgb, TracerKind::blue);
  EXPECT_FLOAT_EQ(s.at<float>(0, 0), 0.0f);
  EXPECT_FLOAT_EQ(s.at<float>(1, 0), 0.0f);
  EXPECT_FLOAT_EQ(s.at<float>(2, 0), 230.0f - 42.5f);
  EXPECT_FLOAT_EQ(s.at<float>(3, 0), 0.0f);
  EXPECT_EQ(resolve_tracers(TracerKind::automatic, 3), TracerKind::blue);
  EXPECT_EQ(resolve_tracers(TracerKind::automatic, 1), TracerKind::bright);
  EXPECT_THROW(resolve_tracers(TracerKind::blue, 1), UserError);
}

// A static pattern under moving particles: the temporal median is the pattern, and removing it
// leaves the particles on zero.
TEST(Preprocess, MedianBackgroundRemovesWhatDoesNotMove) {
  const int w = 16, h = 8, n = 9;
  std::vector<Image> frames;
  for (int k = 0; k < n; ++k) {
    Image f(w, h, 1, PixelType::f32);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) f.at<float>(x, y) = 10.0f + x + 3.0f * y;
    f.at<float>(k, 4) += 100.0f;  // a particle passing
    frames.push_back(std::move(f));
  }
  const Image bg = temporal_background(frames, BackgroundKind::median);
  const Image low = temporal_background(frames, BackgroundKind::minimum);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      EXPECT_FLOAT_EQ(bg.at<float>(x, y), 10.0f + x + 3.0f * y);
      EXPECT_FLOAT_EQ(low.at<float>(x, y), 10.0f + x + 3.0f * y);
    }
  }
  flatten_signal(frames[3], bg, 0.0);
  EXPECT_FLOAT_EQ(frames[3].at<float>(3, 4), 100.0f);
  EXPECT_FLOAT_EQ(frames[3].at<float>(5, 4), 0.0f);
  EXPECT_EQ(background_sample(100, 4), (std::vector<std::size_t>{0, 25, 50, 75}));
  EXPECT_EQ(background_sample(3, 64), (std::vector<std::size_t>{0, 1, 2}));
}

// The high-pass: block means by OpenCV's area resampling, their bilinear interpolation
// subtracted in one pass. The reference interpolates with OpenCV's INTER_LINEAR and subtracts:
// the same to float rounding, for sizes the block divides and sizes it does not. A linear ramp of
// illumination is removed away from the edges (bilinear interpolation of a plane is the plane).
TEST(Preprocess, HighPassIsTheImageMinusItsInterpolatedBlockMeans) {
  std::mt19937 rng(8);
  std::uniform_real_distribution<float> u(-50.0f, 50.0f);
  // Whole blocks (one pass) and not (OpenCV's resize), each with and without a background.
  const struct {
    int w, h, block;
  } cases[] = {{1024, 128, 16}, {1000, 130, 16}, {37, 11, 8},
               {20, 9, 64},     {64, 64, 7},     {64, 32, 8}};
  for (const auto& c : cases) {
    for (const bool with_background : {false, true}) {
      Image im(c.w, c.h, 1, PixelType::f32);
      for (int y = 0; y < c.h; ++y)
        for (int x = 0; x < c.w; ++x) im.at<float>(x, y) = 100.0f + 0.3f * x - 0.7f * y + u(rng);
      // A background is subtracted first: flatten_signal(im + bg, bg) must be im's high-pass.
      Image bg(c.w, c.h, 1, PixelType::f32), ours = im;
      if (with_background) {
        for (float& v : bg.samples<float>()) v = u(rng);
        for (std::size_t i = 0; i < bg.samples<float>().size(); ++i)
          ours.samples<float>()[i] += bg.samples<float>()[i];
      }
      flatten_signal(ours, with_background ? bg : Image(), c.block);
      cv::Mat m(c.h, c.w, CV_32F, im.samples<float>().data()), coarse, mean;
      const int bw = std::max(1, (c.w + c.block / 2) / c.block);
      const int bh = std::max(1, (c.h + c.block / 2) / c.block);
      cv::resize(m, coarse, cv::Size(bw, bh), 0, 0, cv::INTER_AREA);
      cv::resize(coarse, mean, m.size(), 0, 0, cv::INTER_LINEAR);
      double worst = 0.0;
      for (int y = 0; y < c.h; ++y)
        for (int x = 0; x < c.w; ++x)
          worst = std::max(worst, std::abs(static_cast<double>(ours.at<float>(x, y)) -
                                           (im.at<float>(x, y) - mean.at<float>(y, x))));
      // Values up to 400: float rounding is a few 10⁻⁵; a wrong weight or stretch is far more.
      EXPECT_LT(worst, 1e-3) << c.w << "x" << c.h << " / " << c.block << " " << with_background;
    }
  }
  Image ramp(256, 64, 1, PixelType::f32);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 256; ++x) ramp.at<float>(x, y) = 0.5f * x + 0.25f * y;
  flatten_signal(ramp, Image(), 16);
  for (int y = 8; y < 56; ++y) {
    for (int x = 8; x < 248; ++x) EXPECT_NEAR(ramp.at<float>(x, y), 0.0f, 1e-3) << x << " " << y;
  }
}

// The sampled frames held in one block (SignalStack, as the pipeline holds them): each frame
// its own stretch of the block, and the same background as from separate images, to the bit.
TEST(Preprocess, SignalStackHoldsFramesApartAndGivesTheSameBackground) {
  const int w = 37, h = 11, n = 13;  // not a multiple of the median's 128-pixel tiles
  SignalStack stack(w, h, n);
  std::vector<Image> frames;
  std::mt19937 rng(4);
  std::uniform_int_distribution<int> level(0, 255);
  for (int k = 0; k < n; ++k) {
    Image rgb(w, h, 3, PixelType::u8);
    for (std::uint8_t& v : rgb.samples<std::uint8_t>()) v = static_cast<std::uint8_t>(level(rng));
    frames.push_back(tracer_signal(rgb, TracerKind::blue));
    tracer_signal(rgb, TracerKind::blue, stack.frame(k));
  }
  for (int k = 0; k < n; ++k) {
    const auto held = stack.frame(k), own = frames[k].samples<float>();
    EXPECT_TRUE(std::equal(held.begin(), held.end(), own.begin(), own.end())) << k;
  }
  for (BackgroundKind kind : {BackgroundKind::median, BackgroundKind::minimum}) {
    const Image a = temporal_background(stack, kind), b = temporal_background(frames, kind);
    const auto sa = a.samples<float>(), sb = b.samples<float>();
    EXPECT_TRUE(std::equal(sa.begin(), sa.end(), sb.begin(), sb.end()));
  }
}

// The 0-1 principle (Knuth, TAOCP vol. 3, §5.3.4): a comparator network that sorts every
// sequence of zeros and ones sorts everything. Checked exhaustively on 16 wires.
TEST(Preprocess, BatcherNetworkSortsEveryZeroOneSequence) {
  EXPECT_EQ(batcher_sorting_network(64).size(), 543u);  // (p² − p + 4)·2^(p − 2) − 1, p = 6
  for (std::size_t n : {1u, 2u, 4u, 8u, 16u}) {
    const auto network = batcher_sorting_network(n);
    for (std::uint32_t bits = 0; bits < (1u << n); ++bits) {
      std::vector<int> v(n);
      for (std::size_t i = 0; i < n; ++i) v[i] = (bits >> i) & 1;
      for (const auto& [i, j] : network) {
        ASSERT_LT(i, j);
        if (v[i] > v[j]) std::swap(v[i], v[j]);
      }
      ASSERT_TRUE(std::is_sorted(v.begin(), v.end())) << n << " wires, input " << bits;
    }
  }
}

// The tiled network median against nth_element pixel by pixel, for counts that are and are not
// powers of two, with ties, on an image whose size is not a multiple of the tile.
TEST(Preprocess, MedianBackgroundIsNthElementsForAnyCount) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> level(0, 40);  // few levels: many ties
  for (std::size_t m : {1u, 2u, 3u, 8u, 9u, 33u, 64u, 65u}) {
    std::vector<Image> frames;
    for (std::size_t k = 0; k < m; ++k) {
      Image f(37, 11, 1, PixelType::f32);
      for (float& v : f.samples<float>()) v = 0.5f * static_cast<float>(level(rng)) - 3.0f;
      frames.push_back(std::move(f));
    }
    const Image bg = temporal_background(frames, BackgroundKind::median);
    std::vector<float> column(m);
    for (std::size_t i = 0; i < bg.samples<float>().size(); ++i) {
      for (std::size_t k = 0; k < m; ++k) column[k] = frames[k].samples<float>()[i];
      std::nth_element(column.begin(), column.begin() + static_cast<std::ptrdiff_t>(m / 2),
                       column.end());
      ASSERT_EQ(bg.samples<float>()[i], column[m / 2]) << m << " frames, pixel " << i;
    }
  }
}

}  // namespace
}  // namespace chutelab::ptv
