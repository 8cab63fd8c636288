// The strain figures: every map as PNG and SVG, colours chosen by the
// quantity's sign (max_shear sequential, e1 diverging) and nodes without a
// gradient drawn in the shear-zone map's invalid colour.
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgcodecs.hpp>

#include "field_util.hpp"
#include "shearlab/core/plot.hpp"
#include "shearlab/strain/output.hpp"
#include "shearlab/strain/shear_zone.hpp"
#include "test_util.hpp"

using namespace shearlab;

namespace {

// A tanh shear band along x (u only), 40 x 60 nodes, 4 px apart.
strain::StrainField band(const strain::StrainOptions& o) {
  const auto f = test::make_field(40, 60, 4.0, [](double, double y) {
    return std::make_pair(1.5 * (1 + std::tanh((y - 128.0) / 20.0)), 0.0);
  });
  return strain::compute(f, o, 0.0);
}

// True if some 10 x 10 block of the image is exactly colour c (a cell of
// that value, not the anti-aliased edge of a line or a letter).
bool has_block(const std::string& png, core::Rgb c) {
  const cv::Mat img = cv::imread(png);
  EXPECT_FALSE(img.empty()) << png;
  const int n = 10;
  cv::Mat hit(img.rows, img.cols, CV_32S, cv::Scalar(0));
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) {
      const cv::Vec3b p = img.at<cv::Vec3b>(y, x);
      const bool same = std::abs(p[2] - c.r) <= 2 && std::abs(p[1] - c.g) <= 2 && std::abs(p[0] - c.b) <= 2;
      // Length of the run of matching pixels ending here, per row.
      hit.at<int>(y, x) = same ? (x > 0 ? hit.at<int>(y, x - 1) : 0) + 1 : 0;
    }
  for (int x = n - 1; x < img.cols; ++x) {
    int rows = 0;
    for (int y = 0; y < img.rows; ++y) {
      rows = hit.at<int>(y, x) >= n ? rows + 1 : 0;
      if (rows >= n) return true;
    }
  }
  return false;
}

}  // namespace

TEST(StrainMaps, WritesEveryMapAsPngAndSvgWithColoursByTheQuantitysSign) {
  test::TempDir tmp;
  strain::StrainOptions o;
  const auto s = band(o);
  const auto z = strain::shear_zones(s.x, s.y, s.dudy, o.shear_zone);
  const auto written = strain::write_maps(tmp.path(), s, "1", z, o, 0.0, 2, 2, "");
  ASSERT_EQ(written.size(), 10u);
  for (const auto& p : written) EXPECT_TRUE(test::exists(p)) << p;
  for (const char* name : {"shear_zone", "e1", "e2", "volumetric", "max_shear"}) {
    EXPECT_TRUE(test::exists(tmp / (std::string(name) + ".png"))) << name;
    EXPECT_EQ(test::slurp(tmp / (std::string(name) + ".svg")).rfind("<?xml", 0), 0u) << name;
  }
  // The largest value of each map is a row of cells in the top colour of
  // its map: viridis for max_shear (>= 0), the diverging map's red for e1.
  const core::Rgb top_sequential = core::colormap_rgb(core::Colormap::Viridis, 1.0);
  const core::Rgb top_diverging = core::colormap_rgb(core::Colormap::Diverging, 1.0);
  EXPECT_TRUE(has_block(tmp / "max_shear.png", top_sequential));
  EXPECT_FALSE(has_block(tmp / "max_shear.png", top_diverging));
  EXPECT_TRUE(has_block(tmp / "e1.png", top_diverging));
  EXPECT_FALSE(has_block(tmp / "e1.png", top_sequential));
  // Every node has a gradient: no invalid colour.
  EXPECT_FALSE(has_block(tmp / "shear_zone.png", core::invalid_rgb(core::Colormap::Greys)));
}

TEST(StrainMaps, NodesWithoutAGradientAreDrawnInTheInvalidColour) {
  test::TempDir tmp;
  strain::StrainOptions o;
  auto s = band(o);
  // A 10 x 10 node corner without strain (as where PIV found no valid vector).
  for (std::size_t i = 0; i < 10; ++i)
    for (std::size_t j = 0; j < 10; ++j) s.dudy[i * s.nx() + j] = strain::kNaN;
  const auto z = strain::shear_zones(s.x, s.y, s.dudy, o.shear_zone);
  strain::write_maps(tmp.path(), s, "1", z, o, 0.0, 2, 2, "");
  EXPECT_TRUE(has_block(tmp / "shear_zone.png", core::invalid_rgb(core::Colormap::Greys)));
}
