// Figures drawn by PLplot: sizes, colours where the data are, the invalid
// colour, the colour-map choice, round ticks, SVG beside PNG, legends
// outside the data, panel grids, thread safety and a quiet stderr.
#include "shearlab/core/plot.hpp"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <regex>
#include <thread>

#include "shearlab/core/error.hpp"
#include "test_util.hpp"

using namespace shearlab::core;
using shearlab::ConfigError;

namespace {

bool near(const cv::Vec3b& p, Rgb c, int tol = 3) {
  return std::abs(p[2] - c.r) <= tol && std::abs(p[1] - c.g) <= tol && std::abs(p[0] - c.b) <= tol;
}

// Pixels of colour c in the rectangle r (OpenCV BGR image).
int count_colour(const cv::Mat& img, Rgb c, cv::Rect r, int tol = 3) {
  r &= cv::Rect(0, 0, img.cols, img.rows);
  int n = 0;
  for (int y = r.y; y < r.y + r.height; ++y)
    for (int x = r.x; x < r.x + r.width; ++x) n += near(img.at<cv::Vec3b>(y, x), c, tol);
  return n;
}

// True if some n x n block inside r is all of colour c (a swatch, not the
// anti-aliased edge of text or lines).
bool has_solid_block(const cv::Mat& img, Rgb c, cv::Rect r, int n = 10) {
  r &= cv::Rect(0, 0, img.cols, img.rows);
  for (int y = r.y; y + n <= r.y + r.height; ++y)
    for (int x = r.x; x + n <= r.x + r.width; ++x)
      if (count_colour(img, c, cv::Rect(x, y, n, n)) == n * n) return true;
  return false;
}

// A 4 x 2 grid of cells of 100 x 100 px: values 0..3 per row, one NaN.
Figure grid_figure() {
  std::vector<double> xs{0, 1, 2, 3}, ys{0, 1};
  std::vector<double> values{0, 1, 2, 3, 0, 1, 2, NAN};
  Figure fig(-0.5, 3.5, -0.5, 1.5, 400);
  const ColourScale s{Colormap::Viridis, 0, 3};
  fig.scalar(xs, ys, values, s);
  fig.colorbar(s, "u (px)");
  fig.axes("x (px)", "y (px)");
  fig.title("test");
  return fig;
}

// Centre of cell (row, col) of grid_figure() in PNG pixels (y down).
cv::Point cell_centre(const PixelRect& a, int row, int col) {
  return {a.x + a.width * (2 * col + 1) / 8, a.y + a.height * (2 * row + 1) / 4};
}

// Well-formed XML as far as elements go: every start tag closed in order.
bool balanced_xml(const std::string& s) {
  std::vector<std::string> open;
  const std::regex tag(R"(<(/?)([A-Za-z_][\w:.-]*)[^>]*?(/?)>)");
  for (auto it = std::sregex_iterator(s.begin(), s.end(), tag); it != std::sregex_iterator(); ++it) {
    const auto& m = *it;
    if (m[1] == "/") {
      if (open.empty() || open.back() != m[2]) return false;
      open.pop_back();
    } else if (m[3] != "/") {
      open.push_back(m[2]);
    }
  }
  return open.empty();
}

}  // namespace

TEST(Figure, WritesAPngOfTheReportedSizeWithTheScalarColoursInTheirCells) {
  shearlab::test::TempDir tmp;
  const Figure fig = grid_figure();
  fig.save(tmp / "f.png");
  const cv::Mat img = cv::imread(tmp / "f.png");
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(std::make_pair(img.cols, img.rows), fig.size_px());
  const PixelRect a = fig.plot_area_px();
  EXPECT_EQ(a.width, 400);
  EXPECT_EQ(a.height, 200);                 // one data unit as long on both axes
  EXPECT_GT(img.cols, a.x + a.width + 40);  // room for the colour bar
  // y grows downward: row 0 is the top row.
  EXPECT_TRUE(near(img.at<cv::Vec3b>(cell_centre(a, 0, 0)), colormap_rgb(Colormap::Viridis, 0.0)));
  EXPECT_TRUE(near(img.at<cv::Vec3b>(cell_centre(a, 0, 3)), colormap_rgb(Colormap::Viridis, 1.0)));
  EXPECT_TRUE(near(img.at<cv::Vec3b>(cell_centre(a, 1, 1)), colormap_rgb(Colormap::Viridis, 1.0 / 3.0)));
}

