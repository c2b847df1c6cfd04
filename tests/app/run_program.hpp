#pragma once
// Runs the built program as a user would, capturing its exit code and stderr.
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace chutelab::testing {

inline std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// `chutelab --quiet ARGS`; stderr goes to *err if given. One capture file per test process:
// ctest runs tests in parallel.
inline int run_chutelab(const std::string& args, std::string* err = nullptr) {
  const std::filesystem::path err_file =
      std::filesystem::temp_directory_path() /
      ("chutelab_cli_err_" + std::to_string(::getpid()) + ".txt");
  const std::string cmd =
      std::string(CHUTELAB_EXE) + " --quiet " + args + " 2>" + err_file.string();
  const int status = std::system(cmd.c_str());
  if (err) *err = read_text(err_file);
  std::filesystem::remove(err_file);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace chutelab::testing
