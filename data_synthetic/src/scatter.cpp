#include "scatter.hpp"

#include <algorithm>
#include <cmath>

#include "chutelab/core/case_file.hpp"
#include "chutelab/core/error.hpp"

namespace chutelab::synth {

std::vector<Eigen::Vector3d> scatter_spheres(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                                             double d, std::size_t target, std::mt19937_64& rng) {
  const Eigen::Vector3d size = (hi - lo).cwiseMax(0.0);
  int n[3];
  for (int a = 0; a < 3; ++a) n[a] = std::max(1, static_cast<int>(size[a] / d));
  std::vector<std::vector<std::uint32_t>> cells(static_cast<std::size_t>(n[0]) * n[1] * n[2]);
  const auto cell_of = [&](const Eigen::Vector3d& p, int c[3]) {
    for (int a = 0; a < 3; ++a)
      c[a] = std::clamp(static_cast<int>((p[a] - lo[a]) / d), 0, n[a] - 1);
  };
  const auto flat = [&](int i, int j, int k) {
    return (static_cast<std::size_t>(k) * n[1] + j) * n[0] + i;
  };
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<Eigen::Vector3d> out;
  for (std::size_t attempt = 0; attempt < 30 * target && out.size() < target; ++attempt) {
    Eigen::Vector3d p;
    for (int a = 0; a < 3; ++a) p[a] = size[a] > 0.0 ? lo[a] + size[a] * unit(rng) : lo[a];
    int c[3];
    cell_of(p, c);
    bool free = true;
    for (int dk = -1; dk <= 1 && free; ++dk) {
      for (int dj = -1; dj <= 1 && free; ++dj) {
        for (int di = -1; di <= 1 && free; ++di) {
          const int i = c[0] + di, j = c[1] + dj, k = c[2] + dk;
          if (i < 0 || j < 0 || k < 0 || i >= n[0] || j >= n[1] || k >= n[2]) continue;
          for (std::uint32_t b : cells[flat(i, j, k)]) {
            if ((out[b] - p).squaredNorm() < d * d) free = false;
          }
        }
      }
    }
    if (!free) continue;
    cells[flat(c[0], c[1], c[2])].push_back(static_cast<std::uint32_t>(out.size()));
    out.push_back(p);
  }
  return out;
}

std::size_t checked_bead_count(double count, const std::string& what) {
  if (!(count <= kMaxSceneBeads)) {
    throw UserError(what + " number " + format_number(std::round(count)) + "; at most " +
                        format_number(kMaxSceneBeads),
                    "case file");
  }
  return static_cast<std::size_t>(std::max(0.0, count));
}

bool tracer_of(std::int64_t id, std::uint64_t seed, double fraction) {
  std::uint64_t z =
      static_cast<std::uint64_t>(id) + seed * 0x9e3779b97f4a7c15ULL + 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) * 0x1.0p-53 < fraction;
}

}  // namespace chutelab::synth
