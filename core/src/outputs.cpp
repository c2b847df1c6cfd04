#include "chutelab/core/outputs.hpp"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <system_error>

#include "chutelab/core/atomic_file.hpp"
#include "chutelab/core/error.hpp"

namespace chutelab {
namespace {

namespace fs = std::filesystem;

// The path with links and dots resolved as far as it exists, for comparing paths.
fs::path resolved(const fs::path& p) {
  std::error_code ec;
  fs::path r = fs::weakly_canonical(fs::absolute(p, ec), ec);
  return ec ? p.lexically_normal() : r;
}

std::optional<FieldError> check_folder_writable(const fs::path& folder, const std::string& field) {
  std::error_code ec;
  const fs::path dir = folder.empty() ? fs::path(".") : folder;
  if (!fs::exists(dir, ec))
    return FieldError{field, "folder '" + dir.string() + "' does not exist"};
  if (!fs::is_directory(dir, ec))
    return FieldError{field, "'" + dir.string() + "' is not a folder"};
  if (::access(dir.c_str(), W_OK | X_OK) != 0) {
    return FieldError{field,
                      "cannot write in folder '" + dir.string() + "': " + std::strerror(errno)};
  }
  return std::nullopt;
}

}  // namespace

std::optional<FieldError> check_output_files(const std::vector<NamedPath>& inputs,
                                             const std::vector<NamedPath>& outputs) {
  std::vector<fs::path> seen;
  for (const NamedPath& in : inputs) {
    if (!in.path.empty()) seen.push_back(resolved(in.path));
  }
  const std::size_t input_count = seen.size();
  for (const NamedPath& out : outputs) {
    if (out.path.empty()) continue;
    const std::string name = "'" + out.path.string() + "'";
    std::error_code ec;
    if (fs::is_directory(out.path, ec)) {
      return FieldError{out.field, name + " is a folder; give a file name"};
    }
    // A device or pipe would be replaced by the rename that commits the output.
    if (fs::exists(out.path, ec) && !fs::is_regular_file(out.path, ec)) {
      return FieldError{out.field, name + " is not a regular file (a device or pipe?)"};
    }
    if (auto e = check_folder_writable(out.path.parent_path(), out.field)) return e;
    const fs::path r = resolved(out.path);
    fs::path r_tmp = r;
    r_tmp += ".tmp";
    for (std::size_t k = 0; k < seen.size(); ++k) {
      if (seen[k] == r || seen[k] == r_tmp) {
        return FieldError{out.field, name + " would overwrite " +
                                         (k < input_count ? "an input" : "another output")};
      }
    }
    seen.push_back(r);
  }
  return std::nullopt;
}

std::optional<FieldError> check_output_folder(const NamedPath& folder, const ReplaceOption& replace,
                                              const std::vector<NamedPath>& inputs) {
  if (folder.path.empty()) return FieldError{folder.field, "no output folder given"};
  std::error_code ec;
  fs::path p = folder.path.lexically_normal();
  if (!p.has_filename()) p = p.parent_path();
  const std::string name = "'" + folder.path.string() + "'";
  if (auto e = check_folder_writable(p.parent_path(), folder.field)) return e;
  const fs::path r = resolved(p);
  for (const NamedPath& in : inputs) {
    if (in.path.empty()) continue;
    const fs::path ri = resolved(in.path);
    const auto end = std::mismatch(r.begin(), r.end(), ri.begin(), ri.end()).first;
    if (end == r.end()) {
      return FieldError{folder.field, name + " holds an input ('" + in.path.string() +
                                          "'), which writing the folder would replace"};
    }
  }
  if (fs::exists(p, ec)) {
    if (!fs::is_directory(p, ec)) {
      return FieldError{folder.field, name + " exists and is not a folder"};
    }
    if (!replace.enabled && !fs::is_empty(p, ec)) {
      return FieldError{replace.field,
                        name +
                            " is not empty (an earlier run's files would mix with these); "
                            "give a new folder, or ask for it to be replaced"};
    }
  }
  return std::nullopt;
}

void OutputSet::add(std::function<void()> finish, std::function<void()> publish) {
  finish_.push_back(std::move(finish));
  publish_.push_back(std::move(publish));
}

void OutputSet::commit() {
  for (auto& f : finish_) f();
  for (auto& p : publish_) p();
}

StagedFolder::StagedFolder(fs::path final_path, bool replace)
    : final_path_(std::move(final_path)), replace_(replace) {
  if (!final_path_.has_filename()) final_path_ = final_path_.parent_path();
  tmp_path_ = temporary_path(final_path_);
  std::error_code ec;
  fs::remove_all(tmp_path_, ec);  // a folder an interrupted run left
  if (!fs::create_directories(tmp_path_, ec) || ec) {
    throw UserError("cannot create folder: " + ec.message(), tmp_path_.string());
  }
}

StagedFolder::~StagedFolder() {
  if (published_) return;
  std::error_code ec;
  fs::remove_all(tmp_path_, ec);
}

void StagedFolder::publish() {
  std::error_code ec;
  fs::path old;
  if (fs::exists(final_path_, ec)) {
    if (!replace_ && !fs::is_empty(final_path_, ec)) {
      throw UserError("folder appeared during the run; not replaced", final_path_.string());
    }
    // A name no user picks, so that no folder of theirs is touched but the one replaced.
    old = final_path_;
    old += ".replaced-" + std::to_string(::getpid());
    if (fs::exists(old, ec)) throw UserError("exists; not replaced", old.string());
    fs::rename(final_path_, old, ec);
    if (ec) throw UserError("cannot replace folder: " + ec.message(), final_path_.string());
  }
  fs::rename(tmp_path_, final_path_, ec);
  if (ec) {
    std::error_code back;
    if (!old.empty()) fs::rename(old, final_path_, back);
    throw UserError("cannot write output: " + ec.message(), final_path_.string());
  }
  published_ = true;
  if (!old.empty()) fs::remove_all(old, ec);
}

}  // namespace chutelab
