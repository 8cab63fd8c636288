// A PIV sequence (written with core::PivFileWriter): per-pair strain, the
// steady-state window by frames, time or shear strain, and its errors.
#include <gtest/gtest.h>

#include <cmath>

#include "field_util.hpp"
#include "shearlab/core/error.hpp"
#include "shearlab/core/piv_file.hpp"
#include "shearlab/strain/shear_zone.hpp"
#include "test_util.hpp"

using namespace shearlab;

namespace {
// Pairs 0..7 (frames k, k+1). Pairs 2 and 3 carry a narrow band (w = 6 px),
// the others a wide one (w = 20 px), so averaging the wrong pairs shows.
std::vector<core::PivPair> sequence() {
  std::vector<core::PivPair> pairs;
  for (int k = 0; k < 8; ++k) {
    const double w = (k == 2 || k == 3) ? 6.0 : 20.0;
    core::PivPair p;
    p.frame_a = k;
    p.frame_b = k + 1;
    p.file_a = "f" + std::to_string(k) + ".png";
    p.file_b = "f" + std::to_string(k + 1) + ".png";
    p.field = test::make_field(
        10, 321, 1.0,
        [=](double, double y) { return std::make_pair(1.0 + 1.0 * std::tanh((y - 160.3) / w), 0.0); }, 4.0,
        0.0);
    pairs.push_back(p);
  }
  return pairs;
}
double width(double w, double p) { return 2 * w * std::acosh(1 / std::sqrt(p)); }

strain::StrainOptions narrow_window(strain::WindowMode m, double lo, double hi) {
  strain::StrainOptions o;
  o.gradient.method = strain::GradientMethod::CentralDifference;
  o.window.mode = m;
  o.window.range = {lo, hi};
  return o;
}
}  // namespace

TEST(StrainSequence, FrameWindowAveragesOnlyItsPairs) {
  const auto pairs = sequence();
  const auto r = strain::analyze_sequence(pairs, {}, narrow_window(strain::WindowMode::Frames, 2, 4));
  EXPECT_EQ(r.pairs_in_window, 2u);
  EXPECT_EQ(r.in_window[2], 1);
  EXPECT_EQ(r.in_window[3], 1);
  EXPECT_EQ(r.in_window[4], 0);
  EXPECT_EQ(r.dvxdy_unit, "1/frame");
  for (const auto& L : r.zones.levels) EXPECT_NEAR(L.mean_width, width(6.0, L.level), 2.0 / 6.0);
  // Time-averaged strain is the mean of the pairs' strains (here equal).
  const auto single = strain::compute(pairs[2].field, narrow_window(strain::WindowMode::Frames, 2, 4), 0.0);
  for (std::size_t k = 0; k < single.size(); k += 97) EXPECT_NEAR(r.mean.exy[k], single.exy[k], 1e-12);
  const auto all = strain::analyze_sequence(pairs, {}, strain::StrainOptions{});
  EXPECT_EQ(all.pairs_in_window, 8u);
  EXPECT_GT(all.zones.levels[0].mean_width, width(6.0, 0.3) + 5.0);
}

TEST(StrainSequence, TimeWindowUsesTheFrameIntervalAndVelocityPerSecond) {
  core::Calibration cal;
  cal.frame_interval_s = 0.5;
  cal.mm_per_px = 0.1;
  const auto r =
      strain::analyze_sequence(sequence(), cal, narrow_window(strain::WindowMode::TimeS, 1.0, 2.0));
  EXPECT_EQ(r.pairs_in_window, 2u);  // midpoints 1.25 s and 1.75 s
  EXPECT_EQ(r.dvxdy_unit, "1/s");
  // dVx/dy = du/dy / 0.5 s: max of the narrow band 1/(w) per frame -> 2/w per s.
  EXPECT_NEAR(r.zones.max_gradient, 2.0 / 6.0, 0.02 * 2.0 / 6.0);
  EXPECT_NEAR(r.time_mid_s[0], 0.25, 1e-12);
  // No frame interval: a one-line ConfigError.
  EXPECT_THROW(strain::analyze_sequence(sequence(), {}, narrow_window(strain::WindowMode::TimeS, 1.0, 2.0)),
               ConfigError);
}

TEST(StrainSequence, ShearStrainWindowNominalAndMeasured) {
  auto o = narrow_window(strain::WindowMode::ShearStrain, 0.02, 0.04);
  o.window.shear_strain_per_frame = 0.01;  // gamma_mid = 0.01 (k + 0.5)
  const auto r = strain::analyze_sequence(sequence(), {}, o);
  EXPECT_EQ(r.pairs_in_window, 2u);
  EXPECT_EQ(r.in_window[2], 1);
  EXPECT_NEAR(r.gamma_mid[3], 0.035, 1e-12);
  // Measured: each pair shifts the bottom by ~2 px relative to the top over
  // 320 px, gamma ~ 1/160 per pair; pairs 2 and 3 sit at 2.5 and 3.5 of it.
  const double inc = 2.0 / 320.0;
  auto m = narrow_window(strain::WindowMode::ShearStrain, 2.0 * inc, 4.0 * inc);
  const auto q = strain::analyze_sequence(sequence(), {}, m);
  for (std::size_t p = 0; p < 8; ++p) EXPECT_NEAR(q.gamma_increment[p], inc, 0.05 * inc);
  EXPECT_NEAR(q.gamma_mid[2], 2.5 * inc, 0.1 * inc);
  EXPECT_EQ(q.pairs_in_window, 2u);
  for (const auto& L : q.zones.levels) EXPECT_NEAR(L.mean_width, width(6.0, L.level), 2.0 / 6.0);
}

TEST(StrainSequence, WindowOutsideTheSequenceIsAOneLineError) {
  try {
    strain::analyze_sequence(sequence(), {}, narrow_window(strain::WindowMode::Frames, 100, 200));
    FAIL();
  } catch (const ConfigError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("selects no pair"), std::string::npos) << m;
    EXPECT_NE(m.find("0.5 to 7.5 frames"), std::string::npos) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos);
  }
}

TEST(StrainSequence, PivFileRoundTripFeedsTheSequence) {
  test::TempDir tmp;
  core::PivHeader h;
  const auto pairs = sequence();
  h.x_px = pairs[0].field.x;
  h.y_px = pairs[0].field.y;
  for (int k = 0; k <= 8; ++k) h.frame_files.push_back("f" + std::to_string(k) + ".png");
  h.calibration.mm_per_px = 0.05;
  auto w = core::PivFileWriter::create(tmp / "p.h5", h);
  for (std::size_t k = 0; k < pairs.size(); ++k) w.write_pair(std::int64_t(k), pairs[k]);
  w.close();
  const auto back = core::read_piv_pairs(tmp / "p.h5");
  ASSERT_EQ(back.size(), 8u);
  const auto r = strain::analyze_sequence(back, core::read_piv_header(tmp / "p.h5").calibration,
                                          narrow_window(strain::WindowMode::Frames, 2, 4));
  EXPECT_NEAR(r.zones.levels[0].mean_width, width(6.0, 0.3), 2.0 / 6.0);
}
