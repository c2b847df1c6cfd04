// Connected components by runs (ptv/blobs.hpp) against OpenCV's connectedComponentsWithStats,
// the reference: the same blobs with the same boxes and areas (numbered in raster order), on random
// images from sparse specks to dense mazes (where U shapes and spirals join late), and on edge
// cases.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <random>

#include "chutelab/ptv/blobs.hpp"

namespace chutelab::ptv {
namespace {

void expect_same_as_opencv(const Image& im, float threshold, const std::string& what) {
  Blobs blobs;
  label_blobs(im, threshold, blobs);
  cv::Mat s(im.height(), im.width(), CV_32F, const_cast<float*>(im.samples<float>().data()));
  cv::Mat mask, labels, stats, centroids;
  cv::compare(s, threshold, mask, cv::CMP_GT);
  const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
  ASSERT_EQ(blobs.size() + 1, static_cast<std::size_t>(n)) << what;
  // OpenCV numbers blobs by blocks of two rows, ours in raster order: the same blobs, so each of
  // ours is one of OpenCV's, pixel for pixel, and no two share one.
  std::vector<int> theirs(blobs.size(), -1), claimed(static_cast<std::size_t>(n), 0);
  cv::Mat ours = cv::Mat::zeros(im.height(), im.width(), CV_32S);
  for (std::size_t b = 0; b < blobs.size(); ++b) {
    for (const Blobs::Run& r : blobs.runs_of(b)) {
      for (int x = r.x0; x <= r.x1; ++x) {
        ASSERT_EQ(ours.at<int>(r.y, x), 0) << what << ": pixel in two runs";
        ours.at<int>(r.y, x) = static_cast<int>(b) + 1;
        const int l = labels.at<int>(r.y, x);
        ASSERT_GT(l, 0) << what;
        if (theirs[b] < 0) {
          theirs[b] = l;
          ASSERT_EQ(claimed[static_cast<std::size_t>(l)]++, 0) << what << ": two blobs in one";
        }
        ASSERT_EQ(theirs[b], l) << what << ": one blob split";
      }
    }
    if (b > 0) {  // raster order of the first pixels
      const Blobs::Run &p = blobs.runs_of(b - 1).front(), &q = blobs.runs_of(b).front();
      EXPECT_TRUE(p.y < q.y || (p.y == q.y && p.x0 < q.x0)) << what;
    }
    const Blobs::Box& box = blobs.box[b];
    const int label = theirs[b];
    EXPECT_EQ(box.x0, stats.at<int>(label, cv::CC_STAT_LEFT)) << what;
    EXPECT_EQ(box.y0, stats.at<int>(label, cv::CC_STAT_TOP)) << what;
    EXPECT_EQ(box.x1 - box.x0 + 1, stats.at<int>(label, cv::CC_STAT_WIDTH)) << what;
    EXPECT_EQ(box.y1 - box.y0 + 1, stats.at<int>(label, cv::CC_STAT_HEIGHT)) << what;
    EXPECT_EQ(box.area, stats.at<int>(label, cv::CC_STAT_AREA)) << what;
  }
  // Every pixel above the threshold is in one of ours.
  EXPECT_EQ(cv::countNonZero((ours == 0) & (labels != 0)), 0) << what;
}

TEST(Blobs, SameAsOpenCvOnRandomImages) {
  std::mt19937 rng(17);
  for (int w : {1, 15, 16, 17, 33, 200}) {
    for (int h : {1, 2, 7, 64}) {
      for (double density : {0.01, 0.1, 0.3, 0.5, 0.7}) {
        Image im(w, h, 1, PixelType::f32);
        std::uniform_real_distribution<float> u(0.0f, 1.0f);
        for (float& v : im.samples<float>()) v = u(rng) < density ? 2.0f : 0.0f;
        expect_same_as_opencv(
            im, 1.0f,
            std::to_string(w) + "x" + std::to_string(h) + " at " + std::to_string(density));
      }
    }
  }
}

TEST(Blobs, EdgeCases) {
  Image empty(40, 5, 1, PixelType::f32);
  expect_same_as_opencv(empty, 0.5f, "nothing above");
  Image full(40, 5, 1, PixelType::f32);
  for (float& v : full.samples<float>()) v = 1.0f;
  expect_same_as_opencv(full, 0.5f, "everything above");
  expect_same_as_opencv(full, 1.0f, "equal is not above");
  // A spiral: its arms meet only through its last row, long after they were labelled apart.
  Image spiral(9, 9, 1, PixelType::f32);
  const char* rows[] = {"#########", "........#", "#######.#", "#.....#.#", "#.###.#.#",
                        "#.#...#.#", "#.#####.#", "#.......#", "#########"};
  for (int y = 0; y < 9; ++y)
    for (int x = 0; x < 9; ++x) spiral.at<float>(x, y) = rows[y][x] == '#' ? 1.0f : 0.0f;
  expect_same_as_opencv(spiral, 0.5f, "spiral");
  Blobs b;
  label_blobs(spiral, 0.5f, b);
  EXPECT_EQ(b.size(), 1u);
  // Diagonal neighbours are connected (8-connectivity), a knight's move apart is not.
  Image diagonal(4, 3, 1, PixelType::f32);
  diagonal.at<float>(0, 0) = diagonal.at<float>(1, 1) = diagonal.at<float>(3, 2) = 1.0f;
  label_blobs(diagonal, 0.5f, b);
  EXPECT_EQ(b.size(), 2u);
}

}  // namespace
}  // namespace chutelab::ptv
