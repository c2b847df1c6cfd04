// stack_images OUT.{png,jpg} "LABEL=IMAGE" ...: the images one above the other, centred, each under
// its label, on white; gray images become RGB. For the figures in docs/.
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: stack_images OUT.png LABEL=IMAGE [LABEL=IMAGE ...]\n");
    return 2;
  }
  try {
    constexpr int kGap = 6, kLabel = 22;
    std::vector<std::pair<std::string, cv::Mat>> panels;
    int width = 0, height = kGap;
    for (int k = 2; k < argc; ++k) {
      const std::string arg = argv[k];
      const auto eq = arg.find('=');
      if (eq == std::string::npos) {
        std::fprintf(stderr, "stack_images: error: expected LABEL=IMAGE (%s)\n", arg.c_str());
        return 1;
      }
      cv::Mat img = cv::imread(arg.substr(eq + 1), cv::IMREAD_COLOR);  // 8-bit BGR
      if (img.empty()) {
        std::fprintf(stderr, "stack_images: error: cannot read image (%s)\n", arg.c_str() + eq + 1);
        return 1;
      }
      width = std::max(width, img.cols + 2 * kGap);
      height += kLabel + img.rows + kGap;
      panels.emplace_back(arg.substr(0, eq), img);
    }
    cv::Mat sheet(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
    int y = kGap;
    for (const auto& [label, img] : panels) {
      cv::putText(sheet, label, {kGap, y + kLabel - 7}, cv::FONT_HERSHEY_SIMPLEX, 0.5,
                  cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
      y += kLabel;
      img.copyTo(sheet(cv::Rect((width - img.cols) / 2, y, img.cols, img.rows)));
      y += img.rows + kGap;
    }
    const std::string out = argv[1];
    const auto dot = out.find_last_of('.');
    // Same extension: imwrite picks the format by it.
    const std::string tmp =
        out.substr(0, dot) + ".tmp" + (dot == std::string::npos ? "" : out.substr(dot));
    if (!cv::imwrite(tmp, sheet) || std::rename(tmp.c_str(), out.c_str()) != 0) {
      std::fprintf(stderr, "stack_images: error: cannot write image (%s)\n", out.c_str());
      std::remove(tmp.c_str());
      return 1;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "stack_images: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
