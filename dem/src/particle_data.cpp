#include "chutelab/dem/particle_data.hpp"

#include <type_traits>

#include "chutelab/core/error.hpp"
#include "chutelab/dem/work_split.hpp"

namespace chutelab::dem {

void ParticleData::append(const ParticleInit& q, bool fixed, std::size_t walls) {
  const Vec3 v = fixed ? Vec3{} : q.velocity, w = fixed ? Vec3{} : q.angular_velocity;
  const double values[15] = {q.position.x, q.position.y, q.position.z, v.x, v.y, v.z, w.x, w.y,
                             w.z,          0.0,          0.0,          0.0, 0.0, 0.0, 0.0};
  for (int k = 0; k < kColumns; ++k) {
    visit_column(k, walls, [&](auto& column, std::size_t per) {
      using T = typename std::decay_t<decltype(column)>::value_type;
      if constexpr (std::is_same_v<T, double>) {
        column.push_back(values[k]);
      } else if constexpr (std::is_same_v<T, std::int32_t>) {
        column.push_back(q.species);
      } else if constexpr (std::is_same_v<T, std::int64_t>) {
        column.push_back(q.id);
      } else {
        column.insert(column.end(), per, Vec3{});
      }
    });
  }
}

void ParticleData::compact(const std::vector<std::uint8_t>& keep, std::size_t walls) {
  const std::size_t n = size();
  CHUTELAB_ASSERT(keep.size() == n);
  for (int k = 0; k < kColumns; ++k) {
    visit_column(k, walls, [&](auto& column, std::size_t per) {
      std::size_t out = 0;
      for (std::size_t i = 0; i < n; ++i) {
        if (!keep[i]) continue;
        for (std::size_t e = 0; e < per; ++e) column[out * per + e] = column[i * per + e];
        ++out;
      }
      column.resize(out * per);
    });
  }
}

void ParticleData::permute(const std::vector<std::size_t>& order, std::size_t walls) {
  const std::size_t n = size();
  CHUTELAB_ASSERT(order.size() == n);
  // One column per iteration, in parallel: the permutation is most of a sort by cell's time.
#pragma omp parallel for schedule(dynamic) if (n > kParallelMin)
  for (int k = 0; k < kColumns; ++k) {
    visit_column(k, walls, [&](auto& column, std::size_t per) {
      if (per == 0) return;
      const auto copy = column;
      for (std::size_t i = 0; i < n; ++i) {
        for (std::size_t e = 0; e < per; ++e) column[i * per + e] = copy[order[i] * per + e];
      }
    });
  }
}

}  // namespace chutelab::dem
