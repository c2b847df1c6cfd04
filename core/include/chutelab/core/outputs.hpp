#pragma once
// The outputs of one command (DESIGN.md "Errors"): every path checked before the work starts,
// and all files committed together at the end, so that a failed command leaves none of them
// under its real name.

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "chutelab/core/field_error.hpp"

namespace chutelab {

// A path and the options field that holds it ("out_h5", "case_path").
struct NamedPath {
  std::filesystem::path path;
  std::string field;
};

// Refuses, naming the output's field: an output that is a folder, whose folder does not exist or
// cannot be written to, and an output that is one of the inputs or another output (compared
// after resolving links; NAME.tmp counts as NAME). Empty paths are skipped.
std::optional<FieldError> check_output_files(const std::vector<NamedPath>& inputs,
                                             const std::vector<NamedPath>& outputs);

// An output folder (synth's frames): the same checks, and an existing folder that is not empty
// is refused unless `replace` is set (that error names the replace option's field); an input
// inside the folder, which replacing it would delete, is refused too.
struct ReplaceOption {
  bool enabled = false;
  std::string field;
};
std::optional<FieldError> check_output_folder(const NamedPath& folder, const ReplaceOption& replace,
                                              const std::vector<NamedPath>& inputs = {});

// Outputs finished but not yet renamed into place. Each step of a command adds its output's
// finish (close, flush: may fail) and publish (rename); commit() finishes them all, then
// publishes them all.
class OutputSet {
 public:
  void add(std::function<void()> finish, std::function<void()> publish);
  void commit();

 private:
  std::vector<std::function<void()>> finish_, publish_;
};

// A folder written under NAME.tmp/ and renamed into place by publish(); with `replace`, an
// existing folder of that name is swapped out and removed only after the new one is in place.
class StagedFolder {
 public:
  StagedFolder(std::filesystem::path final_path, bool replace);
  ~StagedFolder();  // without publish(): removes the temporary folder
  StagedFolder(const StagedFolder&) = delete;
  StagedFolder& operator=(const StagedFolder&) = delete;

  const std::filesystem::path& path() const { return tmp_path_; }  // where to write
  const std::filesystem::path& final_path() const { return final_path_; }
  void publish();

 private:
  std::filesystem::path final_path_, tmp_path_;
  bool replace_;
  bool published_ = false;
};

}  // namespace chutelab
