#pragma once
// The DEM run file format (docs/formats.md "DEM runs"): RUN.h5 with snapshots appended during
// the run and an XDMF sidecar RUN.xmf so ParaView opens the run directly; checkpoints in a
// file of their own; and the reader other libraries (data_synthetic, validate) use.

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "chutelab/core/atomic_file.hpp"
#include "chutelab/core/hdf5.hpp"
#include "chutelab/dem/case.hpp"
#include "chutelab/dem/system.hpp"

namespace chutelab::dem {

inline constexpr const char* kRunFormat = "chutelab-dem-run 2";
// 3: planes record two_sided, and chute runs their operations.
inline constexpr const char* kCheckpointFormat = "chutelab-dem-checkpoint 3";

class RunWriter {
 public:
  // Opens RUN.h5.tmp; the file and its .xmf sidecar appear under their names at publish().
  RunWriter(std::filesystem::path path, const DemCase& dem_case);
  void write_snapshot(const System& system);
  // A chute's feed and drain (group /chute): fed and drained mass over time, and every particle
  // that left, with where it lands on the burden surface (eq. 6.1–6.7). Either may be null.
  // rough_diameter_m: the rough beads' (0 for a smooth chute).
  void write_chute(const ChuteOptions& chute, double rough_diameter_m, const Inflow* inflow,
                   const Outflow* outflow, const OutflowOptions& drain, const FrameOptions& frame);
  // The HDF5 file itself (measurements are added after finish(), see H5Writer::reopen).
  H5Writer& h5() { return out_; }
  void finish();   // closes RUN.h5.tmp and writes RUN.xmf.tmp (a full disk: UserError)
  void publish();  // renames both into place
  void commit() {
    finish();
    publish();
  }
  std::size_t snapshots() const { return snapshots_.size(); }

 private:
  struct SnapshotInfo {
    std::string group;
    double time;
    std::size_t particles;
  };
  std::filesystem::path path_;
  H5Writer out_;
  std::optional<AtomicTextFile> xmf_;
  std::vector<SnapshotInfo> snapshots_;
  std::size_t first_index_ = 0;

 public:
  // Snapshot numbering continues across restarts.
  void set_first_index(std::size_t index) { first_index_ = index; }
};

// The sidecar's name: RUN.xmf next to RUN.h5.
std::filesystem::path xdmf_path(const std::filesystem::path& run_path);

// A chute run's operations in a checkpoint: their settings (a restart must have the same) and
// where the feed and the drain were.
struct ChuteCheckpoint {
  std::string settings;  // describe_operations
  std::optional<InflowState> inflow;
  double drained_kg = 0.0;
};

struct Checkpoint {
  ParticleData particles;
  double time = 0.0;
  std::uint64_t steps = 0;
  std::vector<System::PairSpring> springs;
  std::size_t next_snapshot = 0;
  double dt_s = 0.0;
  std::optional<ChuteCheckpoint> chute;
};

// Writes the full state (after System::prepare_checkpoint) into `out`, with the physics of the
// configuration (describe_physics) that a restart must match.
void write_checkpoint(H5Writer& out, const System& system, std::size_t next_snapshot,
                      const std::string& case_text, const ChuteCheckpoint* chute = nullptr);
// The same, committed under its name at once.
void write_checkpoint(const std::filesystem::path& path, const System& system,
                      std::size_t next_snapshot, const std::string& case_text,
                      const ChuteCheckpoint* chute = nullptr);
// Settings texts of "field = value" lines: a UserError "the case's <what> from the
// checkpoint's" naming the first line that differs ("physics differs").
void check_same_settings(const std::string& what, const std::string& written,
                         const std::string& now, const std::string& input);
// Reads a checkpoint and checks it fits the configuration: every physical setting (species,
// walls, contacts, periodic box, frame, dt, skin) must be the one it was written with, and a
// difference is a UserError naming the first setting that differs.
Checkpoint read_checkpoint(const std::filesystem::path& path, const SystemConfig& config);

// One snapshot as stored: particles in the engine's order at that time.
struct Snapshot {
  double time = 0.0;
  std::uint64_t step = 0;
  std::vector<std::int64_t> id;
  std::vector<std::int32_t> species;
  std::vector<double> position, velocity, angular_velocity;  // N×3, row-major
};

class RunReader {
 public:
  explicit RunReader(const std::filesystem::path& path);
  std::size_t snapshot_count() const { return groups_.size(); }
  Snapshot read(std::size_t index) const;
  double time(std::size_t index) const;  // of one snapshot, without reading its particles
  // The run's output.double_frame_dt (0: evenly spaced snapshots) and time step.
  double double_frame_dt_s() const { return double_frame_dt_s_; }
  double dt_s() const { return dt_s_; }
  const std::vector<Species>& species() const { return species_; }

 private:
  H5Reader in_;
  std::vector<std::string> groups_;
  double double_frame_dt_s_ = 0.0;
  double dt_s_ = 0.0;
  std::vector<Species> species_;
};

}  // namespace chutelab::dem
