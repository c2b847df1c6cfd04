#pragma once
#include <string>

namespace chutelab {

// What `chutelab info` prints: for an HDF5 file its groups, datasets (shape, type, unit) and
// attributes; for an image or image sequence the frame count, size and pixel type.
std::string describe_input(const std::string& spec);

}  // namespace chutelab
