// Accuracy against truth: the synthetic set (rendered at test time with the
// anchor set's cases, synthetic_set.hpp) and the real DIC Challenge images
// (tests/data/dice_challenge5, 14).
#include <gtest/gtest.h>

#include <cstdio>

#include "piv_test_util.hpp"
#include "shearlab/core/csv.hpp"

using namespace shearlab;
using namespace shearlab::piv;
using namespace shearlab::piv::testing;

namespace {
std::string pair_file(const std::string& name, char ab) { return synthetic_dir() + name + "_" + ab + ".png"; }
std::string shift_name(int tenths) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "uniform_s%d.%d", tenths / 10, tenths % 10);
  return buf;
}
}  // namespace

// Shifts 0-1 px in 0.1 px steps with v = -u/2: the issue asks rms <= 0.02 px
// (goal 0.01) and no peak locking. Peak locking shows as a bias that swings
// with the fractional shift; the bias curve must stay flat within 0.005 px.
TEST(PivAccuracy, UniformSubPixelShiftsHaveLowRmsAndFlatBiasCurve) {
  double worst_rms = 0.0, worst_bias = 0.0;
  for (int t = 0; t <= 10; ++t) {
    const double S = t / 10.0;
    const auto r = analyze_files(pair_file(shift_name(t), 'A'), pair_file(shift_name(t), 'B'));
    const auto e = errors(r.field, [&](double, double, double& u, double& v) {
      u = S;
      v = -S / 2;
    });
    EXPECT_EQ(e.outliers, 0) << shift_name(t);
    EXPECT_LE(e.rms(), 0.012) << shift_name(t) << " rms_u " << e.rms_u << " rms_v " << e.rms_v;
    EXPECT_LE(std::abs(e.bias_u), 0.005) << shift_name(t) << " bias_u " << e.bias_u;
    EXPECT_LE(std::abs(e.bias_v), 0.005) << shift_name(t) << " bias_v " << e.bias_v;
    worst_rms = std::max(worst_rms, e.rms());
    worst_bias = std::max({worst_bias, std::abs(e.bias_u), std::abs(e.bias_v)});
  }
  RecordProperty("worst_rms_px", std::to_string(worst_rms));
  RecordProperty("worst_bias_px", std::to_string(worst_bias));
}

TEST(PivAccuracy, ZeroDisplacementGivesExactlyZero) {
  const auto r = analyze_files(pair_file("uniform_s0.0", 'A'), pair_file("uniform_s0.0", 'B'));
  ASSERT_GT(r.field.size(), 0u);
  // 16 px windows at 0.02 particles/px: about 0.7 % hold no particle at all
  // (Poisson, mean 5); those are blank, hence not valid, and replaced.
  EXPECT_GE(valid_fraction(r.field), 0.99);
  for (std::size_t k = 0; k < r.field.size(); ++k) {
    EXPECT_NEAR(r.field.u[k], 0.0, 1e-4);
    EXPECT_NEAR(r.field.v[k], 0.0, 1e-4);
  }
}

TEST(PivAccuracy, LargerShiftsAndNoiseStayAccurate) {
  struct C {
    const char* name;
    double S, bound;
  };
  // OpenPIV windef on the same pairs: 0.0214, 0.0249, 0.0276 (anchors/piv.md).
  for (const C c :
       {C{"uniform_s2.5", 2.5, 0.013}, C{"uniform_s5.3", 5.3, 0.012}, C{"uniform_s2.5_n5", 2.5, 0.024}}) {
    const auto r = analyze_files(pair_file(c.name, 'A'), pair_file(c.name, 'B'));
    const auto e = errors(r.field, [&](double, double, double& u, double& v) {
      u = c.S;
      v = -c.S / 2;
    });
    EXPECT_LE(e.outliers, 1) << c.name;
    EXPECT_LE(e.rms(), c.bound) << c.name << " rms_u " << e.rms_u << " rms_v " << e.rms_v;
  }
}

TEST(PivAccuracy, LinearShearIsRecovered) {
  const auto r = analyze_files(pair_file("linshear", 'A'), pair_file("linshear", 'B'));
  const auto e = errors(r.field, [](double, double y, double& u, double& v) {
    u = 0.02 * (y - 256.0);
    v = 0.0;
  });
  EXPECT_EQ(e.outliers, 0);
  EXPECT_LE(e.rms(), 0.010) << "rms_u " << e.rms_u << " rms_v " << e.rms_v;  // OpenPIV: 0.0269
}

