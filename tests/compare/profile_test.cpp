// Velocity profiles and the sigmoid fit (compare/profile.hpp) on fields
// whose answer is known in closed form.
#include "shearlab/compare/profile.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "shearlab/core/error.hpp"

using namespace shearlab;

namespace {

/// A header with a 20 x 30 grid and the calibration that makes u = 1 px per
/// pair equal to the shear speed.
core::PivHeader header() {
  core::PivHeader h;
  for (int k = 0; k < 20; ++k) h.x_px.push_back(8.0 * k + 7.5);
  for (int k = 0; k < 30; ++k) h.y_px.push_back(8.0 * k + 7.5);
  h.calibration.mm_per_px = 0.1;
  h.calibration.frame_interval_s = 0.5;
  h.calibration.shear_speed_mm_per_s = 0.2;  // 1 px per pair = 0.1 mm / 0.5 s
  return h;
}

core::PivPair pair_of(const core::PivHeader& h, double (*u)(double x, double y)) {
  core::PivPair p;
  p.field.x = h.x_px;
  p.field.y = h.y_px;
  p.field.allocate();
  for (std::size_t r = 0; r < h.y_px.size(); ++r)
    for (std::size_t c = 0; c < h.x_px.size(); ++c) p.field.u[p.field.index(r, c)] = u(h.x_px[c], h.y_px[r]);
  return p;
}

double tanh_band(double, double y) { return 0.5 * (1 + std::tanh((y - 120.0) / 20.0)); }
// The outer columns carry garbage: only the middle third may be averaged.
double middle_only(double x, double y) { return (x < 55 || x > 104) ? 99.0 : tanh_band(x, y); }

}  // namespace

TEST(VelocityProfile, IsTheMeanOverTheMiddleThirdInUnitsOfTheShearSpeed) {
  const auto h = header();
  std::vector<core::PivPair> pairs = {pair_of(h, middle_only), pair_of(h, middle_only)};
  pairs[1].field.valid[pairs[1].field.index(3, 10)] = 0;  // a rejected vector is left out
  pairs[1].field.u[pairs[1].field.index(3, 10)] = 1e6;
  const auto p = compare::velocity_profile(h, pairs, {0, 1});
  ASSERT_EQ(p.vx_norm.size(), 30u);
  EXPECT_EQ(p.pairs, 2u);
  for (std::size_t r = 0; r < 30; ++r) {
    EXPECT_NEAR(p.vx_norm[r], tanh_band(0, h.y_px[r]), 1e-12) << r;
    EXPECT_NEAR(p.std[r], 0.0, 1e-6);
  }
  EXPECT_EQ(p.count[0], 2u * 7u);  // round(20 / 3) = 7 columns, both pairs
  EXPECT_EQ(p.count[3], 2u * 7u - 1u);
}

TEST(VelocityProfile, NeedsTheFullCalibration) {
  auto h = header();
  h.calibration.shear_speed_mm_per_s = 0;
  const std::vector<core::PivPair> pairs = {pair_of(h, tanh_band)};
  try {
    compare::velocity_profile(h, pairs, {0});
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("shear_speed_mm_per_s"), std::string::npos) << e.what();
  }
  EXPECT_THROW(compare::velocity_profile(header(), pairs, {3}), InputError);
}

TEST(SigmoidFit, RecoversTheParametersOfAnExactSigmoid) {
  std::vector<double> y, v;
  compare::SigmoidFit truth;
  truth.lo = 0.02;
  truth.hi = 0.97;
  truth.centre_px = 131.0;
  truth.width_px = 9.5;
  for (int k = 0; k < 40; ++k) {
    y.push_back(6.0 * k);
    v.push_back(compare::sigmoid(truth, y.back()));
  }
  v[5] = std::nan("");  // missing rows are skipped
  const auto f = compare::fit_sigmoid(y, v);
  ASSERT_TRUE(f.ok);
  EXPECT_EQ(f.rows, 39u);
  EXPECT_NEAR(f.lo, truth.lo, 1e-6);
  EXPECT_NEAR(f.hi, truth.hi, 1e-6);
  EXPECT_NEAR(f.centre_px, truth.centre_px, 1e-5);
  EXPECT_NEAR(f.width_px, truth.width_px, 1e-5);
  EXPECT_LT(f.rmse, 1e-8);
}

TEST(SigmoidFit, ADecreasingProfileGivesAPositiveWidthWithTheLevelsSwapped) {
  std::vector<double> y, v;
  for (int k = 0; k < 30; ++k) {
    y.push_back(k);
    v.push_back(1.0 - 1.0 / (1.0 + std::exp(-(k - 14.0) / 2.0)));
  }
  const auto f = compare::fit_sigmoid(y, v);
  ASSERT_TRUE(f.ok);
  EXPECT_GT(f.width_px, 0);
  EXPECT_NEAR(f.width_px, 2.0, 1e-5);
  EXPECT_NEAR(f.lo, 1.0, 1e-6);
  EXPECT_NEAR(f.hi, 0.0, 1e-6);
  for (std::size_t k = 0; k < y.size(); ++k) EXPECT_NEAR(compare::sigmoid(f, y[k]), v[k], 1e-6);
}

TEST(SigmoidFit, TooFewRowsIsNotAFit) { EXPECT_FALSE(compare::fit_sigmoid({1, 2, 3}, {0, 0.5, 1}).ok); }
