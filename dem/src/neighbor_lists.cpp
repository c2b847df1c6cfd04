#include "chutelab/dem/neighbor_lists.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "chutelab/core/error.hpp"
#include "chutelab/dem/work_split.hpp"

namespace chutelab::dem {
namespace {

std::uint64_t pair_key(std::int64_t a, std::int64_t b) {
  return (static_cast<std::uint64_t>(a) << 32) ^ static_cast<std::uint64_t>(b);
}

}  // namespace

// A cell grid over the particles: periodic axes exactly tile their period, the others span
// the particles' bounding box. Cells are at least the list cutoff wide.
struct CellGrid {
  std::array<int, 3> n{1, 1, 1};
  std::array<double, 3> lo{0, 0, 0};
  std::array<double, 3> size{1, 1, 1};
  std::array<bool, 3> periodic{false, false, false};

  int coord(int axis, double v) const {
    const int c = static_cast<int>(std::floor((v - lo[axis]) / size[axis]));
    return std::clamp(c, 0, n[axis] - 1);
  }
  std::size_t index(int cx, int cy, int cz) const {
    return (static_cast<std::size_t>(cz) * n[1] + cy) * n[0] + cx;
  }
  std::size_t count() const { return static_cast<std::size_t>(n[0]) * n[1] * n[2]; }
};

// The outcome of a sort by cell, for the Verlet-list build that follows it.
struct CellSort {
  CellGrid grid;
  std::vector<std::size_t> cell;          // each (sorted) particle's cell
  std::vector<std::uint32_t> start;       // cell c holds particles [start[c], start[c + 1])
  std::vector<std::uint32_t> new_of_old;  // the new index of each old one
};

namespace {

CellGrid make_cell_grid(const ParticleData& p, const std::array<PeriodicAxis, 3>& periodic,
                        double cutoff) {
  CellGrid g;
  const std::vector<double>* coords[3] = {&p.x, &p.y, &p.z};
  for (int a = 0; a < 3; ++a) {
    g.periodic[a] = periodic[a].enabled;
    if (periodic[a].enabled) {
      g.lo[a] = periodic[a].lo;
      g.n[a] = std::max(1, static_cast<int>(std::floor(periodic[a].length() / cutoff)));
      g.size[a] = periodic[a].length() / g.n[a];
    } else if (!coords[a]->empty()) {
      const auto [mn, mx] = std::minmax_element(coords[a]->begin(), coords[a]->end());
      g.lo[a] = *mn;
      // Cap the cell count: a few particles far away must not allocate a huge grid.
      g.n[a] = std::clamp(static_cast<int>(std::floor((*mx - *mn) / cutoff)) + 1, 1, 4096);
      g.size[a] = std::max(cutoff, (*mx - *mn) / g.n[a] * (1.0 + 1e-12));
    }
  }
  // Cap the cells at a few per particle in all: particles spread along three open axes (a bed
  // blown apart) would otherwise ask for 4096³ cells. Wider cells only cost list-build time.
  const double cap = std::max(4096.0, 4.0 * static_cast<double>(p.size()));
  for (int round = 0; round < 8 && static_cast<double>(g.count()) > cap; ++round) {
    for (int a = 0; a < 3; ++a) {
      if (g.periodic[a] || g.n[a] == 1) continue;
      const int n = std::max(1, g.n[a] / 2);
      g.size[a] *= static_cast<double>(g.n[a]) / n;
      g.n[a] = n;
    }
  }
  return g;
}

}  // namespace

void NeighborLists::hold_springs_by_id(const ParticleData& p) {
  if (!valid_) return;  // they are in carried_ already
  carried_.clear();
  for (const PairSpring& s : pair_springs(p)) {
    carried_[pair_key(s.id_a, s.id_b)] = s.spring;
    carried_[pair_key(s.id_b, s.id_a)] = -s.spring;
  }
  valid_ = false;
}

std::vector<PairSpring> NeighborLists::pair_springs(const ParticleData& p) const {
  std::vector<PairSpring> out;
  const auto nonzero = [](const Vec3& v) { return v.x != 0.0 || v.y != 0.0 || v.z != 0.0; };
  if (!valid_) {
    for (const auto& [key, spring] : carried_) {
      const auto a = static_cast<std::int64_t>(key >> 32);
      const auto b = static_cast<std::int64_t>(key & 0xffffffffu);
      if (a < b && nonzero(spring)) out.push_back({a, b, spring});
    }
  } else {
    // Every spring of a contact is in the near list, each pair once, at its lower index.
    for (std::size_t e = 0; e < near_.owner.size(); ++e) {
      const std::uint32_t i = near_.owner[e], j = near_.partner[e];
      const Vec3 spring = near_.spring(e);
      if (!nonzero(spring)) continue;
      if (p.id[i] < p.id[j]) {
        out.push_back({p.id[i], p.id[j], spring});
      } else {
        out.push_back({p.id[j], p.id[i], -spring});
      }
    }
  }
  std::sort(out.begin(), out.end(), [](const PairSpring& a, const PairSpring& b) {
    return a.id_a != b.id_a ? a.id_a < b.id_a : a.id_b < b.id_b;
  });
  return out;
}

void NeighborLists::rebuild(ParticleData& p, std::size_t walls) {
  // Springs of the old near list by old particle index; after the sort they are put into the
  // new one through the permutation (a hash by ids is only needed when particles were added,
  // removed or restored, see carried_).
  struct OldSpring {
    std::uint32_t i, j;
    Vec3 spring;
  };
  std::vector<OldSpring> old;
  if (valid_) {
    for (std::size_t e = 0; e < near_.owner.size(); ++e) {
      const Vec3 s = near_.spring(e);
      if (s.x != 0.0 || s.y != 0.0 || s.z != 0.0) {
        old.push_back({near_.owner[e], near_.partner[e], s});
      }
    }
    carried_.clear();
  }
  const CellSort sorted = sort_by_cell(p, walls);
  const std::vector<std::uint32_t>& new_of_old = sorted.new_of_old;
  build_verlet_list(p, sorted);
  build_near_list(p);
  // The new list holds each pair at its lower new index, either way round from the old one.
  // Each pair is once in the list: the loop writes distinct entries.
#pragma omp parallel for schedule(static) if (old.size() > kParallelMin)
  for (const OldSpring& o : old) {
    std::uint32_t a = new_of_old[o.i], b = new_of_old[o.j];
    Vec3 s = o.spring;
    if (a > b) {
      std::swap(a, b);
      s = -s;
    }
    const std::size_t e = near_.find(a, b);
    if (e < near_.owner.size()) near_.set_spring(e, s);  // always, for a touching pair
  }
  if (!carried_.empty()) {
    for (std::size_t e = 0; e < near_.owner.size(); ++e) {
      const auto it = carried_.find(pair_key(p.id[near_.owner[e]], p.id[near_.partner[e]]));
      if (it != carried_.end()) near_.set_spring(e, it->second);
    }
  }
  carried_.clear();
  save_reference_positions(p);
  outer_travel_ = 0.0;
  valid_ = true;
}

// A new near list from the (still valid) Verlet list at the current positions. Both lists are
// ordered by (owner, partner), so the springs carry over in one merge; a pair that left the
// near list is apart, and its spring is zero.
void NeighborLists::rebuild_near(const ParticleData& p, double travelled) {
  // The old list goes to the scratch arrays (their capacity is kept: no allocation per build).
  near_.swap(prev_);
  build_near_list(p);
  const auto key = [](std::uint32_t owner, std::uint32_t partner) {
    return static_cast<std::uint64_t>(owner) << 32 | partner;
  };
  const std::size_t n = p.size();
  const int threads = n > kParallelMin ? omp_get_max_threads() : 1;
#pragma omp parallel num_threads(threads)
  {
    // Each thread merges the entries of a range of owners.
    const auto t = static_cast<std::size_t>(omp_get_thread_num());
    const auto lo = static_cast<std::uint32_t>(n * t / threads);
    const auto hi = static_cast<std::uint32_t>(n * (t + 1) / threads);
    const auto first = [](const std::vector<std::uint32_t>& owners, std::uint32_t i) {
      return static_cast<std::size_t>(std::lower_bound(owners.begin(), owners.end(), i) -
                                      owners.begin());
    };
    std::size_t o = first(prev_.owner, lo);
    const std::size_t o_end = first(prev_.owner, hi), e_end = first(near_.owner, hi);
    for (std::size_t e = first(near_.owner, lo); e < e_end; ++e) {
      const std::uint64_t k = key(near_.owner[e], near_.partner[e]);
      while (o < o_end && key(prev_.owner[o], prev_.partner[o]) < k) ++o;
      if (o < o_end && key(prev_.owner[o], prev_.partner[o]) == k) {
        near_.sx[e] = prev_.sx[o];
        near_.sy[e] = prev_.sy[o];
        near_.sz[e] = prev_.sz[o];
      }
    }
  }
  save_reference_positions(p);
  outer_travel_ += travelled;
}

// The positions the next displacement check measures from.
void NeighborLists::save_reference_positions(const ParticleData& p) {
  const std::size_t n = p.size();
  for (auto& r : ref_) r.resize(n);
#pragma omp parallel for schedule(static) if (n > kParallelMin)
  for (std::size_t i = 0; i < n; ++i) {
    ref_[0][i] = p.x[i];
    ref_[1][i] = p.y[i];
    ref_[2][i] = p.z[i];
  }
}

std::size_t NearList::find(std::uint32_t a, std::uint32_t b) const {
  for (std::size_t e = begin_of(a); e < owner.size() && owner[e] == a; ++e) {
    if (partner[e] == b) return e;
  }
  return owner.size();
}

std::size_t NearList::begin_of(std::size_t i) const {
  return static_cast<std::size_t>(
      std::lower_bound(owner.begin(), owner.end(), static_cast<std::uint32_t>(i)) - owner.begin());
}

void NearList::resize(std::size_t n) {
  for (auto* v : {&owner, &partner}) v->resize(n);
  for (auto* v : {&sx, &sy, &sz}) v->resize(n);
}

void NearList::swap(NearList& other) {
  owner.swap(other.owner);
  partner.swap(other.partner);
  sx.swap(other.sx);
  sy.swap(other.sy);
  sz.swap(other.sz);
}

NeighborLists::NeighborLists(ListSettings settings) : s_(std::move(settings)) {}

std::array<double, 3> NeighborLists::period() const {
  std::array<double, 3> period{};
  for (int a = 0; a < 3; ++a) {
    period[a] = s_.periodic[a].enabled ? s_.periodic[a].length() : 0.0;
  }
  return period;
}

void NeighborLists::restore_springs(const std::vector<PairSpring>& springs) {
  carried_.clear();
  for (const PairSpring& s : springs) {
    carried_[pair_key(s.id_a, s.id_b)] = s.spring;
    carried_[pair_key(s.id_b, s.id_a)] = -s.spring;  // the exact negation, as in the run
  }
  valid_ = false;
}

CellSort NeighborLists::sort_by_cell(ParticleData& p, std::size_t walls) const {
  const std::size_t n = p.size();
  const double cutoff = 2.0 * s_.max_radius_m + s_.skin_m;
  CellSort sorted;
  const CellGrid& g = sorted.grid = make_cell_grid(p, s_.periodic, cutoff);
  std::vector<std::size_t> cell(n);
#pragma omp parallel for schedule(static) if (n > kParallelMin)
  for (std::size_t i = 0; i < n; ++i) {
    cell[i] = g.index(g.coord(0, p.x[i]), g.coord(1, p.y[i]), g.coord(2, p.z[i]));
  }
  // Stable counting sort: the order depends only on positions and the previous order.
  std::vector<std::uint32_t>& start = sorted.start;
  start.assign(g.count() + 1, 0);
  for (std::size_t i = 0; i < n; ++i) ++start[cell[i] + 1];
  std::partial_sum(start.begin(), start.end(), start.begin());
  std::vector<std::size_t> order(n);
  {
    std::vector<std::uint32_t> next(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < n; ++i) order[next[cell[i]]++] = i;
  }
  p.permute(order, walls);
  sorted.cell.resize(n);
  sorted.new_of_old.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    sorted.cell[k] = cell[order[k]];
    sorted.new_of_old[order[k]] = static_cast<std::uint32_t>(k);
  }
  return sorted;
}

