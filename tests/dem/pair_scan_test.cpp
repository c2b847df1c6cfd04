// The pair scan (pair_scan.hpp): its fast path against the scalar reference, and both against
// a brute-force minimum-image distance, on a random periodic gas.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>
#include <tuple>
#include <vector>

#include "chutelab/dem/pair_scan.hpp"

namespace chutelab::dem {
namespace {

struct Candidate {
  std::uint32_t i, j, k;
  double dx, dy, dz, d2, sx, sy, sz;
};

// A half list of every pair within `cutoff` (minimum image), as the engine stores it: entries
// grouped by owner, owners ascending, partners above their owner.
struct RandomList {
  std::vector<double> x, y, z;
  std::vector<std::uint32_t> owner, partner;
  std::vector<double> sx, sy, sz;
  std::array<double, 3> period{0.02, 0.0, 0.03};  // periodic in x and z only
};

double image(double period, double d) {
  return period == 0.0 ? d : d - period * std::round(d / period);
}

RandomList random_list(int n, double cutoff, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  RandomList l;
  std::uniform_real_distribution<double> ux(0.0, 0.02), uy(0.0, 0.01), uz(0.0, 0.03),
      us(-1e-5, 1e-5);
  for (int i = 0; i < n; ++i) {
    l.x.push_back(ux(rng));
    l.y.push_back(uy(rng));
    l.z.push_back(uz(rng));
  }
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      const double dx = image(l.period[0], l.x[j] - l.x[i]);
      const double dy = l.y[j] - l.y[i];
      const double dz = image(l.period[2], l.z[j] - l.z[i]);
      if (dx * dx + dy * dy + dz * dz >= cutoff * cutoff) continue;
      l.owner.push_back(static_cast<std::uint32_t>(i));
      l.partner.push_back(static_cast<std::uint32_t>(j));
      l.sx.push_back(us(rng));
      l.sy.push_back(us(rng));
      l.sz.push_back(us(rng));
    }
  }
  return l;
}

PairSelect pair_select(const RandomList& l, double cut2) {
  PairSelect s;
  s.x = l.x.data();
  s.y = l.y.data();
  s.z = l.z.data();
  s.count = l.x.size();
  s.owner = l.owner.data();
  s.partner = l.partner.data();
  s.period = l.period;
  s.cut2 = cut2;
  return s;
}

// Runs a scan over the whole list in batches, as the force loop does.
template <typename Scan>
std::vector<Candidate> scan_all(RandomList& l, double cut2, Scan scan_fn) {
  const PairScan s{pair_select(l, cut2), l.sx.data(), l.sy.data(), l.sz.data()};
  auto batch = std::make_unique<ContactBatch>();
  std::vector<Candidate> out;
  for (std::size_t k = 0; k < l.owner.size();) {
    batch->size = 0;
    k = scan_fn(s, k, l.owner.size(), *batch);
    EXPECT_LE(batch->size, ContactBatch::kCapacity);
    for (int q = 0; q < batch->size; ++q) {
      out.push_back({batch->i[q], batch->j[q], batch->k[q], batch->dx[q], batch->dy[q],
                     batch->dz[q], batch->d2[q], batch->sx[q], batch->sy[q], batch->sz[q]});
    }
  }
  return out;
}

