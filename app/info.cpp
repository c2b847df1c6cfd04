// chutelab info FILE: what an HDF5 file or an image sequence holds.
#include <iostream>
#include <string>

#include "chutelab/core/describe.hpp"
#include "commands.hpp"

namespace chutelab::app {

Action add_info_command(CLI::App& sub) {
  auto input = std::make_shared<std::string>();
  sub.add_option("input", *input,
                 "An HDF5 file of chutelab, an image, a directory of images, a glob or a "
                 "multi-page TIFF")
      ->required();
  return [input] { std::cout << describe_input(*input); };
}

}  // namespace chutelab::app