// u = 2 (1 + erf((y - 256) / 12)): max du/dy 0.19 across a 16 px window.
TEST(PivAccuracy, ErfShearBandWithinGoal) {
  const auto r = analyze_files(pair_file("shearband", 'A'), pair_file("shearband", 'B'));
  const auto e = errors(r.field, [](double, double y, double& u, double& v) {
    u = 2.0 * (1.0 + std::erf((y - 256.0) / 12.0));
    v = 0.0;
  });
  EXPECT_LE(e.outliers, 2);
  EXPECT_LE(e.rms(), 0.04) << "rms_u " << e.rms_u << " rms_v " << e.rms_v;  // OpenPIV: 0.0545
}

// DIC Challenge Sample 5 (Reu et al. 2018): rigid shifts (0, 0) and
// (0.1, 0.1) px of a speckle image, with noise and reduced contrast.
TEST(PivAccuracy, DicChallengeSample5RigidShiftsMeanErrorBelow0p01) {
  const std::string d = test::data_dir() + "/dice_challenge5/";
  const auto ref = load_image(d + "Sample5 Reference.tif");
  struct C {
    const char* file;
    double s;
  };
  for (const C c : {C{"Sample5-000 X0.00 Y0.00 N2 C75 R10.tif", 0.0},
                    C{"Sample5-001 X0.10 Y0.10 N2 C100 R20.tif", 0.1}}) {
    const auto r = analyze(ref, load_image(d + c.file), PivOptions{});
    const auto e = errors(r.field, [&](double, double, double& u, double& v) { u = v = c.s; });
    EXPECT_GE(valid_fraction(r.field), 0.98) << c.file;
    EXPECT_LE(std::abs(e.bias_u), 0.01) << c.file << " mean error u " << e.bias_u;
    EXPECT_LE(std::abs(e.bias_v), 0.01) << c.file << " mean error v " << e.bias_v;
    EXPECT_LE(e.rms(), 0.05) << c.file;
  }
}

// DIC Challenge Sample 14: u = 0.1 sin(n k1 (x - 100)^2) px for x > 100; the
// local period 2 pi / (2 n k1 (x - 100)) shrinks along x. Where it exceeds
// 4 final windows, the measured amplitude must be within 10 % of the truth:
// least-squares gain of the column-averaged u against the truth, per 128 px
// band of x.
TEST(PivAccuracy, DicChallengeSample14AmplitudeWithin10PercentWherePeriodExceeds4Windows) {
  const std::string d = test::data_dir() + "/dice_challenge14/";
  const auto ref = load_image(d + "Sample14 Reference.tif");
  const double k1 = 3.3115e-6;
  PivOptions o;
  const int ws = o.windows_px.back();
  for (int n : {1, 3, 5}) {
    const auto def = load_image(d + "Sample14 L" + std::to_string(n) + " Amp0.1b.tif");
    const auto r = analyze(ref, def, o);
    const auto& f = r.field;
    EXPECT_GE(valid_fraction(f), 0.97) << "L" << n;
    // Column means of u over the interior rows.
    std::vector<double> col(f.nx(), 0.0);
    for (std::size_t j = 0; j < f.nx(); ++j) {
      double s = 0;
      int c = 0;
      for (std::size_t i = 2; i + 2 < f.ny(); ++i)
        if (std::isfinite(f.u[f.index(i, j)])) {
          s += f.u[f.index(i, j)];
          ++c;
        }
      col[j] = c ? s / c : NAN;
    }
    int bands = 0;
    for (double x0 = 100.0; x0 < f.x.back(); x0 += 128.0) {
      double sum_mt = 0, sum_tt = 0;
      for (std::size_t j = 0; j < f.nx(); ++j) {
        const double x = f.x[j];
        if (x < x0 || x >= x0 + 128.0 || x < 100.0 + ws || !std::isfinite(col[j])) continue;
        const double period = 2.0 * M_PI / (2.0 * n * k1 * (x - 100.0));
        if (period <= 4.0 * ws) continue;
        const double t = 0.1 * std::sin(n * k1 * (x - 100.0) * (x - 100.0));
        sum_mt += col[j] * t;
        sum_tt += t * t;
      }
      if (sum_tt < 0.1 * 0.1 * 4) continue;  // fewer than ~8 columns of signal
      const double gain = sum_mt / sum_tt;
      EXPECT_NEAR(gain, 1.0, 0.10) << "L" << n << " band x in [" << x0 << ", " << x0 + 128 << ")";
      ++bands;
    }
    EXPECT_GE(bands, 10) << "L" << n;
  }
}
