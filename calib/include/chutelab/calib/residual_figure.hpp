#pragma once
// The residual figure of one camera (PNG beside CALIB.h5): its image with every used dot's
// reprojection residual drawn as an arrow, magnified so that the largest are about a pitch long,
// one colour per plate height; outliers as crosses. Drawn with OpenCV's imgproc.

#include <cstdint>
#include <vector>

#include "chutelab/calib/calibration_file.hpp"
#include "chutelab/core/image.hpp"

namespace chutelab::calib {

// `background`: one of the camera's calibration images (empty: a white canvas of the image size,
// or of the dots' extent when the size is unknown).
std::vector<unsigned char> residual_figure_png(const CalibratedCamera& camera,
                                               const std::vector<CalibratedView>& views,
                                               const Image& background);

}  // namespace chutelab::calib
