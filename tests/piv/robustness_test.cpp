// Images without signal, masks, image formats and the interpolation kernels.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <random>

#include "piv_test_util.hpp"
#include "shearlab/core/error.hpp"

using namespace shearlab;
using namespace shearlab::piv;
using namespace shearlab::piv::testing;

namespace {
core::ImageF noise_image(int w, int h, unsigned seed) {
  core::ImageF im(w, h);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> d(0, 255);
  for (auto& p : im.data) p = static_cast<float>(d(rng));
  return im;
}
core::ImageF synthetic(const char* name, char ab) {
  return load_image(synthetic_dir() + name + "_" + ab + ".png");
}
}  // namespace

TEST(PivRobustness, BlankImagesGiveOnlyInvalidVectors) {
  core::ImageF a(256, 256, 0.0f), b(256, 256, 0.0f);
  const auto r = analyze(a, b, PivOptions{});
  ASSERT_GT(r.field.size(), 0u);
  EXPECT_EQ(r.field.count_valid(), 0u);
  EXPECT_NO_THROW(r.field.check("blank"));
  for (std::size_t k = 0; k < r.field.size(); ++k) EXPECT_TRUE(std::isnan(r.field.u[k]));
}

TEST(PivRobustness, SaturatedImagesGiveOnlyInvalidVectors) {
  core::ImageF a(256, 256, 255.0f), b(256, 256, 255.0f);
  const auto r = analyze(a, b, PivOptions{});
  EXPECT_EQ(r.field.count_valid(), 0u);
  EXPECT_EQ(r.summary.valid, 0);
}

TEST(PivRobustness, IndependentNoiseImagesGiveAlmostNoValidVectors) {
  const auto r = analyze(noise_image(256, 256, 1), noise_image(256, 256, 2), PivOptions{});
  EXPECT_LE(valid_fraction(r.field), 0.02) << r.summary.brief();
  EXPECT_NO_THROW(r.field.check("noise"));
}

TEST(PivRobustness, HalfBlankImageKeepsTheGoodHalfAndRejectsTheBlank) {
  auto a = synthetic("uniform_s0.5", 'A'), b = synthetic("uniform_s0.5", 'B');
  for (int r = 0; r < a.height; ++r)
    for (int c = 0; c < a.width / 2; ++c) a.at(r, c) = b.at(r, c) = 0.0f;
  const auto res = analyze(a, b, PivOptions{});
  const auto& f = res.field;
  int good_right = 0, right = 0, valid_left = 0, invented_left = 0;
  const auto& replaced = f.extra.at("replaced");
  for (std::size_t i = 0; i < f.ny(); ++i)
    for (std::size_t j = 0; j < f.nx(); ++j) {
      const std::size_t k = f.index(i, j);
      if (f.x[j] + 8 < 256) valid_left += f.valid[k];
      // the blank half is a gap, not a hole among measured vectors: left
      // empty, never filled with invented vectors
      if (f.x[j] + 24 < 256) invented_left += replaced[k] != 0 || !std::isnan(f.u[k]);
      if (f.x[j] - 8 > 256) {
        ++right;
        good_right += f.valid[k] && std::abs(f.u[k] - 0.5) < 0.1 && std::abs(f.v[k] + 0.25) < 0.1;
      }
    }
  EXPECT_EQ(valid_left, 0);
  EXPECT_EQ(invented_left, 0);
  EXPECT_GE(good_right, right * 95 / 100);
}

TEST(PivRobustness, DisplacementOfNearlyHalfTheFirstWindowIsRecovered) {
  // 512x512 anchor image shifted by an integer-plus-fraction amount with
  // OpenCV's exact integer roll plus the anchor's own 0.5 px pair.
  auto a = synthetic("uniform_s0.5", 'A'), b0 = synthetic("uniform_s0.5", 'B');
  const int sx = 27, sy = -13;  // + (0.5, -0.25): |d| = 30.5 px < 64 / 2
  core::ImageF b(a.width, a.height, 0.0f);
  for (int r = 0; r < a.height; ++r)
    for (int c = 0; c < a.width; ++c) {
      const int rr = r - sy, cc = c - sx;
      if (rr >= 0 && cc >= 0 && rr < a.height && cc < a.width) b.at(r, c) = b0.at(rr, cc);
    }
  const auto res = analyze(a, b, PivOptions{});
  const auto& f = res.field;
  int inside = 0, good = 0;
  for (std::size_t i = 0; i < f.ny(); ++i)
    for (std::size_t j = 0; j < f.nx(); ++j) {
      // Nodes whose particles stay inside the image in B.
      if (f.x[j] < 40 || f.x[j] > 470 || f.y[i] < 40 || f.y[i] > 470) continue;
      ++inside;
      const std::size_t k = f.index(i, j);
      good += f.valid[k] && std::abs(f.u[k] - (sx + 0.5)) < 0.05 && std::abs(f.v[k] - (sy - 0.25)) < 0.05;
    }
  EXPECT_GE(good, inside * 97 / 100) << res.summary.brief();
}

