#include "chutelab/core/atomic_file.hpp"

#include <cerrno>
#include <cstring>
#include <system_error>

#include "chutelab/core/error.hpp"

namespace chutelab {

std::filesystem::path temporary_path(const std::filesystem::path& final_path) {
  std::filesystem::path tmp = final_path;
  tmp += ".tmp";
  return tmp;
}

std::string os_error_text(int error) {
  if (error == ENOSPC || error == EDQUOT) return "disk full";
  if (error == 0) return "write failed";
  return std::strerror(error);
}

void rename_into_place(const std::filesystem::path& tmp, const std::filesystem::path& final_path) {
  std::error_code ec;
  std::filesystem::rename(tmp, final_path, ec);
  if (ec) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw UserError("cannot write output: " + os_error_text(ec.value()), final_path.string());
  }
}

void write_bytes_atomically(const std::filesystem::path& final_path, std::span<const char> bytes) {
  AtomicTextFile out(final_path, std::ios::binary);
  out.stream().write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.commit();
}

AtomicTextFile::AtomicTextFile(std::filesystem::path final_path, std::ios::openmode mode)
    : final_path_(std::move(final_path)), tmp_path_(temporary_path(final_path_)) {
  errno = 0;
  out_.open(tmp_path_, std::ios::out | std::ios::trunc | mode);
  if (!out_) {
    const int error = errno;
    std::error_code ec;
    std::filesystem::remove(tmp_path_, ec);
    throw UserError("cannot open output for writing: " + os_error_text(error),
                    final_path_.string());
  }
}

AtomicTextFile::~AtomicTextFile() {
  if (!committed_) {
    out_.close();
    std::error_code ec;
    std::filesystem::remove(tmp_path_, ec);
  }
}

void AtomicTextFile::finish() {
  if (!out_.is_open()) return;
  errno = 0;
  out_.flush();
  const int flush_error = errno;
  out_.close();
  if (!out_) {
    throw UserError("cannot write output: " + os_error_text(flush_error ? flush_error : errno),
                    final_path_.string());
  }
}

void AtomicTextFile::publish() {
  rename_into_place(tmp_path_, final_path_);
  committed_ = true;
}

void AtomicTextFile::commit() {
  finish();
  publish();
}

}  // namespace chutelab
