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

#include "shearlab/piv/accuracy.hpp"
#include "shearlab/piv/piv.hpp"

using namespace shearlab;
using namespace shearlab::piv;

namespace {

constexpr int kSize = 320;
using Field = std::function<void(double x, double y, double& u, double& v)>;

// Particles at x -/+ u/2 (u at the particle) in A and B.
void render_pair(const Field& f, double noise_grey, unsigned seed, core::ImageF& A, core::ImageF& B) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> pos(-10.0, kSize + 10.0), inten(120.0, 250.0);
  std::normal_distribution<double> diam(3.0, 0.6), noise(0.0, noise_grey);
  for (auto* im : {&A, &B}) {
    im->width = im->height = kSize;
    im->data.assign(std::size_t(kSize) * kSize, 0.0f);
  }
  std::vector<double> a(std::size_t(kSize) * kSize, 0.0), b(a.size(), 0.0);
  const int n = static_cast<int>(0.02 * kSize * kSize);
  for (int p = 0; p < n; ++p) {
    const double x = pos(rng), y = pos(rng);
    const double s = std::clamp(diam(rng), 1.5, 6.0) / 4.0, I = inten(rng);
    double u, v;
    f(x, y, u, v);
    for (int side = 0; side < 2; ++side) {
      const double cx = x + (side ? 0.5 : -0.5) * u, cy = y + (side ? 0.5 : -0.5) * v;
      auto& img = side ? b : a;
      const int x0 = std::max(0, int(std::floor(cx - 4 * s))),
                x1 = std::min(kSize - 1, int(std::ceil(cx + 4 * s)));
      const int y0 = std::max(0, int(std::floor(cy - 4 * s))),
                y1 = std::min(kSize - 1, int(std::ceil(cy + 4 * s)));
      const double k = 1.0 / (std::sqrt(2.0) * s);
      for (int r = y0; r <= y1; ++r) {
        const double fy = std::erf((r + 0.5 - cy) * k) - std::erf((r - 0.5 - cy) * k);
        for (int c = x0; c <= x1; ++c) {
          const double fx = std::erf((c + 0.5 - cx) * k) - std::erf((c - 0.5 - cx) * k);
          img[std::size_t(r) * kSize + c] += I * (M_PI / 2) * s * s * fx * fy;
        }
      }
    }
  }
  for (std::size_t k = 0; k < a.size(); ++k) {
    const double na = noise_grey > 0 ? noise(rng) : 0.0, nb = noise_grey > 0 ? noise(rng) : 0.0;
    A.data[k] = static_cast<float>(std::clamp(std::round(a[k] + na), 0.0, 255.0));
    B.data[k] = static_cast<float>(std::clamp(std::round(b[k] + nb), 0.0, 255.0));
  }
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

}  // namespace

TEST(PivIterations, RmsErrorNeverGrowsWithExtraPassesOnFourIndependentPairs) {
  for (const auto& c : cases()) {
    const auto e = errors_by_iterations(c, true);
    for (std::size_t k = 1; k < e.size(); ++k)
      EXPECT_LE(e[k], e[k - 1] * 1.005) << c.name << ": " << e[k - 1] << " -> " << e[k];
    RecordProperty(std::string(c.name) + "_rms_px_0_1_2_4",
                   std::to_string(e[0]) + " " + std::to_string(e[1]) + " " + std::to_string(e[2]) + " " +
                       std::to_string(e[3]));
  }
}

// Why the automatic smoothing: with a fixed sigma of one grid spacing the
// iterations feed the noise of a noisy shift back into the predictor.
TEST(PivIterations, WithAFixedPredictorSigmaTheNoisyShiftGetsWorseWithIterations) {
  const auto e = errors_by_iterations(cases()[3], false);
  EXPECT_GT(e[3], e[0] * 1.05) << e[0] << " -> " << e[3];
}
