// Placing and moving objects: bead packings are non-overlapping and dense,
// objects follow the field exactly, the image stays covered.
#include <gtest/gtest.h>

#include <cmath>

#include "shearlab/core/error.hpp"
#include "shearlab/synth/synth.hpp"

namespace shearlab::synth {
namespace {

constexpr double kPi = 3.141592653589793238462643;

SynthOptions bead_options(double phi) {
  SynthOptions o;
  o.kind = ImageKind::Beads;
  o.width_px = 320;
  o.height_px = 200;
  o.packing_fraction = phi;
  return o;
}

double max_overlap(const Scene& s) {
  double worst = -1e9;
  for (std::size_t i = 0; i < s.size(); ++i)
    for (std::size_t j = i + 1; j < s.size(); ++j) {
      double d = std::hypot(s.x[i] - s.x[j], s.y[i] - s.y[j]);
      worst = std::max(worst, 0.5 * (s.diameter[i] + s.diameter[j]) - d);
    }
  return worst;
}

// Fraction of the image [0, w) x [0, h) covered by discs, on a 0.25 px lattice.
double image_coverage(const Scene& s, int w, int h) {
  std::size_t in = 0, total = 0;
  for (double y = 0.125; y < h; y += 0.25)
    for (double x = 0.125; x < w; x += 0.25) {
      ++total;
      for (std::size_t k = 0; k < s.size(); ++k) {
        double dx = x - s.x[k], dy = y - s.y[k], r = 0.5 * s.diameter[k];
        if (dx * dx + dy * dy < r * r) {
          ++in;
          break;
        }
      }
    }
  return double(in) / total;
}

TEST(SynthScene, BeadsDoNotOverlapAndReachThePackingFraction) {
  for (double phi : {0.5, 0.7, 0.8}) {
    auto o = bead_options(phi);
    SynthSummary sum;
    Scene s = make_initial_scene(o, FieldSpec{}, 1, &sum);
    EXPECT_LE(max_overlap(s), 1e-5 * o.bead_diameter_px) << "phi " << phi;
    EXPECT_LE(sum.max_overlap_px, 1e-5 * o.bead_diameter_px);
    EXPECT_NEAR(sum.packing_fraction, phi, 0.005);
    // Inside the image itself (away from the placement walls).
    EXPECT_NEAR(image_coverage(s, o.width_px, o.height_px), phi, 0.03) << "phi " << phi;
  }
}

TEST(SynthScene, BeadDiametersHaveTheRequestedMeanAndSpread) {
  auto o = bead_options(0.8);
  o.bead_diameter_px = 12.0;
  o.bead_diameter_spread = 0.1;
  Scene s = make_initial_scene(o, FieldSpec{}, 1);
  double m = 0, q = 0;
  for (double d : s.diameter) m += d;
  m /= s.size();
  for (double d : s.diameter) q += (d - m) * (d - m);
  double rel_sd = std::sqrt(q / s.size()) / m;
  EXPECT_NEAR(m, 12.0, 0.1);
  EXPECT_NEAR(rel_sd, 0.1, 0.01);
}

TEST(SynthScene, ParticleDensityIsTheRequestedParticlesPerPixel) {
  SynthOptions o;
  o.width_px = 300;
  o.height_px = 200;
  o.density_ppp = 0.03;
  Scene s = make_initial_scene(o, FieldSpec{}, 1);
  std::size_t in = 0;
  for (std::size_t k = 0; k < s.size(); ++k)
    if (s.x[k] >= -0.5 && s.x[k] < 299.5 && s.y[k] >= -0.5 && s.y[k] < 199.5) ++in;
  double expected = 0.03 * 300 * 200;  // 1800, Poisson sd ~ 42
  EXPECT_NEAR(double(in), expected, 4 * std::sqrt(expected));
}

TEST(SynthScene, ObjectsMoveRigidlyByTheFieldAtTheirCentre) {
  auto o = bead_options(0.8);
  FieldSpec f;
  f.kind = FieldKind::TanhBand;
  f.U_px = 3.0;
  f.w_px = 28.0;
  f.y0_px = 100.0;
  f.dilation_px = 0.3;
  Scene a = make_initial_scene(o, f, 2);
  Scene b = a;
  advance_scene(o, f, b, 1);
  for (std::size_t k = 0; k < a.size(); ++k) {
    auto [u, v] = displacement(f, a.x[k], a.y[k]);
    ASSERT_EQ(b.x[k], a.x[k] + u);
    ASSERT_EQ(b.y[k], a.y[k] + v);
    ASSERT_EQ(b.diameter[k], a.diameter[k]);
  }
}

TEST(SynthScene, CumulativeTruthIsExactlyTheTrajectory) {
  SynthOptions o;
  FieldSpec f;
  f.kind = FieldKind::Rotation;
  f.angle_deg = 3.0;
  f.x0_px = 10.0;
  f.y0_px = 20.0;
  Scene s;
  s.x = {64.0};
  s.y = {32.0};
  s.diameter = {3.0};
  s.intensity = {200.0};
  s.born = {1};
  auto cum = cumulative_on_grid(f, {64.0}, {32.0}, 6);
  for (int k = 1; k < 6; ++k) {
    advance_scene(o, f, s, k);
    EXPECT_EQ(s.x[0], 64.0 + cum[k].u[0]);
    EXPECT_EQ(s.y[0], 32.0 + cum[k].v[0]);
  }
  EXPECT_NEAR(std::atan2(s.y[0] - 20.0, s.x[0] - 10.0) - std::atan2(12.0, 54.0), 5 * 3.0 * kPi / 180, 1e-12);
}

TEST(SynthScene, TheImageStaysCoveredAfterManyIncrements) {
  auto o = bead_options(0.8);
  FieldSpec f;
  f.u0_px = 4.0;
  f.v0_px = -2.5;
  auto seq = make_sequence(o, f, 10);
  // Coverage near the edges the material moves away from.
  Scene last = seq.scenes.back();
  EXPECT_NEAR(image_coverage(last, o.width_px, o.height_px), 0.8, 0.04);
  // And no large dark region: every 40 x 40 block is mostly bead (a single
  // missing bead, a vacancy of a random packing, is 10 % of a block).
  const core::ImageF& im = seq.frames.back();
  for (int bi = 0; bi + 40 <= im.height; bi += 40)
    for (int bj = 0; bj + 40 <= im.width; bj += 40) {
      int bright = 0;
      for (int i = bi; i < bi + 40; ++i)
        for (int j = bj; j < bj + 40; ++j) bright += im.at(i, j) > 20.0f;
      EXPECT_GT(bright, 1000) << "block at row " << bi << " col " << bj;
    }
}

TEST(SynthScene, OutOfPlaneLossReplacesTheRequestedFraction) {
  SynthOptions o;
  o.width_px = 256;
  o.height_px = 256;
  o.out_of_plane_loss = 0.2;
  FieldSpec f;
  f.u0_px = 1.0;
  auto seq = make_sequence(o, f, 3);
  const Scene& s1 = seq.scenes[1];
  std::size_t born = 0;
  for (auto b : s1.born) born += b;
  double frac = double(born) / s1.size();
  EXPECT_NEAR(frac, 0.2, 0.02);
  EXPECT_EQ(seq.summary.replaced, [&] {
    std::size_t t = 0;
    for (int k = 1; k < 3; ++k)
      for (auto b : seq.scenes[k].born) t += b;
    return t;
  }());
  // Surviving particles moved by exactly the field.
  const Scene& s0 = seq.scenes[0];
  for (std::size_t k = 0; k < s1.size(); ++k)
    if (!s1.born[k]) {
      ASSERT_EQ(s1.x[k], s0.x[k] + 1.0);
    }
}

TEST(SynthScene, InvalidOptionsAreRejectedBeforeWork) {
  SynthOptions o;
  o.width_px = 0;
  EXPECT_THROW(make_initial_scene(o, FieldSpec{}, 2), ConfigError);
  o = SynthOptions{};
  o.density_ppp = -0.1;
  try {
    make_sequence(o, FieldSpec{}, 2);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("image.density_ppp = -0.1"), std::string::npos) << e.what();
  }
  o = SynthOptions{};
  o.packing_fraction = 0.9;
  EXPECT_THROW(o.validate(), ConfigError);
  o = SynthOptions{};
  o.bit_depth = 12;
  EXPECT_THROW(o.validate(), ConfigError);
  EXPECT_THROW(make_sequence(SynthOptions{}, FieldSpec{}, 0), ConfigError);
}

}  // namespace
}  // namespace shearlab::synth