TEST(PivRobustness, PolygonMaskGivesNoVectorsInsideAndKeepsTheRest) {
  PivOptions o;
  o.mask.polygons = {{{-1.0, -1.0}, {200.0, -1.0}, {200.0, 600.0}, {-1.0, 600.0}}};
  const auto r = analyze(synthetic("uniform_s0.5", 'A'), synthetic("uniform_s0.5", 'B'), o);
  const auto& f = r.field;
  EXPECT_GT(r.summary.masked, 0);
  int right = 0, good_right = 0;
  for (std::size_t i = 0; i < f.ny(); ++i)
    for (std::size_t j = 0; j < f.nx(); ++j) {
      const std::size_t k = f.index(i, j);
      if (f.x[j] < 200 - 8) {
        EXPECT_EQ(f.valid[k], 0);
        EXPECT_TRUE(std::isnan(f.u[k]));
        EXPECT_EQ(f.extra.at("replaced")[k], 0.0);
      }
      if (f.x[j] > 200 + 8) {
        ++right;
        good_right += f.valid[k] && std::abs(f.u[k] - 0.5) < 0.05 && std::abs(f.v[k] + 0.25) < 0.05;
      }
    }
  EXPECT_GE(good_right, right * 99 / 100);
}

TEST(PivRobustness, MaskImageAndRoiRestrictTheGrid) {
  test::TempDir tmp;
  cv::Mat m(512, 512, CV_8U, cv::Scalar(255));
  m(cv::Rect(0, 300, 512, 212)).setTo(0);  // bottom part excluded
  ASSERT_TRUE(cv::imwrite(tmp / "mask.png", m));
  PivOptions o;
  o.mask.image = tmp / "mask.png";
  o.mask.roi_px = {64, 0, 448, 512};
  const auto r = analyze(synthetic("uniform_s0.5", 'A'), synthetic("uniform_s0.5", 'B'), o);
  const auto& f = r.field;
  EXPECT_GE(f.x.front(), 64.0);
  EXPECT_LE(f.x.back(), 448.0);
  for (std::size_t i = 0; i < f.ny(); ++i)
    for (std::size_t j = 0; j < f.nx(); ++j)
      if (f.y[i] > 300) {
        EXPECT_EQ(f.valid[f.index(i, j)], 0);
      }
}

TEST(PivRobustness, MaskCoveringEverythingIsAnInputError) {
  PivOptions o;
  o.mask.polygons = {{{-10.0, -10.0}, {600.0, -10.0}, {600.0, 600.0}, {-10.0, 600.0}}};
  EXPECT_THROW(Analyzer(o, 512, 512), InputError);
}

TEST(PivRobustness, WindowLargerThanImageIsAnInputError) {
  PivOptions o;
  o.windows_px = {64, 32};
  EXPECT_THROW(Analyzer(o, 48, 200), InputError);
}

TEST(PivImages, SixteenBitTiffKeepsItsPrecisionAndColourBecomesGrey) {
  test::TempDir tmp;
  cv::Mat m16(4, 5, CV_16U);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 5; ++c)
      m16.at<std::uint16_t>(r, c) = static_cast<std::uint16_t>(1000 * r + 7 * c + 40000);
  ASSERT_TRUE(cv::imwrite(tmp / "a.tif", m16));
  const auto im = load_image(tmp / "a.tif");
  ASSERT_EQ(im.width, 5);
  ASSERT_EQ(im.height, 4);
  EXPECT_FLOAT_EQ(im.at(3, 4), 43028.0f);
  EXPECT_FLOAT_EQ(im.at(0, 1), 40007.0f);

  cv::Mat rgb(3, 3, CV_8UC3, cv::Scalar(30, 60, 90));  // BGR
  ASSERT_TRUE(cv::imwrite(tmp / "c.png", rgb));
  const auto g = load_image(tmp / "c.png");
  EXPECT_NEAR(g.at(1, 1), 0.114 * 30 + 0.587 * 60 + 0.299 * 90, 1.0);
}

