// End-to-end: run the built program and check exit codes and the one-line error contract.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "../core/test_dir.hpp"
#include "chutelab/core/hdf5.hpp"
#include "chutelab/core/version.hpp"

namespace chutelab {
namespace {

using chutelab::testing::TempDir;

struct Result {
  int exit_code;
  std::string out;
  std::string err;
};

Result run(const std::string& args, const TempDir& dir) {
  const auto out_path = dir / "stdout.txt";
  const auto err_path = dir / "stderr.txt";
  const std::string cmd =
      std::string(CHUTELAB_EXE) + " " + args + " >" + out_path.string() + " 2>" + err_path.string();
  const int status = std::system(cmd.c_str());
  const auto slurp = [](const std::filesystem::path& p) {
    std::ifstream in(p);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  };
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(out_path), slurp(err_path)};
}

TEST(Cli, VersionAndHelpExitZero) {
  TempDir dir;
  const Result v = run("--version", dir);
  EXPECT_EQ(v.exit_code, 0);
  EXPECT_NE(v.out.find(version_string()), std::string::npos) << v.out;
  const Result h = run("--help", dir);
  EXPECT_EQ(h.exit_code, 0);
  EXPECT_NE(h.out.find("info"), std::string::npos);
  EXPECT_NE(h.out.find("--threads"), std::string::npos);
  const Result sub = run("info --help", dir);
  EXPECT_EQ(sub.exit_code, 0);
  EXPECT_NE(sub.out.find("input"), std::string::npos);
}

TEST(Cli, UserErrorsAreOneLineAndExitOne) {
  TempDir dir;
  const std::string missing = (dir / "missing.h5").string();
  const Result r = run("info " + missing, dir);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.err, "chutelab info: error: no such file (" + missing + ")\n");

  const Result bad_flag = run("info --no-such-flag x", dir);
  EXPECT_EQ(bad_flag.exit_code, 1);
  EXPECT_EQ(bad_flag.err.rfind("chutelab info: error: ", 0), 0u) << bad_flag.err;
  EXPECT_EQ(std::count(bad_flag.err.begin(), bad_flag.err.end(), '\n'), 1);

  const Result bad_threads = run("--threads 0 info x", dir);
  EXPECT_EQ(bad_threads.exit_code, 1);
  EXPECT_EQ(run("no-such-command", dir).exit_code, 1);
  EXPECT_EQ(run("", dir).exit_code, 1);  // no command: help, but nothing was done
}

TEST(Cli, InfoListsAnHdf5File) {
  TempDir dir;
  const auto path = dir / "f.h5";
  {
    H5Writer out(path);
    out.write<double>("a/b", std::vector<double>{1, 2, 3}, {3}, {"m/s", "a speed"});
    out.write_provenance("");
    out.commit();
  }
  const Result r = run("--threads 1 info " + path.string() + " --quiet", dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("b  float64 (3) [m/s]  a speed"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("@command_line = "), std::string::npos) << r.out;
}

}  // namespace
}  // namespace chutelab