// The Verlet list of the particles just sorted: each cell is a range of indices.
void NeighborLists::build_verlet_list(const ParticleData& p, const CellSort& sorted) {
  const std::size_t n = p.size();
  const double cutoff = 2.0 * s_.max_radius_m + s_.skin_m;
  const CellGrid& g = sorted.grid;
  const std::vector<std::uint32_t>& cell_start = sorted.start;
  const std::vector<std::size_t>& cell = sorted.cell;
  // Neighbouring cells of a cell, wrapped and without duplicates (a periodic axis of two cells
  // reaches the same cell both ways), in ascending index order so that partners come out
  // sorted: each axis' coordinates ascending, combined z-major like the index.
  const auto neighbour_cells = [&](std::size_t c, std::size_t* out) {
    const int at[3] = {static_cast<int>(c % g.n[0]), static_cast<int>((c / g.n[0]) % g.n[1]),
                       static_cast<int>(c / (static_cast<std::size_t>(g.n[0]) * g.n[1]))};
    int coords[3][3], counts[3];
    for (int a = 0; a < 3; ++a) {
      int m = 0;
      for (int d = -1; d <= 1; ++d) {
        int q = at[a] + d;
        if (q < 0 || q >= g.n[a]) {
          if (!g.periodic[a]) continue;
          q = (q + g.n[a]) % g.n[a];
        }
        if (std::find(coords[a], coords[a] + m, q) == coords[a] + m) coords[a][m++] = q;
      }
      for (int u = 1; u < m; ++u) {  // at most three: insertion sort (std::sort trips GCC 12's
        for (int v = u; v > 0 && coords[a][v - 1] > coords[a][v]; --v) {  // -Warray-bounds)
          std::swap(coords[a][v - 1], coords[a][v]);
        }
      }
      counts[a] = m;
    }
    int count = 0;
    for (int iz = 0; iz < counts[2]; ++iz) {
      for (int iy = 0; iy < counts[1]; ++iy) {
        for (int ix = 0; ix < counts[0]; ++ix) {
          out[count++] = g.index(coords[0][ix], coords[1][iy], coords[2][iz]);
        }
      }
    }
    return count;
  };
  // One pass in parallel: each thread collects the partners of a contiguous range of particles,
  // which then go into the list in order.
  const PairSelect within = select(p, nullptr, nullptr, cutoff);
  const int threads = n > kParallelMin ? omp_get_max_threads() : 1;
  nbr_offset_.assign(n + 1, 0);
#pragma omp parallel num_threads(threads)
  {
    const auto t = static_cast<std::size_t>(omp_get_thread_num());
    const std::size_t lo = n * t / threads, hi = n * (t + 1) / threads;
    // The thread's own vector, not one of a shared array: their headers would share a cache
    // line, written at every resize (that made two threads slower than one).
    std::vector<std::uint32_t> mine;
    mine.reserve((hi - lo) * 8);
    // Particles are sorted by cell: the neighbour cells of the last particle's cell are
    // mostly those of this one.
    std::size_t cells[27];
    std::size_t cells_of = std::numeric_limits<std::size_t>::max();
    int nc = 0;
    for (std::size_t i = lo; i < hi; ++i) {
      const bool fixed_i = s_.fixed[p.species[i]] != 0;
      if (cell[i] != cells_of) {
        cells_of = cell[i];
        nc = neighbour_cells(cells_of, cells);
      }
      const std::size_t before = mine.size();
      // Half list: the pair belongs to its lower index, so cells sorted before this particle's
      // are skipped whole.
      std::uint32_t from[27], to[27];
      int ranges = 0;
      std::size_t room = kSelectPadding;
      for (int c = 0; c < nc; ++c) {
        from[ranges] = std::max(cell_start[cells[c]], static_cast<std::uint32_t>(i + 1));
        to[ranges] = cell_start[cells[c] + 1];
        if (from[ranges] >= to[ranges]) continue;
        room += to[ranges] - from[ranges];
        ++ranges;
      }
      mine.resize(before + room);
      std::size_t m =
          select_in_ranges(within, from, to, ranges, p.x[i], p.y[i], p.z[i], &mine[before]);
      if (fixed_i) {  // fixed particles never interact with each other
        const auto first = mine.begin() + static_cast<std::ptrdiff_t>(before);
        m = static_cast<std::size_t>(
            std::remove_if(first, first + static_cast<std::ptrdiff_t>(m),
                           [&](std::uint32_t j) { return s_.fixed[p.species[j]] != 0; }) -
            first);
      }
      mine.resize(before + m);
      nbr_offset_[i + 1] = static_cast<std::uint32_t>(mine.size() - before);
    }
#pragma omp barrier
#pragma omp single
    {
      std::partial_sum(nbr_offset_.begin(), nbr_offset_.end(), nbr_offset_.begin());
      nbr_index_.resize(nbr_offset_[n]);
      nbr_owner_.resize(nbr_offset_[n]);
    }
    std::copy(mine.begin(), mine.end(), nbr_index_.begin() + nbr_offset_[lo]);
    for (std::size_t i = lo; i < hi; ++i) {
      std::fill(nbr_owner_.begin() + nbr_offset_[i], nbr_owner_.begin() + nbr_offset_[i + 1],
                static_cast<std::uint32_t>(i));
    }
  }
}