namespace shearlab::synth {
// The void's surface moves with the material (void_depth_px): on a line
// sloped at 30 deg under a uniform (3, -0.5) px per frame, every column's
// surface row after k frames is the initial line shifted by k (3, -0.5):
// y_k(c) = y_0(c - 3k) - 0.5k, and the rendered void follows it.
TEST(SynthVoid, ASlopedSurfaceMovesWithTheMaterialSidewaysAndUp) {
  SynthOptions o;
  o.width_px = 200;
  o.height_px = 160;
  o.void_depth_px = 60;
  o.void_slope_deg = 30;
  FieldSpec f;
  f.u0_px = 3.0;
  f.v0_px = -0.5;
  const auto seq = make_sequence(o, f, 5);
  const double slope = std::tan(30.0 * M_PI / 180.0), xc = 99.5;
  for (int k = 0; k < 5; ++k)
    for (int c = 20; c < 180; ++c) {
      const double want = 60 + slope * (c - 3.0 * k - xc) - 0.5 * k;
      EXPECT_NEAR(seq.scenes[std::size_t(k)].surface_y[std::size_t(c)], want, 1e-9)
          << "frame " << k << " column " << c;
    }
  // Well above the line there is only the void (level 0, no noise here).
  const auto& img = seq.frames[4];
  for (int c = 20; c < 180; ++c) {
    const double top = seq.scenes[4].surface_y[std::size_t(c)];
    for (int r = 0; r + 1 < top; ++r) EXPECT_EQ(img.at(r, c), 0.0f) << r << "," << c;
  }
}
}  // namespace shearlab::synth
