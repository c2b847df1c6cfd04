#include "chutelab/core/outputs.hpp"

#include <unistd.h>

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

void check_folder_writable(const fs::path& folder, const std::string& input,
                           const fs::path& named) {
  std::error_code ec;
  const fs::path dir = folder.empty() ? fs::path(".") : folder;
  if (!fs::exists(dir, ec)) {
    throw UserError("folder '" + dir.string() + "' does not exist", input + " " + named.string());
  }
  if (!fs::is_directory(dir, ec)) {
    throw UserError("'" + dir.string() + "' is not a folder", input + " " + named.string());
  }
  if (::access(dir.c_str(), W_OK | X_OK) != 0) {
    throw UserError("cannot write in folder '" + dir.string() + "': " + std::strerror(errno),
                    input + " " + named.string());
  }
}

}  // namespace

void check_output_files(const std::vector<NamedPath>& inputs,
                        const std::vector<NamedPath>& outputs) {
  std::vector<fs::path> seen;
  for (const NamedPath& in : inputs) {
    if (!in.path.empty()) seen.push_back(resolved(in.path));
  }
  const std::size_t input_count = seen.size();
  for (const NamedPath& out : outputs) {
    if (out.path.empty()) throw UserError("the output path is empty", out.input);
    std::error_code ec;
    if (fs::is_directory(out.path, ec)) {
      throw UserError("is a folder; give a file name", out.input + " " + out.path.string());
    }
    check_folder_writable(out.path.parent_path(), out.input, out.path);
    const fs::path r = resolved(out.path);
    fs::path r_tmp = r;
    r_tmp += ".tmp";
    for (std::size_t k = 0; k < seen.size(); ++k) {
      if (seen[k] == r || seen[k] == r_tmp) {
        const bool is_input = k < input_count;
        throw UserError(std::string("output would overwrite ") +
                            (is_input ? "an input" : "another output") + " ('" + seen[k].string() +
                            "')",
                        out.input + " " + out.path.string());
      }
    }
    seen.push_back(r);
  }
}

void check_output_folder(const NamedPath& folder, bool replace) {
  if (folder.path.empty()) throw UserError("the output folder is empty", folder.input);
  std::error_code ec;
  const fs::path p = folder.path.lexically_normal();
  fs::path parent = p.has_filename() ? p.parent_path() : p.parent_path().parent_path();
  check_folder_writable(parent, folder.input, folder.path);
  if (fs::exists(p, ec)) {
    if (!fs::is_directory(p, ec)) {
      throw UserError("exists and is not a folder", folder.input + " " + folder.path.string());
    }
    if (!replace && !fs::is_empty(p, ec)) {
      throw UserError(
          "folder is not empty (frames of an earlier run would mix with this one's); give an "
          "empty or new folder, or --force to replace it",
          folder.input + " " + folder.path.string());
    }
  }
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
    old = final_path_;
    old += ".old";
    fs::remove_all(old, ec);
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
