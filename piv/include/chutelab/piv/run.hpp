#pragma once
// `chutelab piv`: one pair or a sequence, from files to result files. The program parses its
// flags into PivRunOptions and calls run_piv; the end-to-end tests call it the same way.

#include <optional>
#include <string>

#include "chutelab/core/field_error.hpp"

#include "chutelab/piv/output.hpp"
#include "chutelab/piv/sequence.hpp"

namespace chutelab::piv {

struct PivRunOptions {
  std::string frame_a;  // pair mode: two image files …
  std::string frame_b;
  std::string sequence;  // … or sequence mode: a directory, glob or multi-page TIFF
  SequenceOptions sequence_options;
  std::string mask;              // static mask image (nonzero = excluded), or empty
  std::string out_h5;            // result file (HDF5), or empty
  std::string out_csv;           // CSV of the pair's field, or of the sequence's time average
  bool csv_uncertainty = false;  // add the columns sigma_u,sigma_v to the CSV
  PhysicalUnits units;
  PivOptions piv;
};

// Everything checked before any work: the PIV options, the units, inputs and outputs (an output
// that is a folder, in a missing folder, or the same file as an input or the other output).
std::optional<FieldError> validate(const PivRunOptions& options);

// The options as TOML text, recorded as the `parameters` attribute of the HDF5 file.
std::string describe_options(const PivRunOptions& options);

// What the run did, for the program's summary line.
struct PivRunSummary {
  std::size_t pairs = 0;
  std::size_t vectors_per_pair = 0;
  double valid_fraction = 0.0;  // of unmasked vectors, over all pairs
  double seconds = 0.0;
};

// Validates (a UserError naming the field), runs and writes all outputs together at the end.
PivRunSummary run_piv(const PivRunOptions& options);

}  // namespace chutelab::piv
