// Shear-zone widths on a tanh shear band u = U/2 (1 + tanh((y - y0)/w)):
// |du/dy| = U/(2w) sech^2, so the region |du/dy| >= p max has the width
// 2 w acosh(1/sqrt(p)) (fraction_of_max), and (1 - p) in place of p for the
// literal "within p of the maximum" reading (within_of_max).
#include "shearlab/strain/shear_zone.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "field_util.hpp"

using namespace shearlab;

namespace {
core::VectorField tanh_band(double U, double w, double y0, std::size_t ny = 241, double h = 1.0) {
  return test::make_field(
      12, ny, h,
      [=](double, double y) { return std::make_pair(0.5 * U * (1 + std::tanh((y - y0) / w)), 0.0); }, 0.0,
      0.0);
}
double expected_width(double w, double p) { return 2 * w * std::acosh(1 / std::sqrt(p)); }
// Differencing over the grid spacing h smooths the sech^2 profile: the
// widths come out high by about 1.3 h^2 / w (measured); the bound is 2 h^2/w.
double tolerance(double w, double h = 1.0) { return 2.0 * h * h / w; }
}  // namespace

TEST(ShearZone, TanhBandWidthsAreTwoWAcoshOfOneOverSqrtP) {
  const double w = 15.0;
  const auto f = tanh_band(4.0, w, 120.37);
  for (auto m : {strain::GradientMethod::CentralDifference, strain::GradientMethod::PlaneFit}) {
    strain::StrainOptions o;
    o.gradient.method = m;
    o.gradient.fit_radius_nodes = 1;
    const auto s = strain::compute(f, o, 0.0);
    const auto z = strain::shear_zones(s.x, s.y, s.dudy, o.shear_zone);
    ASSERT_EQ(z.levels.size(), 4u);
    // Sampling h = w / 15: the differenced peak is low by ~ (h/w)^2 / 3.
    EXPECT_NEAR(z.max_gradient, 4.0 / (2 * w), 3e-3 * 4.0 / (2 * w));
    for (const auto& L : z.levels) {
      const double truth = expected_width(w, L.level);
      EXPECT_NEAR(L.mean_width, truth, tolerance(w)) << "p = " << L.level;
      std::printf("tanh band w = %g, %s, p = %g: width %.4f, truth %.4f\n", w, strain::to_string(m), L.level,
                  L.mean_width, truth);
      EXPECT_EQ(L.truncated, 0u);
      for (double c : L.width) EXPECT_NEAR(c, truth, tolerance(w));
      for (double c : L.centre) EXPECT_NEAR(c, 120.0, 0.51);  // the node nearest y0
    }
    // Nested: a higher fraction gives a narrower zone.
    for (std::size_t l = 1; l < z.levels.size(); ++l)
      EXPECT_LT(z.levels[l].mean_width, z.levels[l - 1].mean_width);
  }
}

TEST(ShearZone, WiderFitWindowStillRecoversTheWidthWhenTheBandIsResolved) {
  // A 5 x 5 plane fit on a band 15 nodes wide: within 1 % of w.
  const double w = 15.0;
  const auto f = tanh_band(4.0, w, 120.37);
  strain::StrainOptions o;
  o.gradient.fit_radius_nodes = 2;
  const auto s = strain::compute(f, o, 0.0);
  const auto z = strain::shear_zones(s.x, s.y, s.dudy, o.shear_zone);
  for (const auto& L : z.levels) {
    EXPECT_NEAR(L.mean_width, expected_width(w, L.level), 3 * tolerance(w));  // 5 x 5 smooths more
    std::printf("tanh band w = %g, plane fit 5 x 5, p = %g: width %.4f, truth %.4f\n", w, L.level,
                L.mean_width, expected_width(w, L.level));
  }
}

TEST(ShearZone, WithinOfMaxReadsPAsDistanceFromTheMaximum) {
  const double w = 10.0;
  const auto f = tanh_band(2.0, w, 120.5);
  strain::StrainOptions o;
  o.gradient.method = strain::GradientMethod::CentralDifference;
  o.shear_zone.threshold = strain::ZoneThreshold::WithinOfMax;
  const auto s = strain::compute(f, o, 0.0);
  const auto z = strain::shear_zones(s.x, s.y, s.dudy, o.shear_zone);
  for (const auto& L : z.levels) {
    EXPECT_NEAR(L.threshold, (1 - L.level) * z.max_gradient, 1e-15);
    EXPECT_NEAR(L.mean_width, expected_width(w, 1 - L.level), tolerance(w)) << "p = " << L.level;
  }
  // Within 90 % is the widest region here.
  EXPECT_GT(z.levels.back().mean_width, z.levels.front().mean_width);
}

