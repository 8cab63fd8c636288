// The PIV figures of one pair: four figures, each as PNG and SVG, with
// sequential colours for |V| and diverging ones for u and v.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "shearlab/core/plot.hpp"
#include "shearlab/piv/piv.hpp"
#include "test_util.hpp"

using namespace shearlab;

namespace {

// Pixels within tol of colour c.
int count_colour(const cv::Mat& img, core::Rgb c, int tol) {
  int n = 0;
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) {
      const cv::Vec3b p = img.at<cv::Vec3b>(y, x);
      n += std::abs(p[2] - c.r) <= tol && std::abs(p[1] - c.g) <= tol && std::abs(p[0] - c.b) <= tol;
    }
  return n;
}

}  // namespace

TEST(PivFigures, FourFiguresPerPairAsPngAndSvgWithColoursByTheComponentsSign) {
  test::TempDir tmp;
  core::ImageF image(320, 200);
  for (int r = 0; r < image.height; ++r)
    for (int c = 0; c < image.width; ++c) image.at(r, c) = float((r * 7 + c * 13) % 50);
  // u = 1 px in the left half, 2 px in the right, v = 0; two vectors not
  // valid.
  core::VectorField f;
  for (int j = 0; j < 20; ++j) f.x.push_back(8 + 16 * j);
  for (int i = 0; i < 12; ++i) f.y.push_back(8 + 16 * i);
  f.allocate();
  for (std::size_t k = 0; k < f.size(); ++k) {
    f.u[k] = k % f.nx() < 10 ? 1.0 : 2.0;
    f.v[k] = 0.0;
    f.valid[k] = k == 30 || k == 31 ? 0 : 1;
  }
  piv::write_piv_pngs(tmp.path(), "a", image, f);
  for (const char* kind : {"quiver", "magnitude", "u", "v"}) {
    const std::string base = tmp / (std::string("a_") + kind);
    const cv::Mat img = cv::imread(base + ".png");
    ASSERT_FALSE(img.empty()) << kind;
    EXPECT_GT(img.cols, 500) << kind;
    EXPECT_EQ(test::slurp(base + ".svg").rfind("<?xml", 0), 0u) << kind;
  }
  // |V| = 2 is the top of its sequential range, u = 2 the top of a
  // symmetric diverging one; v = 0 its white middle.
  const int plot_cells = 100 * 150;  // well under the half of the plot drawn
  EXPECT_GT(
      count_colour(cv::imread(tmp / "a_magnitude.png"), core::colormap_rgb(core::Colormap::Viridis, 1.0), 2),
      plot_cells);
  EXPECT_GT(count_colour(cv::imread(tmp / "a_u.png"), core::colormap_rgb(core::Colormap::Diverging, 1.0), 2),
            plot_cells);
  EXPECT_GT(count_colour(cv::imread(tmp / "a_v.png"), core::colormap_rgb(core::Colormap::Diverging, 0.5), 2),
            plot_cells);
  EXPECT_LT(count_colour(cv::imread(tmp / "a_u.png"), core::colormap_rgb(core::Colormap::Viridis, 1.0), 2),
            50);
  // The two invalid arrows in red over the picture.
  EXPECT_GT(count_colour(cv::imread(tmp / "a_quiver.png"), {230, 20, 20}, 40), 20);
}
