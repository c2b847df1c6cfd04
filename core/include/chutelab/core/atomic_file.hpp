#pragma once
// Every output is written under a temporary name (NAME.tmp) and renamed when complete, so an
// interrupted or failed run never leaves a truncated file under the real name (DESIGN.md).

#include <filesystem>
#include <fstream>
#include <span>

namespace chutelab {

std::filesystem::path temporary_path(const std::filesystem::path& final_path);

// Renames tmp → final; a failure is a UserError naming the final path.
void rename_into_place(const std::filesystem::path& tmp, const std::filesystem::path& final_path);

void write_bytes_atomically(const std::filesystem::path& final_path, std::span<const char> bytes);

// A text output stream (CSV, XDMF) that appears under its name only after commit().
class AtomicTextFile {
 public:
  explicit AtomicTextFile(std::filesystem::path final_path);
  ~AtomicTextFile();
  AtomicTextFile(const AtomicTextFile&) = delete;
  AtomicTextFile& operator=(const AtomicTextFile&) = delete;

  std::ostream& stream() { return out_; }
  void commit();

 private:
  std::filesystem::path final_path_;
  std::filesystem::path tmp_path_;
  std::ofstream out_;
  bool committed_ = false;
};

}  // namespace chutelab
