// Iterative window deformation converges: the rms error never grows with
// the number of extra passes, on pairs from a generator independent of
// synth (Gaussian particles integrated over each pixel with erf, random
// diameters and intensities, 8-bit rounding, optional sensor noise):
// uniform shift, linear shear, tanh band, noisy shift (docs/piv.md,
// "Iterations").
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>
#include <string>

#include "erf_particles.hpp"
#include "shearlab/piv/accuracy.hpp"
#include "shearlab/piv/piv.hpp"

using namespace shearlab;
using namespace shearlab::piv;

namespace {

constexpr int kSize = 320;
using Field = piv::testing::DisplacementField;

void render_pair(const Field& f, double noise_grey, unsigned seed, core::ImageF& A, core::ImageF& B) {
  piv::testing::ErfPairOptions o;
  o.size_px = kSize;
  o.noise_grey = noise_grey;
  o.seed = seed;
  piv::testing::render_erf_pair(f, o, A, B);
}

struct Case {
  const char* name;
  Field f;
  double noise;
};

std::vector<Case> cases() {
  return {{"uniform", [](double, double, double& u, double& v) { u = 0.35, v = -0.22; }, 0.0},
          {"shear", [](double, double y, double& u, double& v) { u = 0.02 * (y - kSize / 2.0), v = 0; }, 0.0},
          {"band",
           [](double, double y, double& u, double& v) {
             u = 1.5 * (1 + std::tanh((y - kSize / 2.0) / 12.0));
             v = 0;
           },
           0.0},
          {"noisy", [](double, double, double& u, double& v) { u = 2.3, v = 0.7; }, 8.0}};
}

// rms error (max of the components) after 0, 1, 2 and 4 extra passes.
std::vector<double> errors_by_iterations(const Case& c, bool automatic) {
  core::ImageF A, B;
  render_pair(c.f, c.noise, 11, A, B);
  std::vector<double> out;
  for (int k : {0, 1, 2, 4}) {
    PivOptions o;
    o.windows_px = {32, 16};
    o.final_iterations = k;
    o.convergence_px = 0;  // run them all
    o.predictor_smoothing_auto = automatic;
    o.threads = 1;
    const auto r = Analyzer(o, kSize, kSize).analyze(A, B);
    out.push_back(field_errors(r.field, c.f).rms());
  }
  return out;
}

std::string sequence(const std::vector<double>& e) {
  std::string out;
  for (double x : e) out += (out.empty() ? "" : " ") + std::to_string(x);
  return out;
}

}  // namespace

TEST(PivIterations, RmsErrorNeverGrowsWithExtraPassesOnFourIndependentPairs) {
  for (const auto& c : cases()) {
    const auto e = errors_by_iterations(c, true);
    for (std::size_t k = 1; k < e.size(); ++k)
      EXPECT_LE(e[k], e[k - 1] * 1.005) << c.name << ": " << e[k - 1] << " -> " << e[k];
    RecordProperty(std::string(c.name) + "_rms_px_0_1_2_4", sequence(e));
  }
}

// Why the automatic smoothing: with a fixed sigma of one grid spacing the
// iterations feed the noise of a noisy shift back into the predictor. The
// fixed-sigma errors of every case are recorded beside (docs/piv.md's table:
// piv_tests --gtest_filter='PivIterations.*' --gtest_output=json:it.json).
TEST(PivIterations, WithAFixedPredictorSigmaTheNoisyShiftGetsWorseWithIterations) {
  for (const auto& c : cases())
    RecordProperty(std::string(c.name) + "_fixed_sigma_rms_px_0_1_2_4",
                   sequence(errors_by_iterations(c, false)));
  const auto e = errors_by_iterations(cases()[3], false);
  EXPECT_GT(e[3], e[0] * 1.05) << e[0] << " -> " << e[3];
}