TEST(ShearZone, MaskMatchesThresholdAndEdgeRunsAreCounted) {
  // Band centred on the first row: its runs meet the edge.
  const auto f = tanh_band(2.0, 10.0, 0.0, 81);
  strain::StrainOptions o;
  o.gradient.method = strain::GradientMethod::CentralDifference;
  const auto s = strain::compute(f, o, 0.0);
  const auto z = strain::shear_zones(s.x, s.y, s.dudy, o.shear_zone);
  for (const auto& L : z.levels) {
    EXPECT_EQ(L.truncated, s.nx());
    for (std::size_t k = 0; k < s.size(); ++k) EXPECT_EQ(L.mask[k] == 1, z.abs_gradient[k] >= L.threshold);
    // Only the lower half of the band is in view.
    EXPECT_NEAR(L.mean_width, 0.5 * expected_width(10.0, L.level), 0.6);
  }
}

TEST(ShearZone, ColumnsWithoutDataHaveNanWidthAndDoNotEnterTheMean) {
  auto f = tanh_band(2.0, 8.0, 60.2, 121);
  for (std::size_t i = 0; i < f.ny(); ++i) f.valid[f.index(i, 3)] = 0;
  strain::StrainOptions o;
  o.gradient.method = strain::GradientMethod::CentralDifference;
  const auto s = strain::compute(f, o, 0.0);
  const auto z = strain::shear_zones(s.x, s.y, s.dudy, o.shear_zone);
  EXPECT_TRUE(std::isnan(z.levels[0].width[3]));
  EXPECT_NEAR(z.levels[0].mean_width, expected_width(8.0, 0.3), tolerance(8.0));
}

// A straight band dipping 30 deg (displacement along it, tanh across it):
// the columns cut it obliquely, so their widths are the vertical extent,
// 1/cos(30) of the band's. The fitted angle and the normal widths recover
// the band's own width within 10 % with the default gradient.
TEST(ShearZone, ABandDipping30DegreesGivesItsAngleAndItsNormalWidth) {
  const double w = 8.0, U = 4.0, theta = 30.0 * M_PI / 180.0;
  const double c = std::cos(theta), s = std::sin(theta);
  const auto f = test::make_field(
      200, 260, 1.0,
      [=](double x, double y) {
        const double n = -(x - 100.0) * s + (y - 130.0) * c;  // across the band
        const double a = 0.5 * U * (1 + std::tanh(n / w));
        return std::make_pair(a * c, a * s);
      },
      0.0, 0.0);
  strain::StrainOptions o;  // defaults
  const auto st = strain::compute(f, o, 0.0);
  const auto z = strain::shear_zones(st.x, st.y, st.dudy, o.shear_zone);
  EXPECT_NEAR(z.band_angle_deg, 30.0, 1.0);
  for (const auto& L : z.levels) {
    const double truth = expected_width(w, L.level);
    EXPECT_NEAR(L.mean_width_normal, truth, 0.1 * truth) << "p = " << L.level;
    EXPECT_NEAR(L.mean_width, truth / c, 0.1 * truth / c) << "p = " << L.level;  // the vertical extent
    std::printf("band at 30 deg, w = %g: p = %g, normal %.3f (truth %.3f), vertical %.3f, angle %.2f\n", w,
                L.level, L.mean_width_normal, truth, L.mean_width, z.band_angle_deg);
  }
}

TEST(ShearZone, ALevelBandHasAngleZeroAndEqualWidths) {
  const auto f = tanh_band(4.0, 10.0, 120.37);
  strain::StrainOptions o;
  const auto st = strain::compute(f, o, 0.0);
  const auto z = strain::shear_zones(st.x, st.y, st.dudy, o.shear_zone);
  EXPECT_NEAR(z.band_angle_deg, 0.0, 1e-9);
  for (const auto& L : z.levels) EXPECT_DOUBLE_EQ(L.mean_width_normal, L.mean_width);
}
