// Issue #13's end-to-end test: `chutelab demo --quick` runs the whole loop, and its report
// holds PIV and PTV within the bounds of their issues against the DEM's truth, and renders in
// a browser with every figure loaded.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <regex>

#include "../core/test_dir.hpp"
#include "run_program.hpp"

namespace chutelab {
namespace {

using testing::read_text;
using testing::run_chutelab;
using testing::TempDir;

std::map<std::string, nlohmann::json> comparisons(const std::filesystem::path& metrics) {
  std::map<std::string, nlohmann::json> by_id;
  const auto all = nlohmann::json::parse(read_text(metrics));
  for (const auto& c : all["comparisons"]) {
    by_id[c["id"]] = c["metrics"];
  }
  return by_id;
}

TEST(Demo, QuickRunsTheWholeLoopAndItsReportRenders) {
  TempDir dir;
  const auto out = dir / "demo";
  std::string err;
  ASSERT_EQ(run_chutelab("demo --quick --out " + out.string(), &err), 0) << err;
  const auto report = out / "report";
  ASSERT_TRUE(std::filesystem::exists(report / "index.html"));
  std::size_t figures = 0;
  for (const auto& e : std::filesystem::directory_iterator(report)) {
    figures += e.path().extension() == ".png";
  }
  EXPECT_GE(figures, 4u);
  EXPECT_TRUE(std::filesystem::exists(out / "commands.sh"));

  const auto m = comparisons(report / "metrics.json");
  // PTV (issue #12, §4.7): bed height from track density within d/2 = 1.5 mm of the model's
  // 2·COM − d/2, and the surface velocity within 2 % of the truth.
  const auto& bed = m.at("bed_height_ptv_dem");
  EXPECT_LE(bed["rms"].get<double>(), 1.5e-3);
  EXPECT_GE(bed["compared"].get<int>(), 100);
  // Issue #12 states it along the centreline, for the mean. Column by column the differences
  // must stay within what PTV claims: an RMS within twice its mean standard error.
  const auto& ptv = m.at("centreline_vz_ptv_dem");
  const double ptv_mean = ptv["reference_mean"].get<double>();
  EXPECT_LE(std::abs(ptv["bias"].get<double>()), 0.02 * ptv_mean);
  EXPECT_LE(ptv["rms"].get<double>(), 2.0 * ptv["mean_sigma"].get<double>());
  EXPECT_GE(ptv["compared"].get<int>(), 30);
  // PIV: the time-averaged surface velocity within the same 2 % of the truth, and of PTV.
  const auto& piv = m.at("surface_vz_piv_dem");
  EXPECT_LE(std::abs(piv["bias"].get<double>()), 0.02 * piv["reference_mean"].get<double>());
  EXPECT_GE(piv["compared"].get<int>(), 300);
  const auto& both = m.at("surface_vz_piv_ptv");
  EXPECT_LE(std::abs(both["bias"].get<double>()), 0.02 * both["reference_mean"].get<double>());

  // The Coriolis force of the 16 rpm chute pushes the bed to the right wall (−x, DESIGN.md):
  // at z = 0.4 m the right half is deeper than the left, in the model and as PTV sees it.
  const auto data = nlohmann::json::parse(read_text(report / "report_data.json"));
  for (const auto& panel : data["profiles"]["bed_height"]) {
    if (std::abs(panel["z"].get<double>() - 0.4) > 1e-9) continue;
    ASSERT_EQ(panel["series"].size(), 2u);
    for (const auto& s : panel["series"]) {
      double right = 0.0, left = 0.0;
      int nr = 0, nl = 0;
      for (std::size_t i = 0; i < s["x"].size(); ++i) {
        const double x = s["x"][i].get<double>();
        const double h = s["value"][i].is_null() ? 0.0 : s["value"][i].get<double>();  // dry: 0
        (x < 0 ? right : left) += h;
        ++(x < 0 ? nr : nl);
      }
      EXPECT_GT(right / nr, left / nl + 0.003) << s["label"];
    }
  }

  // Headless Chromium renders the page; the page marks how many of its images loaded.
  const auto shot = dir / "shot.png";
  const std::string chromium =
      "chromium --headless --no-sandbox --disable-gpu --hide-scrollbars "
      "--virtual-time-budget=10000 --window-size=1200,4000 ";
  const std::string dom_file = (dir / "dom.html").string();
  ASSERT_EQ(std::system((chromium + "--dump-dom file://" + (report / "index.html").string() +
                         " > " + dom_file + " 2>/dev/null")
                            .c_str()),
            0);
  const std::string dom = read_text(dom_file);
  std::smatch total, loaded;
  ASSERT_TRUE(std::regex_search(dom, total, std::regex("data-figures=\"(\\d+)\""))) << dom.size();
  ASSERT_TRUE(std::regex_search(dom, loaded, std::regex("data-figures-loaded=\"(\\d+)\"")));
  EXPECT_GE(std::stoi(total[1]), 4);
  EXPECT_EQ(total[1], loaded[1]) << "broken images in the report";
  ASSERT_EQ(std::system((chromium + "--screenshot=" + shot.string() + " file://" +
                         (report / "index.html").string() + " > /dev/null 2>&1")
                            .c_str()),
            0);
  // A page of figures, not a blank one: a screenshot PNG of some size.
  ASSERT_TRUE(std::filesystem::exists(shot));
  EXPECT_GT(std::filesystem::file_size(shot), 100000u);
}

}  // namespace
}  // namespace chutelab
