// Dot detection and plate indexing on rendered plates whose truth is the camera's projection.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <random>

#include "chutelab/calib/dots.hpp"
#include "chutelab/calib/plate_grid.hpp"
#include "chutelab/data_synthetic/calibration_plate.hpp"

namespace chutelab::calib {
namespace {

// A noise-free dot's contrast-weighted centroid is its projected centre to 0.05 px
// (tests/data_synthetic); the top-hat and threshold may add a little.
constexpr double kCentroidPx = 0.06;
// An ellipse fitted to a pixel outline is coarser: its points are whole pixels.
constexpr double kEllipsePx = 0.25;

// The rig's middle PTV camera (1024 × 128 px, 17 µm, 28 mm, 1.65 m): dots about 4 px across.
PinholeCamera rig_camera(double z_look = 0.45, double k1 = -0.02) {
  CameraIntrinsics in;
  in.pixel_pitch_m = 17e-6;
  in.width_px = 1024;
  in.height_px = 128;
  in.cx_px = 511.5;
  in.cy_px = 63.5;
  in.k1 = k1;
  return PinholeCamera(in, look_at({0.0, 1.65, z_look}, {0.0, 0.0, z_look}, {1.0, 0.0, 0.0}));
}

// 0.5 m above the plate: dots 11 px across, half the plate's length in view.
PinholeCamera close_camera(double z_look) {
  CameraIntrinsics in;
  in.width_px = 900;
  in.height_px = 140;
  in.cx_px = 449.5;
  in.cy_px = 69.5;
  in.k1 = -0.1;
  return PinholeCamera(in, look_at({0.0, 0.5, z_look}, {0.0, 0.0, z_look}, {1.0, 0.0, 0.0}));
}

Image render(const PinholeCamera& cam, const synth::CalibrationPlate& plate, bool noise,
             std::uint64_t seed = 3) {
  synth::RenderOptions o;
  o.type = PixelType::u16;
  o.supersampling = 4;
  if (noise) o.photons_at_full_scale = 2000, o.read_noise = 0.01;
  o.seed = seed;
  return synth::render_plate(synth::RayTable(cam, o.supersampling), plate, 0.019,
                             Eigen::Vector3d::Zero(), o);
}

Image inverted(const Image& image) {
  Image out = image;
  for (auto& v : out.samples<std::uint16_t>()) v = static_cast<std::uint16_t>(65535 - v);
  return out;
}

// Each accepted blob against the nearest true dot image; returns the largest distance.
double worst_centre_error(const DotDetection& d, const PinholeCamera& cam,
                          const synth::CalibrationPlate& plate, std::size_t* matched) {
  double worst = 0.0;
  *matched = 0;
  for (const Blob& b : d.blobs) {
    if (b.rejection != BlobRejection::none) continue;
    double best = INFINITY;
    for (const auto& dot : synth::plate_dots(plate, 0.019, Eigen::Vector3d::Zero()))
      best = std::min(best, (*cam.project(dot.centre) - b.centre_px).norm());
    worst = std::max(worst, best);
    ++*matched;
  }
  return worst;
}

TEST(DotDetection, CentresOfBothPolaritiesAndBothMethods) {
  const synth::CalibrationPlate plate;
  const PinholeCamera cam = close_camera(0.45);
  const Image dark = render(cam, plate, false);
  for (DotPolarity polarity : {DotPolarity::dark, DotPolarity::bright}) {
    for (CentreMethod method : {CentreMethod::centroid, CentreMethod::ellipse}) {
      DotDetectionOptions o;
      o.polarity = polarity;
      o.centre = method;
      const DotDetection d = detect_dots(polarity == DotPolarity::dark ? dark : inverted(dark), o);
      std::size_t matched = 0;
      const double worst = worst_centre_error(d, cam, plate, &matched);
      EXPECT_GT(matched, 50u);  // 20 columns × 3 rows in view
      EXPECT_LT(worst, method == CentreMethod::centroid ? kCentroidPx : kEllipsePx)
          << enum_to_string(polarity) << " " << enum_to_string(method);
    }
  }
}

TEST(DotDetection, DefaultOptionsAreValid) {
  EXPECT_FALSE(DotDetectionOptions{}.validate());
  DotDetectionOptions o;
  o.min_area_ratio = 1.5;
  ASSERT_TRUE(o.validate());
  EXPECT_EQ(o.validate()->field, "min_area_ratio");
}

// Every indexed dot is at the image of the plate dot it was given.
void expect_correctly_indexed(const DotDetection& d, const PlateIndexing& index,
                              const PinholeCamera& cam, const PlateLayout& layout,
                              double tolerance_px) {
  for (const IndexedDot& dot : index.dots) {
    const auto p = cam.project(layout.dot_position(dot.row, dot.column, 0.019));
    ASSERT_TRUE(p);
    EXPECT_LT((*p - d.blobs[dot.blob].centre_px).norm(), tolerance_px)
        << dot.row << "," << dot.column;
    EXPECT_EQ(dot.marker, layout.is_marker(dot.row, dot.column));
  }
}

TEST(PlateIndexing, TheRigViewThroughNoise) {
  const synth::CalibrationPlate plate;
  const PinholeCamera cam = rig_camera();
  const DotDetection d = detect_dots(render(cam, plate, true), {});
  const IndexingResult r = index_plate(d, plate.layout);
  ASSERT_TRUE(r.indexing) << r.problem;
  EXPECT_EQ(r.indexing->dots.size(), 310u);
  EXPECT_EQ(r.indexing->markers_found, 3u);
  expect_correctly_indexed(d, *r.indexing, cam, plate.layout, 0.3);
}

TEST(PlateIndexing, AnyMarkerLayoutTheManifestGives) {
  // Four markers nowhere near the centre; no layout is built into the indexing.
  synth::CalibrationPlate plate;
  plate.layout.markers = {{0, 5}, {4, 50}, {3, 20}, {1, 21}};
  const PinholeCamera cam = rig_camera(0.45, -0.03);
  const DotDetection d = detect_dots(render(cam, plate, true), {});
  const IndexingResult r = index_plate(d, plate.layout);
  ASSERT_TRUE(r.indexing) << r.problem;
  EXPECT_EQ(r.indexing->dots.size(), 310u);
  EXPECT_EQ(r.indexing->markers_found, 4u);
  expect_correctly_indexed(d, *r.indexing, cam, plate.layout, 0.3);
}

TEST(PlateIndexing, APartialViewAndMissingOrExtraBlobs) {
  const synth::CalibrationPlate plate;
  const PinholeCamera cam = close_camera(0.5);  // columns ~17 to ~44 in view, markers included
  DotDetection d = detect_dots(render(cam, plate, true), {});
  // Drop a dozen dots (dust, glare) and add blobs where no dot is (a scratch, a reflection).
  std::vector<double> areas;
  for (const Blob& b : d.blobs) areas.push_back(b.area_px);
  std::nth_element(areas.begin(), areas.begin() + static_cast<long>(areas.size() / 2), areas.end());
  const double plain_dot = 1.5 * areas[areas.size() / 2];  // markers are larger
  std::mt19937 rng(5);
  for (int dropped = 0; dropped < 12;) {
    const std::size_t victim = rng() % d.blobs.size();
    if (d.blobs[victim].area_px < plain_dot)
      d.blobs.erase(d.blobs.begin() + static_cast<long>(victim)), ++dropped;
  }
  for (int k = 0; k < 6; ++k) {
    Blob extra = d.blobs[rng() % d.blobs.size()];
    extra.rejection = BlobRejection::none;
    extra.centre_px += Eigen::Vector2d(23.0, 23.0);  // between dots (pitch ~47 px)
    d.blobs.push_back(extra);
  }
  const IndexingResult r = index_plate(d, plate.layout);
  ASSERT_TRUE(r.indexing) << r.problem;
  EXPECT_GT(r.indexing->dots.size(), 40u);  // 20 columns × 3 rows in view, 12 dropped
  EXPECT_GE(r.indexing->unindexed, 6u);
  EXPECT_GT(r.indexing->holes, 0u);
  expect_correctly_indexed(d, *r.indexing, cam, plate.layout, 0.3);
}

TEST(PlateIndexing, AViewWithoutMarkersIsRefused) {
  const synth::CalibrationPlate plate;
  const PinholeCamera cam = close_camera(0.2);  // columns ~3 to ~31: marker (2, 30) at the edge
  synth::CalibrationPlate shifted = plate;
  shifted.layout.markers = {{2, 60}, {2, 58}, {1, 60}};  // all out of this view
  const DotDetection d = detect_dots(render(cam, shifted, false), {});
  const IndexingResult r = index_plate(d, shifted.layout);
  EXPECT_FALSE(r.indexing);
  EXPECT_NE(r.problem.find("markers not found"), std::string::npos) << r.problem;
}

}  // namespace
}  // namespace chutelab::calib
