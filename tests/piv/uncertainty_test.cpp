// The per-vector uncertainty (correlation statistics, Wieneke 2015) tracks
// the actual error, on pairs from a generator independent of synth (erf
// particles): its rms matches the rms error, about 68 % of the components
// lie within +-1 sigma, and it grows with the noise that makes the error.
// Turning it off changes nothing else (docs/piv.md, "Uncertainty").
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "erf_particles.hpp"
#include "shearlab/piv/piv.hpp"

using namespace shearlab;
using namespace shearlab::piv;

namespace {

struct Score {
  double rms_error = 0, rms_sigma = 0, coverage = 0;
  long components = 0;
};

Score score(double noise_grey, double loss, double shear, unsigned seed) {
  piv::testing::ErfPairOptions o;
  o.noise_grey = noise_grey;
  o.loss = loss;
  o.seed = seed;
  auto field = [shear](double, double y, double& u, double& v) {
    u = 0.41 + shear * (y - 160.0);
    v = -0.23;
  };
  core::ImageF A, B;
  piv::testing::render_erf_pair(field, o, A, B);
  PivOptions opt;
  opt.windows_px = {32, 16};
  const auto r = analyze(A, B, opt);
  const auto& f = r.field;
  const auto& su = f.extra.at("uncertainty_u_px");
  const auto& sv = f.extra.at("uncertainty_v_px");
  Score s;
  double e2 = 0, s2 = 0;
  long inside = 0;
  for (std::size_t i = 2; i + 2 < f.ny(); ++i)
    for (std::size_t j = 2; j + 2 < f.nx(); ++j) {
      const std::size_t k = f.index(i, j);
      if (!f.valid[k]) continue;
      EXPECT_TRUE(std::isfinite(su[k]) && std::isfinite(sv[k]) && su[k] > 0 && sv[k] > 0) << k;
      double u, v;
      field(f.x[j], f.y[i], u, v);
      const double eu = f.u[k] - u, ev = f.v[k] - v;
      e2 += eu * eu + ev * ev;
      s2 += su[k] * su[k] + sv[k] * sv[k];
      inside += (std::abs(eu) <= su[k]) + (std::abs(ev) <= sv[k]);
      s.components += 2;
    }
  s.rms_error = std::sqrt(e2 / s.components);
  s.rms_sigma = std::sqrt(s2 / s.components);
  s.coverage = double(inside) / s.components;
  return s;
}

}  // namespace

TEST(PivUncertainty, TracksTheActualErrorOverNoiseLossAndShear) {
  struct Case {
    double noise, loss, shear;
  };
  for (const Case c : {Case{2, 0, 0}, Case{6, 0, 0}, Case{16, 0, 0}, Case{2, 0.2, 0}, Case{6, 0, 0.05}}) {
    const Score s = score(c.noise, c.loss, c.shear, 21);
    SCOPED_TRACE("noise " + std::to_string(c.noise) + ", loss " + std::to_string(c.loss) + ", shear " +
                 std::to_string(c.shear));
    ASSERT_GT(s.components, 1000);
    EXPECT_GT(s.rms_sigma / s.rms_error, 0.7) << s.rms_sigma << " vs " << s.rms_error;
    EXPECT_LT(s.rms_sigma / s.rms_error, 1.5) << s.rms_sigma << " vs " << s.rms_error;
    EXPECT_GT(s.coverage, 0.55);
    EXPECT_LT(s.coverage, 0.85);
  }
}

TEST(PivUncertainty, GrowsWithTheImageNoise) {
  const Score a = score(1, 0, 0, 5), b = score(6, 0, 0, 5), c = score(20, 0, 0, 5);
  EXPECT_LT(a.rms_sigma * 1.5, b.rms_sigma);
  EXPECT_LT(b.rms_sigma * 1.5, c.rms_sigma);
}

TEST(PivUncertainty, IsNaNWhereNoVectorWasMeasuredAndOffChangesNothingElse) {
  piv::testing::ErfPairOptions o;
  core::ImageF A, B;
  piv::testing::render_erf_pair([](double, double, double& u, double& v) { u = 0.3, v = 0.1; }, o, A, B);
  // A blank stripe: no vector there, so no uncertainty either.
  for (int r = 100; r < 140; ++r)
    for (int c = 0; c < A.width; ++c) A.at(r, c) = B.at(r, c) = 0.0f;
  PivOptions on;
  on.windows_px = {32, 16};
  PivOptions off = on;
  off.uncertainty = false;
  const auto ron = analyze(A, B, on), roff = analyze(A, B, off);
  EXPECT_EQ(roff.field.extra.count("uncertainty_px"), 0u);
  const auto& f = ron.field;
  const auto& s = f.extra.at("uncertainty_px");
  std::size_t blank = 0;
  for (std::size_t k = 0; k < f.size(); ++k) {
    EXPECT_EQ(std::isfinite(s[k]), f.valid[k] == 1) << k;
    blank += !f.valid[k];
    EXPECT_TRUE(f.u[k] == roff.field.u[k] || (std::isnan(f.u[k]) && std::isnan(roff.field.u[k]))) << k;
    EXPECT_EQ(f.valid[k], roff.field.valid[k]);
  }
  EXPECT_GT(blank, 40u);
}
