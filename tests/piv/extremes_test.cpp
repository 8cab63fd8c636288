// PIV at the extremes of its input (issue: results stay stable at the
// extremes): half the particles leaving the sheet, a 4-bit dynamic range,
// a displacement jump across one pixel. Each gives finite, mostly valid
// output, and accurate output where the physics allows it. Pairs from the
// independent erf generator (erf_particles.hpp).
#include <gtest/gtest.h>

#include <cmath>

#include "erf_particles.hpp"
#include "shearlab/piv/accuracy.hpp"
#include "shearlab/piv/options.hpp"
#include "shearlab/piv/piv.hpp"

using namespace shearlab;
using namespace shearlab::piv;

namespace {

constexpr int kSize = 320;

PivResult run(const core::ImageF& A, const core::ImageF& B) {
  PivOptions o;
  o.windows_px = {32, 16};
  o.threads = 1;
  return Analyzer(o, kSize, kSize).analyze(A, B);
}

double valid_share(const core::VectorField& f) { return double(f.count_valid()) / double(f.size()); }

void expect_finite_where_valid(const core::VectorField& f) {
  for (std::size_t k = 0; k < f.size(); ++k)
    if (f.valid[k]) {
      ASSERT_TRUE(std::isfinite(f.u[k]) && std::isfinite(f.v[k])) << k;
    }
}

const piv::testing::DisplacementField kShift = [](double, double, double& u, double& v) {
  u = 1.3, v = -0.6;
};

}  // namespace

TEST(PivExtremes, ThirtyPercentOfTheParticlesLeavingTheSheetGiveRightOrFlaggedVectors) {
  // With 30 % of the pairs lost a 16 px window holds about 3.5 pairs: many
  // peaks drown in the noise. Those vectors must be flagged, the valid ones
  // right. Measured: 79 % valid, 18 of them off by more than 0.5 px (1.5 %).
  // At 50 % loss 57 % are valid and 60 of those (6.9 %) are wrong: the peak
  // ratio and correlation of a wrong peak (1.1-2.6, 0.34-0.76) overlap the
  // right ones', and clusters of them pass the median test (docs/piv.md,
  // "Not done / limits").
  piv::testing::ErfPairOptions o;
  o.size_px = kSize;
  o.loss = 0.3;
  core::ImageF A, B;
  piv::testing::render_erf_pair(kShift, o, A, B);
  const auto r = run(A, B);
  expect_finite_where_valid(r.field);
  const auto& f = r.field;
  double s2 = 0;
  int n = 0, wrong = 0;
  for (std::size_t k = 0; k < f.size(); ++k) {
    if (!f.valid[k]) continue;
    const double e = std::hypot(f.u[k] - 1.3, f.v[k] + 0.6);
    wrong += e > 0.5;
    s2 += e * e;
    ++n;
  }
  EXPECT_GT(n, int(f.size() / 3));  // measured 57 % valid
  EXPECT_LT(wrong, n / 50) << wrong << " of " << n;
  RecordProperty("valid_share", std::to_string(valid_share(f)));
  RecordProperty("valid_wrong", std::to_string(wrong));
  RecordProperty("valid_rms_px", std::to_string(std::sqrt(s2 / n)));
}

TEST(PivExtremes, AFourBitDynamicRangeStillGivesTheShift) {
  piv::testing::ErfPairOptions o;
  o.size_px = kSize;
  o.full_scale = 15.0;  // 16 grey levels, as a 16-bit camera with a 4-bit signal
  core::ImageF A, B;
  piv::testing::render_erf_pair(kShift, o, A, B);
  const auto r = run(A, B);
  expect_finite_where_valid(r.field);
  EXPECT_GT(valid_share(r.field), 0.95);
  const auto e = field_errors(r.field, kShift);
  EXPECT_LT(e.rms(), 0.05) << e.rms_u << " " << e.rms_v;
  RecordProperty("rms_px", std::to_string(e.rms()));
}

