#pragma once
// Image sequences (§4.5): pairing of frames, per-pair fields over the whole run (OpenMP over
// pairs), time averages of the valid vectors, and ensemble correlation.

#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "chutelab/core/image_io.hpp"
#include "chutelab/piv/multipass.hpp"

namespace chutelab {
class Progress;
}

namespace chutelab::piv {

// How frames form pairs: `ab` (1-2, 3-4: the rig's double frames), `consecutive` (1-2, 2-3),
// `skip:N` (frame i with frame i + N, for every i).
struct Pairing {
  enum class Kind { ab, consecutive, skip } kind = Kind::ab;
  int skip = 1;
};
std::optional<Pairing> pairing_from_string(const std::string& text);
std::string to_string(const Pairing& pairing);
std::vector<std::pair<std::size_t, std::size_t>> make_pairs(std::size_t frames,
                                                            const Pairing& pairing);

// Mean, standard deviation and count of the valid vectors (status 0) per node; masked,
// rejected and replaced vectors are left out. Nodes without any valid vector have NaN means.
//
// The standard uncertainty of each mean (Sciacchitano & Wieneke 2016, Meas. Sci. Technol. 27
// 084006): U² = max(s², ⟨σᵢ²⟩) / N_eff, with s the sample standard deviation, σᵢ the pairs'
// own uncertainties and N_eff = N / (1 + 2 Σₖ ρₖ) the effective number of independent samples,
// ρₖ the autocorrelation of the node's valid values at lag k (lags count valid vectors),
// summed up to the first ρₖ ≤ 0 (a simplified initial positive sequence; Geyer 1992 sums
// pairs), and N_eff kept in [1, N]. The larger variance stands because the sample variance of
// a few pairs can fall below the measurement noise it contains. With one vector, U is its σ;
// without pair uncertainties (--uncertainty off), U = s/√N_eff.
struct TimeAverage {
  Grid2D grid;
  std::vector<double> mean_u, mean_v, std_u, std_v;
  std::vector<double> sigma_mean_u, sigma_mean_v;  // px; NaN without a valid vector
  std::vector<double> effective_samples;           // N_eff (the smaller of u's and v's)
  std::vector<std::int32_t> count;
};
TimeAverage time_average(const std::vector<PivField>& fields);

// N_eff of a series (above), in [1, N]; 0 for an empty series.
double effective_sample_count(std::span<const double> series);

struct SequenceOptions {
  Pairing pairing;
  bool ensemble = false;  // ensemble correlation instead of (not besides) per-pair fields
  std::size_t first_pair = 0;
  std::size_t max_pairs = 0;  // 0: all pairs
};

struct SequenceResult {
  std::vector<std::pair<std::size_t, std::size_t>> frames;  // frame indices of each pair
  std::vector<PivField> pairs;  // per-pair fields (empty for ensemble correlation)
  TimeAverage average;          // of `pairs`, or of the single ensemble field
  std::optional<PivField> ensemble;
};

// Processes a sequence: preprocessing (with the background and dry-region texture from a first
// pass over the frames where the options need them), then every pair or the ensemble.
SequenceResult process_sequence(const ImageSequence& sequence, const PivOptions& options,
                                const SequenceOptions& sequence_options,
                                const PixelMask& static_mask, Progress* progress);

}  // namespace chutelab::piv
