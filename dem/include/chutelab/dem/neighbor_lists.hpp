#pragma once
// The neighbour lists of a system (HOOMD's NeighborList), with the tangential springs they
// carry. Two lists:
// - the Verlet list: each pair once, at its lower index, within 2·r_max + skin at its build
//   (CSR over particle indices, partners ascending, with each entry's owner); rebuilt with a
//   sort by cell when a particle may have moved half the skin;
// - the near list: its pairs within 2·r_max + near skin, in the same order, with the tangential
//   spring of each pair seen from its lower index; rebuilt from the Verlet list when a particle
//   has moved half the near skin. Only the near list is scanned each step: most Verlet pairs are
//   far apart.
// A rebuild sorts the particles by cell (indices change; ids do not), and the springs follow
// their pairs through the permutation, or by id pair across additions, removals and restores.

#include <array>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "chutelab/dem/config.hpp"
#include "chutelab/dem/pair_scan.hpp"
#include "chutelab/dem/particle_data.hpp"

namespace chutelab::dem {

// The tangential spring of a pair in contact, each pair once (id_a < id_b, the spring seen from
// a; b's copy is its exact negation).
struct PairSpring {
  std::int64_t id_a, id_b;
  Vec3 spring;
};

struct ListSettings {
  std::array<PeriodicAxis, 3> periodic;
  double max_radius_m = 0.0;
  double skin_m = 0.0;
  double near_skin_m = 0.0;
  std::vector<std::uint8_t> fixed;  // per species: fixed particles never pair with each other
};

// The near list, ordered by (owner, partner), owner < partner.
struct NearList {
  std::vector<std::uint32_t> owner, partner;
  std::vector<double> sx, sy, sz;

  std::size_t size() const { return owner.size(); }
  Vec3 spring(std::size_t e) const { return {sx[e], sy[e], sz[e]}; }
  void set_spring(std::size_t e, Vec3 s) {
    sx[e] = s.x;
    sy[e] = s.y;
    sz[e] = s.z;
  }
  // The first entry owned by particle i or a later one.
  std::size_t begin_of(std::size_t i) const;
  std::size_t find(std::uint32_t a, std::uint32_t b) const;  // size() if absent
  void resize(std::size_t n);
  void swap(NearList& other);
};

struct CellSort;  // neighbor_lists.cpp: a sort by cell, for the Verlet-list build

class NeighborLists {
 public:
  explicit NeighborLists(ListSettings settings);

  bool valid() const { return valid_; }
  const ListSettings& settings() const { return s_; }
  // Sorts the particles by cell (permuting p), builds both lists at the new positions and puts
  // the springs back on their pairs.
  void rebuild(ParticleData& p, std::size_t walls);
  // A new near list from the (still valid) Verlet list; particles moved at most `travelled`
  // since the last build of either list.
  void rebuild_near(const ParticleData& p, double travelled);
  // Before particles are added or removed: the springs are held by id pair, and the lists are
  // invalid until the next rebuild.
  void hold_springs_by_id(const ParticleData& p);
  // A checkpoint's springs, put on their pairs at the next rebuild.
  void restore_springs(const std::vector<PairSpring>& springs);
  std::vector<PairSpring> pair_springs(const ParticleData& p) const;

  // The bound on any particle's travel since the Verlet list was built, before the near list's.
  double outer_travel() const { return outer_travel_; }
  // Positions at the last build of either list, for the displacement check.
  const std::vector<double>& reference(int axis) const {
    return ref_[static_cast<std::size_t>(axis)];
  }
  NearList& near() { return near_; }
  const NearList& near() const { return near_; }
  // Pairs (owner, partner) over the particles' positions and periods, tested at `cut`.
  PairSelect select(const ParticleData& p, const std::uint32_t* owner, const std::uint32_t* partner,
                    double cut) const;
  std::array<double, 3> period() const;

 private:
  CellSort sort_by_cell(ParticleData& p, std::size_t walls) const;
  void build_verlet_list(const ParticleData& p, const CellSort& sorted);
  void build_near_list(const ParticleData& p);
  void save_reference_positions(const ParticleData& p);

  ListSettings s_;
  bool valid_ = false;
  std::vector<std::uint32_t> nbr_offset_, nbr_index_, nbr_owner_;  // the Verlet list
  NearList near_, prev_;  // prev_: the last near list, while merging (capacity kept)
  double outer_travel_ = 0.0;
  std::array<std::vector<double>, 3> ref_;
  // Springs carried across additions, removals and restores, by directed id pair.
  std::unordered_map<std::uint64_t, Vec3> carried_;
};

}  // namespace chutelab::dem