TEST(PivExtremes, AJumpAcrossOnePixelGivesFiniteOutputAndBothSidesAwayFromIt) {
  // u jumps from 0 to 2 px at y = 160 (a band one pixel wide)
  const piv::testing::DisplacementField jump = [](double, double y, double& u, double& v) {
    u = y < kSize / 2.0 ? 0.0 : 2.0;
    v = 0;
  };
  piv::testing::ErfPairOptions o;
  o.size_px = kSize;
  core::ImageF A, B;
  piv::testing::render_erf_pair(jump, o, A, B);
  const auto r = run(A, B);
  expect_finite_where_valid(r.field);
  EXPECT_GT(valid_share(r.field), 0.9);
  // away from the jump (more than a window), both sides are right
  double worst = 0;
  int n = 0;
  for (std::size_t i = 0; i < r.field.ny(); ++i)
    for (std::size_t j = 0; j < r.field.nx(); ++j) {
      const std::size_t k = r.field.index(i, j);
      const double y = r.field.y[i];
      if (!r.field.valid[k] || std::abs(y - kSize / 2.0) < 24 || y < 24 || y > kSize - 24) continue;
      worst = std::max(worst, std::abs(r.field.u[k] - (y < kSize / 2.0 ? 0.0 : 2.0)));
      ++n;
    }
  EXPECT_GT(n, 100);
  EXPECT_LT(worst, 0.15);
}

// A pair with no motion gives zero, not a sub-pixel bias: the correlation of
// a window with itself is symmetric about its peak, with the defaults and
// with the beads preset (deformation, iterations, CLAHE). Zero to the float
// FFT's round-off: exactly 0 with the defaults, up to 4e-7 px with the beads
// preset on this pair (its 48 px FFT is not exactly symmetric).
TEST(PivExtremes, AZeroDisplacementPairGivesExactlyZero) {
  piv::testing::ErfPairOptions eo;
  eo.size_px = kSize;
  core::ImageF A, B;
  const piv::testing::DisplacementField none = [](double, double, double& u, double& v) { u = v = 0; };
  piv::testing::render_erf_pair(none, eo, A, B);
  PivOptions beads = options_from_json(preset_json("beads"));
  beads.threads = 1;
  for (const PivOptions& o : {PivOptions{}, beads}) {
    const auto r = Analyzer(o, kSize, kSize).analyze(A, A);
    EXPECT_GT(valid_share(r.field), 0.99);
    for (std::size_t k = 0; k < r.field.size(); ++k)
      if (r.field.valid[k]) {
        ASSERT_LT(std::abs(r.field.u[k]), 1e-6) << k;
        ASSERT_LT(std::abs(r.field.v[k]), 1e-6) << k;
      }
  }
}

namespace {
// rms error of the valid vectors two nodes from the border, and their share.
std::pair<double, double> error_and_valid(const core::VectorField& f,
                                          const piv::testing::DisplacementField& d) {
  double e2 = 0;
  int n = 0, valid = 0, all = 0;
  for (std::size_t i = 2; i + 2 < f.ny(); ++i)
    for (std::size_t j = 2; j + 2 < f.nx(); ++j) {
      const std::size_t k = f.index(i, j);
      ++all;
      if (!f.valid[k]) continue;
      ++valid;
      double u, v;
      d(f.x[j], f.y[i], u, v);
      e2 += std::pow(f.u[k] - u, 2) + std::pow(f.v[k] - v, 2);
      ++n;
    }
  return {std::sqrt(e2 / std::max(n, 1)), double(valid) / std::max(all, 1)};
}
}  // namespace

