#pragma once
#include <string>

namespace chutelab {

// Version, git hash and build type of this build, fixed at configure time.
const char* version();
const char* git_hash();
const char* build_type();
// "chutelab 0.1.0 (git abc1234, Release)": what --version prints and files record.
std::string version_string();

}  // namespace chutelab
