#include "chutelab/core/atomic_file.hpp"

#include <system_error>

#include "chutelab/core/error.hpp"

namespace chutelab {

std::filesystem::path temporary_path(const std::filesystem::path& final_path) {
  std::filesystem::path tmp = final_path;
  tmp += ".tmp";
  return tmp;
}

void rename_into_place(const std::filesystem::path& tmp, const std::filesystem::path& final_path) {
  std::error_code ec;
  std::filesystem::rename(tmp, final_path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw UserError("cannot write output: " + ec.message(), final_path.string());
  }
}

void write_bytes_atomically(const std::filesystem::path& final_path, std::span<const char> bytes) {
  const auto tmp = temporary_path(final_path);
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw UserError("cannot open output for writing", final_path.string());
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) {
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      throw UserError("write failed", final_path.string());
    }
  }
  rename_into_place(tmp, final_path);
}

AtomicTextFile::AtomicTextFile(std::filesystem::path final_path)
    : final_path_(std::move(final_path)), tmp_path_(temporary_path(final_path_)) {
  out_.open(tmp_path_, std::ios::trunc);
  if (!out_) throw UserError("cannot open output for writing", final_path_.string());
}

AtomicTextFile::~AtomicTextFile() {
  if (!committed_) {
    out_.close();
    std::error_code ec;
    std::filesystem::remove(tmp_path_, ec);
  }
}

void AtomicTextFile::commit() {
  out_.close();
  if (!out_) throw UserError("write failed", final_path_.string());
  rename_into_place(tmp_path_, final_path_);
  committed_ = true;
}

}  // namespace chutelab