// 27 px with a 32 px first window: beyond half of it, circular correlation
// aliases the peak to 27 - 32 = -5 px. The probe (64 px windows) sees 27 px
// and puts 128 and 64 px passes in front, so the shift is recovered.
TEST(PivExtremes, ADisplacementBeyondHalfTheFirstWindowIsRecoveredByTheAutomaticFirstWindow) {
  const piv::testing::DisplacementField big = [](double, double, double& u, double& v) {
    u = 27.3, v = -4.4;
  };
  core::ImageF A, B;
  piv::testing::render_erf_pair(big, {}, A, B);  // the default 320 px pair
  PivOptions o;
  o.windows_px = {32, 16};
  const auto r = Analyzer(o, kSize, kSize).analyze(A, B);
  EXPECT_NEAR(r.summary.probe_displacement_px, std::hypot(27.3, 4.4), 0.3);
  ASSERT_GE(r.summary.passes.size(), 4u);
  EXPECT_EQ(r.summary.passes[0].window_px, 128);
  EXPECT_EQ(r.summary.passes[1].window_px, 64);
  const auto [err, share] = error_and_valid(r.field, big);
  EXPECT_LT(err, 0.05);
  EXPECT_GT(share, 0.95);
  // Without it the configured passes alias: the vectors are wrong.
  o.auto_first_window = false;
  const auto bad = Analyzer(o, kSize, kSize).analyze(A, B);
  EXPECT_EQ(bad.summary.passes[0].window_px, 32);
  EXPECT_GT(error_and_valid(bad.field, big).first, 5.0);
}

// A shear of 0.1 moves the image edges by 16 px, half the first window: the
// probe grows it, and the field is measured everywhere.
TEST(PivExtremes, AStrongShearGrowsTheFirstWindowAndIsMeasured) {
  const piv::testing::DisplacementField shear = [](double, double y, double& u, double& v) {
    u = 0.1 * (y - 160.0), v = 0.0;
  };
  core::ImageF A, B;
  piv::testing::render_erf_pair(shear, {}, A, B);  // the default 320 px pair
  PivOptions o;
  o.windows_px = {32, 16};
  const auto r = Analyzer(o, kSize, kSize).analyze(A, B);
  EXPECT_GT(r.summary.passes[0].window_px, 32);
  const auto [err, share] = error_and_valid(r.field, shear);
  EXPECT_LT(err, 0.1);
  EXPECT_GT(share, 0.95);
}

// A small displacement leaves the configured passes alone.
TEST(PivExtremes, ASmallDisplacementKeepsTheConfiguredWindows) {
  core::ImageF A, B;
  piv::testing::render_erf_pair(kShift, {}, A, B);  // the default 320 px pair
  const auto r = run(A, B);
  EXPECT_EQ(r.summary.passes[0].window_px, 32);
  EXPECT_NEAR(r.summary.probe_displacement_px, std::hypot(1.3, 0.6), 0.1);
}

// Half of both images saturated (glare over the right half): no valid
// vector there, with or without the automatic mask, and the left half is
// measured as if the glare were not there.
TEST(PivExtremes, ASaturatedHalfGivesNoVectorsThereAndKeepsTheOtherHalf) {
  core::ImageF A, B;
  piv::testing::render_erf_pair(kShift, {}, A, B);  // the default 320 px pair
  for (core::ImageF* im : {&A, &B})
    for (int r = 0; r < kSize; ++r)
      for (int c = kSize / 2; c < kSize; ++c) im->at(r, c) = 255.0f;
  for (bool automatic : {false, true}) {
    PivOptions o;
    o.windows_px = {32, 16};
    o.mask.auto_mask = automatic;
    const auto r = Analyzer(o, kSize, kSize).analyze(A, B);
    const auto& f = r.field;
    int left = 0, left_ok = 0;
    for (std::size_t i = 2; i + 2 < f.ny(); ++i)
      for (std::size_t j = 0; j < f.nx(); ++j) {
        const std::size_t k = f.index(i, j);
        if (f.x[j] - 7.5 >= kSize / 2) {
          EXPECT_FALSE(f.valid[k]) << "saturated node " << k;
        }
        if (f.x[j] + 7.5 < kSize / 2 - 16 && j >= 2) {
          ++left;
          left_ok += f.valid[k] && std::abs(f.u[k] - 1.3) < 0.05 && std::abs(f.v[k] + 0.6) < 0.05;
        }
      }
    EXPECT_GT(left_ok, 0.97 * left) << (automatic ? "auto mask" : "no mask");
  }
}

