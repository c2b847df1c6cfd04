#include "chutelab/data_synthetic/calibration_plate.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace chutelab::synth {
namespace {

TEST(CalibrationPlate, HasFiveBySixtyTwoDotsAndThreeMarkers) {
  const CalibrationPlate plate;
  const auto dots = plate_dots(plate, 0.019, Eigen::Vector3d::Zero());
  ASSERT_EQ(dots.size(), 310u);
  int markers = 0;
  for (const auto& d : dots) {
    markers += d.marker;
    EXPECT_EQ(d.centre.y(), 0.019);
  }
  EXPECT_EQ(markers, 3);
  // 16 mm pitch, the origin dot on the centreline at z_centre.
  EXPECT_NEAR(dots[1].centre.z() - dots[0].centre.z(), 0.016, 1e-15);
  // Row 0 nearest the left wall (+x): rows count towards −x.
  EXPECT_NEAR(dots[62].centre.x() - dots[0].centre.x(), -0.016, 1e-15);
  const auto& origin = dots[2 * 62 + 30];
  EXPECT_TRUE(origin.marker);
  EXPECT_NEAR(origin.centre.x(), 0.0, 1e-15);
  EXPECT_NEAR(origin.centre.z(), 0.45, 1e-15);
}

TEST(CalibrationPlate, DotCentroidsAreTheirProjectedCentres) {
  // 0.5 m above the plate with a distorting lens: dots 11 px across. The darkness-weighted
  // centroid of each dot must be the image of its centre (issue acceptance: 0.05 px).
  CameraIntrinsics in;
  in.width_px = 400;
  in.height_px = 160;
  in.cx_px = 199.5;
  in.cy_px = 79.5;
  in.k1 = -0.15;
  in.p1 = 0.001;
  const PinholeCamera cam(in, look_at({0.0, 0.5, 0.45}, {0.0, 0.0, 0.45}, {1.0, 0.0, 0.0}));
  const RayTable rays(cam, 6);
  const CalibrationPlate plate;
  const Eigen::Vector3d offset(0.0003, -0.0002, 0.0004);  // positioning error (§4.3)
  RenderOptions o;
  o.type = PixelType::u16;
  const Image image = render_plate(rays, plate, 0.034, offset, o);
  int checked = 0;
  double marker_area = 0.0, dot_area = 0.0;
  for (const auto& d : plate_dots(plate, 0.034, offset)) {
    const auto p = cam.project(d.centre);
    if (!p || p->x() < 12 || p->y() < 12 || p->x() > in.width_px - 13 || p->y() > in.height_px - 13)
      continue;
    const double plate_level = plate.plate_rgb * 65535.0;
    double sw = 0, sx = 0, sy = 0;
    const int cx = static_cast<int>(std::lround(p->x())),
              cy = static_cast<int>(std::lround(p->y()));
    for (int y = cy - 11; y <= cy + 11; ++y) {
      for (int x = cx - 11; x <= cx + 11; ++x) {
        const double dark = std::max(0.0, plate_level - image.at<std::uint16_t>(x, y));
        sw += dark;
        sx += dark * x;
        sy += dark * y;
      }
    }
    const Eigen::Vector2d centroid(sx / sw, sy / sw);
    EXPECT_LT((centroid - *p).norm(), 0.05) << "dot " << d.row << "," << d.column;
    (d.marker ? marker_area : dot_area) = sw;
    ++checked;
  }
  EXPECT_GT(checked, 10);
  // A marker (6 mm) darkens (6/4)² = 2.25 times the area of a dot (4 mm), near the origin.
  EXPECT_NEAR(marker_area / dot_area, 2.25, 0.25);
}

}  // namespace
}  // namespace chutelab::synth