TEST(Figure, DrawsNaNCellsInTheInvalidColourAndNamesItUnderTheColourBar) {
  shearlab::test::TempDir tmp;
  const Figure fig = grid_figure();
  fig.save(tmp / "f.png");
  const cv::Mat img = cv::imread(tmp / "f.png");
  const PixelRect a = fig.plot_area_px();
  const Rgb grey = invalid_rgb(Colormap::Viridis);
  EXPECT_TRUE(near(img.at<cv::Vec3b>(cell_centre(a, 1, 3)), grey));
  // The whole NaN cell, and no other cell, is grey.
  const cv::Rect plot(a.x, a.y, a.width, a.height);
  EXPECT_NEAR(count_colour(img, grey, plot), 100 * 100, 100 * 4 + 4);
  // The "no data" swatch right of the plot.
  const cv::Rect right(a.x + a.width + 1, 0, img.cols - a.x - a.width - 1, img.rows);
  EXPECT_TRUE(has_solid_block(img, grey, right));
  // Without NaN cells no swatch.
  Figure clean(-0.5, 1.5, -0.5, 0.5, 200);
  const ColourScale s{Colormap::Viridis, 0, 1};
  clean.scalar({0, 1}, {0}, {0.0, 1.0}, s);
  clean.colorbar(s, "u (px)");
  clean.save(tmp / "clean.png");
  const cv::Mat c = cv::imread(tmp / "clean.png");
  EXPECT_FALSE(has_solid_block(c, grey, cv::Rect(0, 0, c.cols, c.rows)));
}

TEST(Figure, InvalidColourLiesOutsideEveryColourMap) {
  for (Colormap m : {Colormap::Viridis, Colormap::Diverging, Colormap::Greys}) {
    const Rgb bad = invalid_rgb(m);
    for (int k = 0; k <= 100; ++k) {
      const Rgb c = colormap_rgb(m, k / 100.0);
      const int d = std::abs(c.r - bad.r) + std::abs(c.g - bad.g) + std::abs(c.b - bad.b);
      EXPECT_GT(d, 60) << "map " << int(m) << " t = " << k / 100.0;
    }
  }
}

TEST(ColourScale, IsSequentialFromZeroForNonNegativeAndDivergingSymmetricForSigned) {
  const ColourScale mag = colour_scale({0.2, 1.5, NAN, 0.7}, Sign::NonNegative);
  EXPECT_EQ(mag.map, Colormap::Viridis);
  EXPECT_DOUBLE_EQ(mag.vmin, 0.0);
  EXPECT_DOUBLE_EQ(mag.vmax, 1.5);
  const ColourScale u = colour_scale({-0.5, 2.0, NAN}, Sign::Signed);
  EXPECT_EQ(u.map, Colormap::Diverging);
  EXPECT_DOUBLE_EQ(u.vmin, -2.0);
  EXPECT_DOUBLE_EQ(u.vmax, 2.0);
  // The diverging map is white-ish at 0 and its ends differ in hue.
  const Rgb mid = colormap_rgb(Colormap::Diverging, 0.5), lo = colormap_rgb(Colormap::Diverging, 0.0),
            hi = colormap_rgb(Colormap::Diverging, 1.0);
  EXPECT_GT(std::min({mid.r, mid.g, mid.b}), 230);
  EXPECT_GT(lo.b, lo.r);
  EXPECT_GT(hi.r, hi.b);
  // Nothing finite, or all zero: a unit range, not one of 1e-12.
  const ColourScale none = colour_scale({NAN}, Sign::NonNegative);
  EXPECT_DOUBLE_EQ(none.vmin, 0.0);
  EXPECT_DOUBLE_EQ(none.vmax, 1.0);
  const ColourScale zeros = colour_scale({0.0, 0.0}, Sign::Signed);
  EXPECT_DOUBLE_EQ(zeros.vmin, -1.0);
  EXPECT_DOUBLE_EQ(zeros.vmax, 1.0);
}

