#include "chutelab/piv/sequence.hpp"

#include <gtest/gtest.h>

#include "chutelab/piv/status.hpp"
#include "piv_test_util.hpp"

namespace chutelab::piv {
namespace {

using Pairs = std::vector<std::pair<std::size_t, std::size_t>>;

TEST(Pairing, AbConsecutiveAndSkip) {
  EXPECT_EQ(make_pairs(7, *pairing_from_string("ab")), (Pairs{{0, 1}, {2, 3}, {4, 5}}));
  EXPECT_EQ(make_pairs(4, *pairing_from_string("consecutive")), (Pairs{{0, 1}, {1, 2}, {2, 3}}));
  EXPECT_EQ(make_pairs(5, *pairing_from_string("skip:2")), (Pairs{{0, 2}, {1, 3}, {2, 4}}));
  EXPECT_TRUE(make_pairs(1, Pairing{}).empty());
  for (const char* bad : {"", "abc", "skip:", "skip:0", "skip:-1", "skip:x"}) {
    EXPECT_EQ(pairing_from_string(bad), std::nullopt) << bad;
  }
  EXPECT_EQ(to_string(*pairing_from_string("skip:3")), "skip:3");
}

TEST(TimeAverage, AveragesOnlyValidVectors) {
  const Grid2D g{2, 1, 0, 0, 1, 1};
  std::vector<PivField> fields(3);
  const double u[3][2] = {{1.0, 5.0}, {2.0, 99.0}, {3.0, 7.0}};
  const std::uint32_t st[3][2] = {{0, 0}, {0, kFailedMedian | kReplaced}, {0, 0}};
  for (int p = 0; p < 3; ++p) {
    fields[p].field = VectorField2D::zeros(g);
    for (int k = 0; k < 2; ++k) {
      fields[p].field.u[k] = u[p][k];
      fields[p].field.status[k] = st[p][k];
    }
  }
  const TimeAverage a = time_average(fields);
  EXPECT_EQ(a.count, (std::vector<std::int32_t>{3, 2}));
  EXPECT_DOUBLE_EQ(a.mean_u[0], 2.0);
  EXPECT_DOUBLE_EQ(a.mean_u[1], 6.0);  // the replaced 99 is left out
  EXPECT_DOUBLE_EQ(a.std_u[0], 1.0);   // sample standard deviation of 1, 2, 3
  EXPECT_DOUBLE_EQ(a.std_u[1], std::sqrt(2.0));
}

TEST(Ensemble, RecoversTheFieldWhereSinglePairsAreTooSparse) {
  // 0.006 particles per pixel: ~1.5 particles per 16 px window, too few for one pair; summed
  // over 24 pairs the correlation planes hold ~36 particle pairs per window.
  constexpr int w = 192, h = 128, pairs = 24;
  const auto truth = [](double, double y) { return std::array<double, 2>{2.4 + 0.01 * y, -0.7}; };
  std::vector<chutelab::testing::ImagePair> images;
  for (int p = 0; p < pairs; ++p) {
    chutelab::testing::ParticleImageOptions io;
    io.width = w;
    io.height = h;
    io.density_ppp = 0.006;
    io.seed = 500 + p;
    images.push_back(chutelab::testing::make_particle_pair(io, truth));
  }
  PivProcessor piv(PivOptions{}, w, h);
  const PivField ensemble = piv.process_ensemble(
      pairs,
      [&](std::size_t k, std::vector<float>& a, std::vector<float>& b) {
        a = images[k].a;
        b = images[k].b;
      },
      {}, nullptr);
  const ErrorStats e = field_errors(ensemble.field, truth);
  std::vector<PivField> singles;
  for (const auto& im : images) singles.push_back(piv.process_pair(im.a, im.b));
  const TimeAverage mean = time_average(singles);
  VectorField2D averaged = VectorField2D::zeros(mean.grid);
  for (std::size_t k = 0; k < averaged.size(); ++k) {
    averaged.u[k] = mean.mean_u[k];
    averaged.v[k] = mean.mean_v[k];
    averaged.status[k] = mean.count[k] > 0 ? 0u : kMasked;
  }
  const ErrorStats e_mean = field_errors(averaged, truth);
  std::printf("ensemble rms %.4f (%zu vectors); mean of single pairs rms %.4f\n", e.rms, e.count,
              e_mean.rms);
  EXPECT_GT(e.count, 0.95 * ensemble.field.size());
  EXPECT_LE(e.rms, 0.05);              // as good as a dense single pair
  EXPECT_LT(e.rms, 0.5 * e_mean.rms);  // and far better than averaging sparse pairs
}

}  // namespace
}  // namespace chutelab::piv
