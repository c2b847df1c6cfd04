#pragma once
// DEM case files (TOML; every key in docs/dem.md). The reader validates everything before a
// run starts: unknown keys, wrong types and out-of-range values are UserErrors naming the key,
// file and line with the allowed range, as are overlapping initial particles and a time step
// above tc/20.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "chutelab/core/case_file.hpp"
#include "chutelab/dem/chute.hpp"
#include "chutelab/dem/system.hpp"

namespace chutelab::dem {

struct OutputOptions {
  double snapshot_interval_s = 0.01;  // RUN.h5 snapshots
  // Snapshots at a camera's timing: 0 for evenly spaced ones; > 0 for PIV double frames, a
  // second snapshot this long after each regular one (1.2 ms at 100 Hz on the rig, §2.2).
  double double_frame_dt_s = 0.0;
  double checkpoint_interval_s = 0.0;  // 0: only the final checkpoint
};

struct DemCase {
  SystemConfig system;
  std::vector<ParticleInit> particles;  // with a rough chute's fixed beads
  // A chute case ([chute], [inflow], [outflow]): its walls are in `system` already.
  std::optional<ChuteOptions> chute;
  std::optional<InflowOptions> inflow;
  std::optional<OutflowOptions> outflow;
  double duration_s = 1.0;
  OutputOptions output;
  std::string text;    // the case file, recorded in the run file
  std::string source;  // its path, for messages
};

DemCase read_dem_case(const std::filesystem::path& path);
DemCase parse_dem_case(const std::string& text, const std::string& source_name);

// Initial particles from a CSV `id,species,x,y,z,vx,vy,vz,wx,wy,wz` (SI, species by name).
std::vector<ParticleInit> read_particle_csv(const std::filesystem::path& path,
                                            const std::vector<Species>& species);

// Limits on a starting state (docs/dem.md "Limits"): beyond them a run is a mistake, not physics.
inline constexpr std::size_t kMaxParticles = 20'000'000;
// Engine state per particle: 0.6 kB measured on a loose lattice; contacts and lists of a dense
// bed add to it. Runs needing more than 80 % of the machine's memory are refused up front.
inline constexpr double kBytesPerParticle = 1000.0;
inline constexpr double kMaxCoordinate_m = 1e4;
inline constexpr double kMaxSpeed_m_s = 1e3;
inline constexpr double kMaxSpin_rad_s = 1e6;

// The first pair of particles overlapping by more than 1 % of the smaller radius, if any
// (touching particles at rest overlap by the weight they carry, far less than that), with
// periodic images.
struct Overlap {
  std::int64_t id_a, id_b;
  double overlap_m;
};
std::optional<Overlap> find_initial_overlap(const std::vector<ParticleInit>& particles,
                                            const std::vector<Species>& species,
                                            const std::array<PeriodicAxis, 3>& periodic = {});

// How deep a sphere reaches into a wall, beyond 1 % of its radius (a centre behind a plane
// within its extents counts: the particle is outside the chute).
struct WallPenetration {
  std::string wall;
  double depth_m;
};
std::optional<WallPenetration> wall_penetration(const SystemConfig& config, Vec3 position,
                                                double radius);

// What is wrong with a starting state, if anything: too many particles, non-finite or absurd
// positions, speeds and spins, particles outside the periodic box, inside a wall, or
// overlapping (across periodic boundaries too).
std::optional<std::string> initial_state_problem(const std::vector<ParticleInit>& particles,
                                                 const SystemConfig& config);

}  // namespace chutelab::dem