PairSelect NeighborLists::select(const ParticleData& p, const std::uint32_t* owner,
                                 const std::uint32_t* partner, double cut) const {
  PairSelect s;
  s.x = p.x.data();
  s.y = p.y.data();
  s.z = p.z.data();
  s.count = p.size();
  s.owner = owner;
  s.partner = partner;
  s.period = period();
  s.cut2 = cut * cut;
  return s;
}

// The near list: the Verlet list's pairs within 2·r_max + near skin now, in list order, with
// zero springs. Built in parallel over the threads' ranges of owners, each a vector select.
void NeighborLists::build_near_list(const ParticleData& p) {
  const std::size_t n = p.size();
  const int threads = n > kParallelMin ? omp_get_max_threads() : 1;
  const PairSelect within =
      select(p, nbr_owner_.data(), nbr_index_.data(), 2.0 * s_.max_radius_m + s_.near_skin_m);
  std::vector<std::vector<std::uint32_t>> found(static_cast<std::size_t>(threads));
  std::vector<std::size_t> start(static_cast<std::size_t>(threads) + 1, 0);
#pragma omp parallel num_threads(threads)
  {
    const auto t = static_cast<std::size_t>(omp_get_thread_num());
    const std::size_t k0 = nbr_offset_[n * t / threads], k1 = nbr_offset_[n * (t + 1) / threads];
    std::vector<std::uint32_t>& mine = found[t];
    mine.resize(k1 - k0 + kSelectPadding);
    mine.resize(select_pairs(within, k0, k1, mine.data()));
    start[t + 1] = mine.size();
#pragma omp barrier
#pragma omp single
    {
      std::partial_sum(start.begin(), start.end(), start.begin());
      near_.resize(start.back());
    }
    for (std::size_t q = 0; q < mine.size(); ++q) {
      const std::size_t e = start[t] + q;
      near_.owner[e] = nbr_owner_[mine[q]];
      near_.partner[e] = nbr_index_[mine[q]];
      near_.sx[e] = near_.sy[e] = near_.sz[e] = 0.0;
    }
  }
}

}  // namespace chutelab::dem