TEST(NiceTicks, AreRoundWithTheDecimalsTheStepNeeds) {
  const Ticks a = nice_ticks(0, 2.35);
  EXPECT_DOUBLE_EQ(a.step, 0.5);
  EXPECT_EQ(a.labels, (std::vector<std::string>{"0.0", "0.5", "1.0", "1.5", "2.0"}));
  EXPECT_EQ(a.exponent, 0);
  const Ticks px = nice_ticks(-0.5, 1023.5);
  EXPECT_EQ(px.exponent, 0);  // no "1e+03"
  EXPECT_EQ(px.labels, (std::vector<std::string>{"0", "200", "400", "600", "800", "1000"}));
  const Ticks signed_ticks = nice_ticks(-0.165, 0.165);
  EXPECT_EQ(signed_ticks.labels.front(), "−0.15");  // a minus sign
  EXPECT_NE(std::find(signed_ticks.labels.begin(), signed_ticks.labels.end(), "0.00"),
            signed_ticks.labels.end());
  // Tiny values: a common factor instead of many decimals.
  const Ticks tiny = nice_ticks(0, 0.0035);
  EXPECT_EQ(tiny.exponent, -3);
  EXPECT_EQ(tiny.labels, (std::vector<std::string>{"0", "1", "2", "3"}));
  for (std::size_t k = 0; k < tiny.values.size(); ++k) EXPECT_NEAR(tiny.values[k], 0.001 * double(k), 1e-15);
  for (const auto& t : {a, px, signed_ticks, tiny}) {
    EXPECT_GE(t.values.size(), 4u);
    EXPECT_LE(t.values.size(), 8u);
  }
}

TEST(Figure, WritesAWellFormedSvgOfTheSameSizeBesideThePng) {
  shearlab::test::TempDir tmp;
  const Figure fig = grid_figure();
  fig.save(tmp / "f.png");
  const std::string svg = shearlab::test::slurp(tmp / "f.svg");
  ASSERT_FALSE(svg.empty());
  EXPECT_EQ(svg.rfind("<?xml", 0), 0u);
  const auto [w, h] = fig.size_px();
  EXPECT_NE(svg.find("width=\"" + std::to_string(w) + "pt\" height=\"" + std::to_string(h) + "pt\""),
            std::string::npos);
  EXPECT_TRUE(balanced_xml(svg));
  EXPECT_NE(svg.find("<image"), std::string::npos);  // the map, as one raster
  EXPECT_NE(svg.find("<path"), std::string::npos);   // axes and text as vectors
  EXPECT_THROW(fig.save(tmp / "f.jpg"), ConfigError);
}

TEST(Figure, PutsTheLegendOutsideThePlotArea) {
  shearlab::test::TempDir tmp;
  const Rgb red{214, 39, 40}, green{44, 160, 44};
  Figure fig(0, 1, 0, 1, 300, true, 200);
  fig.axes("shear strain γ", "stress ratio η", 1.0, true);
  fig.line({0, 0.5, 1}, {0.9, 0.95, 1.0}, red, 2.5);  // up where a legend box used to sit
  fig.legend(
      {{red, "σ#dn#u = 30 kPa", Figure::LegendKind::Line}, {green, "60 kPa", Figure::LegendKind::Line}});
  fig.save(tmp / "g.png");
  const cv::Mat img = cv::imread(tmp / "g.png");
  const PixelRect a = fig.plot_area_px();
  const cv::Rect plot(a.x, a.y, a.width, a.height);
  EXPECT_GT(count_colour(img, red, plot, 20), 200);
  EXPECT_EQ(count_colour(img, green, plot, 20), 0);
  EXPECT_GT(count_colour(img, green, cv::Rect(a.x + a.width, 0, img.cols, img.rows), 20), 20);
}

