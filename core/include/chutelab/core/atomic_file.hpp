#pragma once
// Every output is written under a temporary name (NAME.tmp) and renamed when complete, so an
// interrupted or failed run never leaves a truncated file under the real name (DESIGN.md).

#include <filesystem>
#include <fstream>
#include <span>
#include <string>

namespace chutelab {

std::filesystem::path temporary_path(const std::filesystem::path& final_path);

// "disk full" for ENOSPC, else the OS's text for the error number.
std::string os_error_text(int error);

// Renames tmp → final; a failure is a UserError naming the final path.
void rename_into_place(const std::filesystem::path& tmp, const std::filesystem::path& final_path);

void write_bytes_atomically(const std::filesystem::path& final_path, std::span<const char> bytes);

// A text output stream (CSV, XDMF) that appears under its name only after commit().
class AtomicTextFile {
 public:
  explicit AtomicTextFile(std::filesystem::path final_path, std::ios::openmode mode = {});
  ~AtomicTextFile();
  AtomicTextFile(const AtomicTextFile&) = delete;
  AtomicTextFile& operator=(const AtomicTextFile&) = delete;

  std::ostream& stream() { return out_; }
  void commit();   // finish() then publish()
  void finish();   // flush and close; a write error (disk full) is a UserError naming the file
  void publish();  // rename into place

 private:
  std::filesystem::path final_path_;
  std::filesystem::path tmp_path_;
  std::ofstream out_;
  bool committed_ = false;
};

}  // namespace chutelab
