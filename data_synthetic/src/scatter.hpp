#pragma once
// Beads scattered without overlaps in a box (random sequential addition with a cell grid), the
// starting state of the analytic scenes. Private to data_synthetic.
#include <Eigen/Core>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

namespace chutelab::synth {

// Up to `target` centres in [lo, hi] (a flat box when lo.y() == hi.y()) at least `diameter`
// apart; gives up after 30·target attempts, so a crowded box yields fewer.
std::vector<Eigen::Vector3d> scatter_spheres(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                                             double diameter, std::size_t target,
                                             std::mt19937_64& rng);

// The most beads a scene may hold (docs/synthetic.md "Limits"): a 1080 × 170 px view of the rig
// holds about 10^4; a million leaves room and keeps the scene's memory near 100 MB.
inline constexpr double kMaxSceneBeads = 1e6;

// The bead count a scene asks for, checked before anything is placed: a UserError naming `what`
// when it exceeds kMaxSceneBeads (a flow speed of 1e30 m/s asks for 10^33).
std::size_t checked_bead_count(double count, const std::string& what);

// Tracer choice by a hash of the id (splitmix64), so a bead keeps its colour in every frame.
bool tracer_of(std::int64_t id, std::uint64_t seed, double fraction);

}  // namespace chutelab::synth