TEST(PivImages, MissingAndTruncatedFilesAreInputErrors) {
  test::TempDir tmp;
  EXPECT_THROW(load_image(tmp / "nope.png"), InputError);
  const std::string full = test::slurp(synthetic_dir() + "uniform_s0.1_A.png");
  {
    std::FILE* f = std::fopen((tmp / "cut.png").c_str(), "wb");
    std::fwrite(full.data(), 1, full.size() / 3, f);
    std::fclose(f);
  }
  EXPECT_THROW(load_image(tmp / "cut.png"), InputError);
}

// Each kernel must reproduce a smooth, band-limited image shifted by a known
// sub-pixel amount; the B-splines must beat the others on it.
TEST(PivInterpolation, KernelsReproduceASmoothShiftedImage) {
  const int w = 96, h = 80;
  auto pattern = [](double x, double y) {
    return 100.0 + 40.0 * std::sin(0.31 * x + 0.2 * y) + 25.0 * std::cos(0.45 * y - 0.13 * x);
  };
  core::ImageF im(w, h);
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c) im.at(r, c) = static_cast<float>(pattern(c, r));
  std::vector<float> du(w * h, 0.37f), dv(w * h, -0.61f);
  auto max_err = [&](Interpolation k) {
    const auto out = detail::warp(im, du, dv, 1.0f, k);
    double e = 0;
    for (int r = 10; r < h - 10; ++r)
      for (int c = 10; c < w - 10; ++c) e = std::max(e, std::abs(out.at(r, c) - pattern(c + 0.37, r - 0.61)));
    return e;
  };
  const double lin = max_err(Interpolation::Bilinear), cub = max_err(Interpolation::Bicubic),
               b3 = max_err(Interpolation::BSpline3), b5 = max_err(Interpolation::BSpline5);
  EXPECT_LT(lin, 2.5);
  EXPECT_LT(cub, 0.6);
  EXPECT_LT(b3, 0.1);
  EXPECT_LT(b5, 0.02);
  EXPECT_LT(b5, b3);
  EXPECT_LT(b3, cub);
  EXPECT_LT(cub, lin);
}

namespace {
Errors uniform_errors(const core::VectorField& f, double S) {
  return errors(f, [&](double, double, double& u, double& v) {
    u = S;
    v = -S / 2;
  });
}
}  // namespace

TEST(PivOptionsInUse, PreprocessingKeepsTheFieldAccurate) {
  const auto a = synthetic("uniform_s0.5", 'A'), b = synthetic("uniform_s0.5", 'B');
  PivOptions o;
  o.preprocess.clahe = true;
  o.preprocess.highpass_sigma_px = 3.0;
  auto e = uniform_errors(analyze(a, b, o).field, 0.5);
  EXPECT_EQ(e.outliers, 0);
  EXPECT_LE(e.rms(), 0.02) << e.rms_u << " " << e.rms_v;
  // Capping at mean + 3 std flattens the tops of the particles of a sparse
  // image (its std is set by the particles): it costs accuracy here, as
  // documented, but must not break the field.
  o = PivOptions{};
  o.preprocess.intensity_cap_sigma = 3.0;
  e = uniform_errors(analyze(a, b, o).field, 0.5);
  EXPECT_EQ(e.outliers, 0);
  EXPECT_LE(e.rms(), 0.04) << e.rms_u << " " << e.rms_v;
}

TEST(PivOptionsInUse, IntensityCappingClipsAboveMeanPlusNSigma) {
  core::ImageF im(64, 64, 10.0f);
  im.at(5, 5) = 5000.0f;
  PreprocessOptions p;
  p.intensity_cap_sigma = 2.0;
  const auto out = detail::preprocess(im, p);
  double mean = 0, var = 0;
  for (float v : im.data) mean += v;
  mean /= im.data.size();
  for (float v : im.data) var += (v - mean) * (v - mean);
  const double cap = mean + 2.0 * std::sqrt(var / im.data.size());
  EXPECT_NEAR(out.at(5, 5), cap, 1e-2 * cap);
  EXPECT_FLOAT_EQ(out.at(0, 0), 10.0f);
}

