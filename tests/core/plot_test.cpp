#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgcodecs.hpp>

#include "shearlab/core/plot.hpp"
#include "test_util.hpp"

using namespace shearlab::core;

TEST(Figure, WritesAPngWithTheScalarColoursInsideThePlotArea) {
  shearlab::test::TempDir tmp;
  std::vector<double> xs{0, 1, 2, 3}, ys{0, 1};
  std::vector<double> values{0, 1, 2, 3, 0, 1, 2, NAN};
  Figure fig(-0.5, 3.5, -0.5, 1.5, 400);
  fig.scalar(xs, ys, values, Colormap::Viridis, 0, 3);
  fig.colorbar(Colormap::Viridis, 0, 3, "u [px]");
  fig.axes("x [px]", "y [px]");
  fig.title("test");
  fig.save_png(tmp / "f.png");
  cv::Mat img = cv::imread(tmp / "f.png");
  ASSERT_FALSE(img.empty());
  EXPECT_GT(img.cols, 400);
  // Centre of the top-left cell (value 0) must be the low end of viridis.
  Rgb lo = colormap_rgb(Colormap::Viridis, 0.0);
  cv::Vec3b px = img.at<cv::Vec3b>(44 + 50, 80 + 50);
  EXPECT_NEAR(px[2], lo.r, 2);
  EXPECT_NEAR(px[1], lo.g, 2);
  EXPECT_NEAR(px[0], lo.b, 2);
}

TEST(AutoRange, IgnoresNonFiniteAndWidensZeroSpan) {
  auto [lo, hi] = auto_range({NAN, 2.0, 2.0, INFINITY});
  EXPECT_LT(lo, 2.0);
  EXPECT_GT(hi, 2.0);
  auto [a, b] = auto_range({-1.0, 3.0}, true);
  EXPECT_DOUBLE_EQ(a, -3.0);
  EXPECT_DOUBLE_EQ(b, 3.0);
}
