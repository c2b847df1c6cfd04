#include "chutelab/core/describe.hpp"

#include <filesystem>
#include <sstream>

#include "chutelab/core/hdf5.hpp"
#include "chutelab/core/image_io.hpp"

namespace chutelab {

std::string describe_input(const std::string& spec) {
  std::error_code ec;
  if (std::filesystem::is_regular_file(spec, ec)) {
    if (is_hdf5_file(spec)) return H5Reader(spec).describe();
  }
  const ImageSequence seq = ImageSequence::open(spec);
  const Image first = seq.read(0);
  std::ostringstream os;
  os << spec << "\n  " << seq.size() << (seq.size() == 1 ? " frame" : " frames") << ", "
     << seq.width() << " x " << seq.height() << " px, "
     << (first.channels() == 3 ? "RGB " : "gray ") << to_string(first.type())
     << "\n  first: " << seq.frame_name(0) << "\n  last:  " << seq.frame_name(seq.size() - 1)
     << "\n";
  return os.str();
}

}  // namespace chutelab