TEST(PivOptionsInUse, SubPixelAlternativesAndNoDeformationWork) {
  const auto a = synthetic("uniform_s2.5", 'A'), b = synthetic("uniform_s2.5", 'B');
  for (SubPixel s : {SubPixel::Parabolic, SubPixel::Gauss2D}) {
    PivOptions o;
    o.subpixel = s;
    const auto e = uniform_errors(analyze(a, b, o).field, 2.5);
    EXPECT_EQ(e.outliers, 0) << to_string(s);
    EXPECT_LE(e.rms(), 0.03) << to_string(s);
  }
  PivOptions o;
  o.deform = false;  // integer window offset only: no sub-pixel deformation
  const auto e = uniform_errors(analyze(a, b, o).field, 2.5);
  EXPECT_EQ(e.outliers, 0);
  EXPECT_LE(e.rms(), 0.1);
}

TEST(PivOptionsInUse, RejectedVectorsAreReplacedByInpaintingAndMarked) {
  auto a = synthetic("uniform_s0.5", 'A'), b = synthetic("uniform_s0.5", 'B');
  // Scramble a patch of B: its windows lose the correlation and are rejected.
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> d(0, 255);
  for (int r = 200; r < 240; ++r)
    for (int c = 200; c < 240; ++c) b.at(r, c) = static_cast<float>(d(rng));
  PivOptions o;
  o.replacement = Replacement::Inpaint;
  const auto res = analyze(a, b, o);
  const auto& f = res.field;
  int replaced = 0;
  for (std::size_t k = 0; k < f.size(); ++k)
    if (f.extra.at("replaced")[k] == 1.0) {
      ++replaced;
      EXPECT_EQ(f.valid[k], 0);
      // Filled from neighbours that themselves see part of the patch.
      EXPECT_NEAR(f.u[k], 0.5, 0.1);
      EXPECT_NEAR(f.v[k], -0.25, 0.1);
    }
  EXPECT_GE(replaced, 4) << res.summary.brief();
  EXPECT_EQ(replaced, res.summary.replaced);
}

TEST(PivOptionsInUse, FinalSmoothingLowersTheNoiseOfAUniformField) {
  const auto a = synthetic("uniform_s2.5_n5", 'A'), b = synthetic("uniform_s2.5_n5", 'B');
  PivOptions o;
  const double raw = uniform_errors(analyze(a, b, o).field, 2.5).rms();
  o.final_smoothing = 1.0;
  const double smoothed = uniform_errors(analyze(a, b, o).field, 2.5).rms();
  EXPECT_LT(smoothed, 0.8 * raw) << raw << " -> " << smoothed;
}

// In a gradient a border node's neighbourhood is one-sided: without the
// extrapolated stand-ins the whole first and last rows of a linear shear
// fail the median test (and further sweeps would eat inwards).
TEST(PivValidation, MedianTestKeepsTheBorderRowsOfALinearShear) {
  PivOptions o;
  o.windows_px = {32, 32};  // 0.32 px between rows: 3.2 eps
  const auto r = analyze(synthetic("linshear", 'A'), synthetic("linshear", 'B'), o);
  const auto& f = r.field;
  int border = 0, valid = 0;
  for (std::size_t i = 0; i < f.ny(); ++i)
    for (std::size_t j = 0; j < f.nx(); ++j) {
      if (i != 0 && j != 0 && i + 1 != f.ny() && j + 1 != f.nx()) continue;
      // Near the corners the neighbourhood stays lopsided (known limit).
      const bool corner_i = i < 3 || i + 3 >= f.ny(), corner_j = j < 3 || j + 3 >= f.nx();
      if (corner_i && corner_j) continue;
      ++border;
      const std::size_t k = f.index(i, j);
      valid += f.valid[k] && std::abs(f.u[k] - 0.02 * (f.y[i] - 256.0)) < 0.05;
    }
  EXPECT_GE(valid, border * 95 / 100) << valid << " of " << border;
}