TEST(PairScan, FindsExactlyThePairsWithinTheCutAndZeroesTheRest) {
  const double r = 0.0015, cutoff = 2.0 * r + 0.0006, cut2 = 4.0 * r * r;
  // 600 particles at this density give about 5000 entries; in a uniform gas (3/3.6)³ ≈ 58 % of
  // them are within the cut.
  RandomList a = random_list(600, cutoff, 11);
  ASSERT_GT(a.owner.size(), 3000u);
  const RandomList before = a;
  RandomList b = a;
  const std::vector<Candidate> fast = scan_all(a, cut2, scan_pairs);
  const std::vector<Candidate> ref = scan_all(b, cut2, scan_pairs_scalar);
  ASSERT_EQ(fast.size(), ref.size());
  std::size_t next = 0;
  for (std::size_t c = 0; c < ref.size(); ++c) {
    const Candidate &f = fast[c], &s = ref[c];
    ASSERT_EQ(std::tie(f.i, f.j, f.k), std::tie(s.i, s.j, s.k)) << c;
    EXPECT_GE(s.k, next);  // list order
    next = s.k + 1;
    // The same subtraction and image; |d|² may differ in its last bit (contraction).
    EXPECT_EQ(f.dx, s.dx);
    EXPECT_EQ(f.dy, s.dy);
    EXPECT_EQ(f.dz, s.dz);
    EXPECT_NEAR(f.d2, s.d2, 1e-15 * s.d2);
    EXPECT_EQ(f.sx, before.sx[s.k]);  // the spring as it was
    EXPECT_EQ(f.sz, before.sz[s.k]);
  }
  // Against the brute force: a candidate is exactly an entry within the cut; the springs of
  // the others are zeroed and those of candidates left for the kernel.
  std::size_t c = 0, within = 0;
  for (std::size_t k = 0; k < before.owner.size(); ++k) {
    const std::uint32_t i = before.owner[k], j = before.partner[k];
    const double dx = image(before.period[0], before.x[j] - before.x[i]);
    const double dy = before.y[j] - before.y[i];
    const double dz = image(before.period[2], before.z[j] - before.z[i]);
    const bool in = dx * dx + dy * dy + dz * dz < cut2;
    within += in;
    if (in) {
      ASSERT_LT(c, ref.size());
      EXPECT_EQ(ref[c].k, k);
      EXPECT_NEAR(ref[c].dx, dx, 1e-15);
      EXPECT_NEAR(ref[c].dz, dz, 1e-15);
      ++c;
      EXPECT_EQ(a.sx[k], before.sx[k]);
      EXPECT_EQ(b.sy[k], before.sy[k]);
    } else {
      EXPECT_EQ(a.sx[k], 0.0);
      EXPECT_EQ(a.sy[k], 0.0);
      EXPECT_EQ(a.sz[k], 0.0);
      EXPECT_EQ(b.sx[k], 0.0);
    }
  }
  EXPECT_EQ(within, ref.size());
  EXPECT_GT(within, before.owner.size() / 4);  // both kinds of entry are well covered
  EXPECT_LT(within, before.owner.size() * 3 / 4);
  if (!scan_pairs_is_vectorised()) GTEST_SKIP() << "no AVX-512: the fast path is the reference";
}

// The near-list select over a list, and the Verlet-list select over cell ranges: both exactly
// the entries (particles) within the cut, in order, on both paths.
TEST(PairSelect, FindsExactlyTheEntriesWithinTheCut) {
  const double cutoff = 0.0036, cut2 = 0.0032 * 0.0032;
  const RandomList l = random_list(600, cutoff, 5);
  const PairSelect s = pair_select(l, cut2);
  const auto within = [&](std::uint32_t i, std::uint32_t j) {
    const double dx = image(l.period[0], l.x[j] - l.x[i]), dy = l.y[j] - l.y[i],
                 dz = image(l.period[2], l.z[j] - l.z[i]);
    return dx * dx + dy * dy + dz * dz < cut2;
  };
  std::vector<std::uint32_t> expected;
  for (std::size_t k = 0; k < l.owner.size(); ++k) {
    if (within(l.owner[k], l.partner[k])) expected.push_back(static_cast<std::uint32_t>(k));
  }
  ASSERT_GT(expected.size(), l.owner.size() / 4);
  ASSERT_LT(expected.size(), l.owner.size() * 3 / 4);
  // In two pieces, the first of an odd length, as the threads call it.
  for (const auto select : {select_pairs, select_pairs_scalar}) {
    std::vector<std::uint32_t> out(l.owner.size() + kSelectPadding);
    const std::size_t half = l.owner.size() / 2 + 3;
    std::size_t m = select(s, 0, half, out.data());
    m += select(s, half, l.owner.size(), out.data() + m);
    out.resize(m);
    EXPECT_EQ(out, expected);
  }
  // Around particle 7: every particle above it, in three ranges of lengths 1, 13 and the rest.
  const std::uint32_t from[3] = {8, 9, 22}, to[3] = {9, 22, static_cast<std::uint32_t>(600)};
  std::vector<std::uint32_t> near7;
  for (std::uint32_t j = 8; j < 600; ++j) {
    if (within(7, j)) near7.push_back(j);
  }
  ASSERT_GT(near7.size(), 3u);
  for (const auto select : {select_in_ranges, select_in_ranges_scalar}) {
    std::vector<std::uint32_t> out(600 + kSelectPadding);
    out.resize(select(s, from, to, 3, l.x[7], l.y[7], l.z[7], out.data()));
    EXPECT_EQ(out, near7);
  }
}

}  // namespace
}  // namespace chutelab::dem