TEST(SavePanels, DrawsPanelsInAGridOfEqualCells) {
  shearlab::test::TempDir tmp;
  std::vector<Figure> figs;
  for (int k = 0; k < 3; ++k) {
    figs.emplace_back(0, 1, 0, 1, 200, true, 150);
    figs.back().axes("x", "y", 1.0, true);
    figs.back().line({0, 1}, {0, 1}, {31, 119, 180});
  }
  const auto [w, h] = figs[0].size_px();
  save_panels({&figs[0], &figs[1]}, 2, tmp / "two.png");
  const cv::Mat two = cv::imread(tmp / "two.png");
  EXPECT_EQ(std::make_pair(two.cols, two.rows), std::make_pair(2 * w, h));
  save_panels({&figs[0], &figs[1], &figs[2]}, 2, tmp / "three.png");
  const cv::Mat three = cv::imread(tmp / "three.png");
  EXPECT_EQ(std::make_pair(three.cols, three.rows), std::make_pair(2 * w, 2 * h));
  // The bottom right cell is blank, the other three hold a blue line.
  const Rgb blue{31, 119, 180};
  EXPECT_GT(count_colour(three, blue, cv::Rect(0, 0, w, h), 20), 100);
  EXPECT_GT(count_colour(three, blue, cv::Rect(w, 0, w, h), 20), 100);
  EXPECT_GT(count_colour(three, blue, cv::Rect(0, h, w, h), 20), 100);
  EXPECT_EQ(count_colour(three, blue, cv::Rect(w, h, w, h), 20), 0);
  EXPECT_TRUE(shearlab::test::exists(tmp / "three.svg"));
  EXPECT_THROW(save_panels({}, 2, tmp / "none.png"), ConfigError);
  EXPECT_THROW(save_panels({&figs[0]}, 0, tmp / "none.png"), ConfigError);
}

TEST(Figure, CanBeSavedFromSeveralThreadsAtOnce) {
  // PLplot is not thread-safe; saving serialises it.
  shearlab::test::TempDir tmp;
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&tmp, t] {
      for (int k = 0; k < 3; ++k)
        grid_figure().save(tmp / ("t" + std::to_string(t) + "_" + std::to_string(k) + ".png"));
    });
  for (auto& th : threads) th.join();
  const auto size = grid_figure().size_px();
  const PixelRect a = grid_figure().plot_area_px();
  for (int t = 0; t < 4; ++t)
    for (int k = 0; k < 3; ++k) {
      const cv::Mat img = cv::imread(tmp / ("t" + std::to_string(t) + "_" + std::to_string(k) + ".png"));
      ASSERT_EQ(std::make_pair(img.cols, img.rows), size);
      EXPECT_TRUE(near(img.at<cv::Vec3b>(cell_centre(a, 0, 3)), colormap_rgb(Colormap::Viridis, 1.0)));
    }
}

TEST(Figure, SavingWritesNothingOnStderr) {
  shearlab::test::TempDir tmp;
  const Figure fig = grid_figure();
  std::fflush(stderr);
  const int saved = dup(2);
  const int file = open((tmp / "stderr.txt").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  ASSERT_GE(file, 0);
  dup2(file, 2);
  fig.save(tmp / "q.png");
  std::fflush(stderr);
  dup2(saved, 2);
  close(saved);
  close(file);
  EXPECT_EQ(shearlab::test::slurp(tmp / "stderr.txt"), "");
  EXPECT_TRUE(shearlab::test::exists(tmp / "q.png"));
}

TEST(AutoRange, IgnoresNonFiniteAndWidensZeroSpan) {
  auto [lo, hi] = auto_range({NAN, 2.0, 2.0, INFINITY});
  EXPECT_LT(lo, 2.0);
  EXPECT_GT(hi, 2.0);
  auto [a, b] = auto_range({-1.0, 3.0}, true);
  EXPECT_DOUBLE_EQ(a, -3.0);
  EXPECT_DOUBLE_EQ(b, 3.0);
}