// A shear of 0.2 (the edges move +-32 px) breaks some windows: without the
// uncertainty limit 31 vectors off by more than 0.5 px pass validation;
// with the default validation.max_uncertainty_px (0.3) 8 do, and the rest
// are left empty, while the right vectors stay.
TEST(PivExtremes, AnAliasingShearLeavesItsWrongVectorsEmptyByTheirUncertainty) {
  const piv::testing::DisplacementField shear = [](double, double y, double& u, double& v) {
    u = 0.2 * (y - 160.0), v = 0.0;
  };
  core::ImageF A, B;
  piv::testing::render_erf_pair(shear, {}, A, B);  // the default 320 px pair
  auto wrong_share = [&](double limit) {
    PivOptions o;
    o.windows_px = {32, 16};
    o.validation.max_uncertainty_px = limit;
    const auto r = Analyzer(o, kSize, kSize).analyze(A, B);
    int valid = 0, wrong = 0;
    const auto& f = r.field;
    for (std::size_t i = 2; i + 2 < f.ny(); ++i)
      for (std::size_t j = 2; j + 2 < f.nx(); ++j) {
        const std::size_t k = f.index(i, j);
        if (!f.valid[k]) continue;
        ++valid;
        double u, v;
        shear(f.x[j], f.y[i], u, v);
        wrong += std::hypot(f.u[k] - u, f.v[k] - v) > 0.5;
      }
    std::printf("max_uncertainty_px %g: %d valid, %d wrong\n", limit, valid, wrong);
    return std::make_pair(wrong, valid);
  };
  const auto off = wrong_share(0.0), on = wrong_share(0.3);
  EXPECT_GT(off.first, 20);  // the failure this guards against: 31 wrong vectors pass
  EXPECT_LT(on.first, 0.35 * off.first);
  EXPECT_GT(on.second, 0.9 * off.second);  // the right vectors stay
}

// Large images are deformed in strips (tile_rows_px): the field must be the
// whole image's, for every interpolation, also where the displacement
// reaches across strips (v = 6 px, sheared in y so strips see different v).
TEST(PivTiling, StripsGiveTheFieldOfTheWholeImage) {
  const piv::testing::DisplacementField shear = [](double x, double y, double& u, double& v) {
    u = 1.2 + 0.01 * y;
    v = -6.0 + 0.004 * x;
  };
  piv::testing::ErfPairOptions eo;
  eo.size_px = kSize;
  core::ImageF A, B;
  piv::testing::render_erf_pair(shear, eo, A, B);
  for (const auto kind : {Interpolation::BSpline5, Interpolation::BSpline3, Interpolation::Bicubic}) {
    PivOptions o;
    o.windows_px = {64, 32, 16};
    o.threads = 2;
    o.interpolation = kind;
    const PivResult whole = Analyzer(o, kSize, kSize).analyze(A, B);
    o.tile_rows_px = 64;  // 7 node rows of 16 px windows per strip: 40 strips
    const PivResult strips = Analyzer(o, kSize, kSize).analyze(A, B);
    const auto &f = whole.field, &t = strips.field;
    ASSERT_EQ(f.size(), t.size());
    double worst = 0, us = 0, ut = 0;
    int differ = 0;
    for (std::size_t k = 0; k < f.size(); ++k) {
      differ += f.valid[k] != t.valid[k];
      if (!f.valid[k] || !t.valid[k]) continue;
      worst = std::max({worst, std::abs(f.u[k] - t.u[k]), std::abs(f.v[k] - t.v[k])});
      us = std::max(us, double(f.extra.at("uncertainty_px")[k]));
      ut = std::max(ut, double(t.extra.at("uncertainty_px")[k]));
    }
    RecordProperty("worst_" + std::to_string(int(kind)), std::to_string(worst));
    EXPECT_EQ(differ, 0) << int(kind);
    EXPECT_LT(worst, 1e-6) << int(kind);  // measured 0: the strip margins leave no trace
    EXPECT_NEAR(us, ut, 1e-3) << int(kind);
    EXPECT_GT(f.count_valid(), f.size() * 9 / 10) << int(kind);
  }
}
