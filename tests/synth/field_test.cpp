// The displacement fields are exact: each kind against its formula.
#include <gtest/gtest.h>

#include <cmath>

#include "shearlab/core/error.hpp"
#include "shearlab/synth/synth.hpp"

namespace shearlab::synth {
namespace {

constexpr double kPi = 3.141592653589793238462643;

TEST(SynthField, UniformIsConstantEverywhere) {
  FieldSpec f;
  f.kind = FieldKind::Uniform;
  f.u0_px = 0.37;
  f.v0_px = -1.25;
  for (double x : {-100.0, 0.0, 13.3, 511.0})
    for (double y : {-7.0, 0.0, 250.5, 1000.0}) {
      auto [u, v] = displacement(f, x, y);
      EXPECT_EQ(u, 0.37);
      EXPECT_EQ(v, -1.25);
    }
}

TEST(SynthField, LinearShearIsProportionalToDistanceFromZeroRow) {
  FieldSpec f;
  f.kind = FieldKind::LinearShear;
  f.shear_rate = 0.02;
  f.y0_px = 256.0;
  f.u0_px = 0.5;
  for (double y : {0.0, 100.0, 256.0, 400.0}) {
    auto [u, v] = displacement(f, 17.0, y);
    EXPECT_NEAR(u, 0.5 + 0.02 * (y - 256.0), 1e-14);
    EXPECT_EQ(v, 0.0);
  }
  // Independent of x.
  EXPECT_EQ(displacement(f, 0.0, 10.0).first, displacement(f, 900.0, 10.0).first);
}

TEST(SynthField, TanhBandSpansUWithDilationAboveTheBand) {
  FieldSpec f;
  f.kind = FieldKind::TanhBand;
  f.U_px = 3.0;
  f.w_px = 28.0;
  f.y0_px = 200.0;
  f.dilation_px = 0.2;
  auto top = displacement(f, 5.0, 200.0 - 40 * 28.0);
  auto bottom = displacement(f, 5.0, 200.0 + 40 * 28.0);
  auto mid = displacement(f, 5.0, 200.0);
  EXPECT_NEAR(top.first, 3.0, 1e-12);     // the part above the band moves by U
  EXPECT_NEAR(top.second, -0.2, 1e-12);   // and rises by the dilation (y down)
  EXPECT_NEAR(bottom.first, 0.0, 1e-12);  // the part below stays
  EXPECT_NEAR(bottom.second, 0.0, 1e-12);
  EXPECT_NEAR(mid.first, 1.5, 1e-12);
  EXPECT_NEAR(mid.second, -0.1, 1e-12);
  // At y0 -+ w the profile is (1 +- tanh 1) / 2.
  double s_up = 0.5 * (1.0 + std::tanh(1.0));
  EXPECT_NEAR(displacement(f, 0.0, 200.0 - 28.0).first, 3.0 * s_up, 1e-12);
  EXPECT_NEAR(displacement(f, 0.0, 200.0 + 28.0).first, 3.0 * (1.0 - s_up), 1e-12);
  // Shear rate at the centre: du/dy = -U / (2 w).
  double h = 1e-4;
  double dudy = (displacement(f, 0, 200 + h).first - displacement(f, 0, 200 - h).first) / (2 * h);
  EXPECT_NEAR(dudy, -3.0 / (2 * 28.0), 1e-7);
}

TEST(SynthField, RotationTurnsPointsAboutTheCentreFromXTowardsY) {
  FieldSpec f;
  f.kind = FieldKind::Rotation;
  f.angle_deg = 30.0;
  f.x0_px = 100.0;
  f.y0_px = 50.0;
  auto [u, v] = displacement(f, 110.0, 50.0);
  EXPECT_NEAR(110.0 + u, 100.0 + 10.0 * std::cos(kPi / 6), 1e-12);
  EXPECT_NEAR(50.0 + v, 50.0 + 10.0 * std::sin(kPi / 6), 1e-12);  // +y: clockwise on screen
  auto c = displacement(f, 100.0, 50.0);
  EXPECT_EQ(c.first, 0.0);
  EXPECT_EQ(c.second, 0.0);
  // Distances to the centre are preserved anywhere.
  for (double x : {0.0, 37.0, 300.0}) {
    auto [a, b] = displacement(f, x, 200.0);
    EXPECT_NEAR(std::hypot(x + a - 100.0, 200.0 + b - 50.0), std::hypot(x - 100.0, 150.0), 1e-10);
  }
}

TEST(SynthField, SinusoidHasAmplitudeWavelengthAndPolarisation) {
  FieldSpec f;
  f.kind = FieldKind::Sinusoid;
  f.amplitude_px = 0.4;
  f.wavelength_px = 80.0;
  f.x0_px = 10.0;
  f.y0_px = 0.0;
  EXPECT_NEAR(displacement(f, 10.0 + 20.0, 99.0).first, 0.4, 1e-12);  // quarter wavelength
  EXPECT_NEAR(displacement(f, 10.0 + 60.0, 3.0).first, -0.4, 1e-12);  // three quarters
  EXPECT_NEAR(displacement(f, 10.0 + 40.0, 3.0).first, 0.0, 1e-12);   // half
  EXPECT_NEAR(displacement(f, 10.0 + 20.0, 3.0).second, 0.0, 1e-12);
  f.polarisation_deg = 90.0;  // transverse wave: v varies along x
  EXPECT_NEAR(displacement(f, 30.0, 0.0).first, 0.0, 1e-12);
  EXPECT_NEAR(displacement(f, 30.0, 0.0).second, 0.4, 1e-12);
  f.wave_angle_deg = 90.0;  // varies along y now
  EXPECT_NEAR(displacement(f, 1234.0, 20.0).second, 0.4, 1e-12);
}

TEST(SynthField, TruthOnGridEqualsTheFieldAtEveryNode) {
  FieldSpec f;
  f.kind = FieldKind::TanhBand;
  f.y0_px = 30.0;
  f.dilation_px = 0.3;
  std::vector<double> xs = {0, 8, 16, 24}, ys = {0, 10, 20, 30, 40, 50};
  auto vf = truth_on_grid(f, xs, ys);
  ASSERT_EQ(vf.u.size(), 24u);
  for (std::size_t i = 0; i < ys.size(); ++i)
    for (std::size_t j = 0; j < xs.size(); ++j) {
      auto [u, v] = displacement(f, xs[j], ys[i]);
      EXPECT_EQ(vf.u[vf.index(i, j)], u);
      EXPECT_EQ(vf.v[vf.index(i, j)], v);
    }
  EXPECT_EQ(vf.count_valid(), 24u);
  EXPECT_EQ(vf.length_unit, "px");
}

TEST(SynthField, CumulativeOfLinearShearIsKTimesTheIncrement) {
  FieldSpec f;
  f.kind = FieldKind::LinearShear;
  f.shear_rate = 0.01;
  f.y0_px = 0.0;
  auto cum = cumulative_on_grid(f, {0.0, 50.0}, {0.0, 100.0, 200.0}, 5);
  ASSERT_EQ(cum.size(), 5u);
  for (int k = 0; k < 5; ++k)
    for (std::size_t i = 0; i < 3; ++i) {
      EXPECT_NEAR(cum[k].u[cum[k].index(i, 1)], k * 0.01 * cum[k].y[i], 1e-12);
      EXPECT_EQ(cum[k].v[cum[k].index(i, 1)], 0.0);
    }
}

TEST(SynthField, CumulativeRotationComposesToKTimesTheAngle) {
  FieldSpec f;
  f.kind = FieldKind::Rotation;
  f.angle_deg = 2.0;
  f.x0_px = 0.0;
  f.y0_px = 0.0;
  auto cum = cumulative_on_grid(f, {100.0}, {0.0}, 11);
  double t = 10 * 2.0 * kPi / 180.0;
  EXPECT_NEAR(100.0 + cum[10].u[0], 100.0 * std::cos(t), 1e-9);
  EXPECT_NEAR(cum[10].v[0], 100.0 * std::sin(t), 1e-9);
}

TEST(SynthField, InvalidParametersNameTheKey) {
  FieldSpec f;
  f.w_px = 0.0;
  try {
    f.validate();
    FAIL() << "w_px = 0 accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("field.w_px = 0"), std::string::npos) << e.what();
  }
  f = FieldSpec{};
  f.wavelength_px = -3;
  EXPECT_THROW(f.validate(), ConfigError);
  f = FieldSpec{};
  f.angle_deg = 90;
  EXPECT_THROW(f.validate(), ConfigError);
  f = FieldSpec{};
  f.u0_px = std::nan("");
  EXPECT_THROW(f.validate(), ConfigError);
}

TEST(SynthField, JsonRoundTripsAndRejectsUnknownKeys) {
  FieldSpec f;
  f.kind = FieldKind::Sinusoid;
  f.amplitude_px = 0.7;
  f.x0_px = 12.5;
  FieldSpec g;
  from_json(to_json(f), g);
  EXPECT_EQ(to_json(g), to_json(f));
  core::Json bad = {{"kind", "tanh_band"}, {"U_pix", 3}};
  try {
    from_json(bad, g);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("U_pix"), std::string::npos) << e.what();
  }
  EXPECT_THROW(from_json(core::Json{{"kind", "shearband"}}, g), ConfigError);
}

TEST(SynthField, CentreMeansTheImageCentre) {
  core::Json j = default_synth_config_json();
  j["image"]["width_px"] = 640;
  j["image"]["height_px"] = 400;
  SynthConfig c = synth_config_from_json(j);
  EXPECT_EQ(c.field.x0_px, 319.5);
  EXPECT_EQ(c.field.y0_px, 199.5);
  j["field"]["y0_px"] = 12.0;
  EXPECT_EQ(synth_config_from_json(j).field.y0_px, 12.0);
  j["field"]["y0_px"] = "middle";
  EXPECT_THROW(synth_config_from_json(j), ConfigError);
}

}  // namespace
}  // namespace shearlab::synth
