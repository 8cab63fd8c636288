// DIC Challenge Sample 14 (Reu et al., Exp. Mech. 2018; tests/data/
// dice_challenge14): u(x) = 0.1 sin(n k1 (x - 100)^2) px for x > 100, v = 0,
// k1 = 3.3115e-6 px^-2, n = 1, 3, 5; command.csv holds x, then u and exx
// (microstrain, Eulerian) for L1, L3, L5. Sampled on a grid, the strain must
// reproduce exx wherever the local period 2 pi / (2 n k1 (x - 100)) exceeds
// four fit windows; beyond that the plane fit attenuates it (resolution).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "field_util.hpp"
#include "shearlab/strain/strain.hpp"
#include "test_util.hpp"

using namespace shearlab;

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double k1 = 3.3115e-6;

struct Command {
  std::vector<double> x, exx[3];  // exx in microstrain for n = 1, 3, 5
};
Command read_command() {
  Command c;
  std::ifstream in(test::data_dir() + "/dice_challenge14/command.csv");
  std::string line;
  while (std::getline(in, line)) {
    double v[7];
    if (std::sscanf(line.c_str(), "%lf,%lf,%lf,%lf,%lf,%lf,%lf", &v[0], &v[1], &v[2], &v[3], &v[4], &v[5],
                    &v[6]) != 7)
      continue;
    c.x.push_back(v[0]);
    c.exx[0].push_back(v[2]);
    c.exx[1].push_back(v[4]);
    c.exx[2].push_back(v[6]);
  }
  return c;
}
}  // namespace

TEST(DicChallenge14, AnalyticDisplacementReproducesCommandedStrainWherePeriodExceedsFourWindows) {
  const Command cmd = read_command();
  ASSERT_EQ(cmd.x.size(), 2048u) << "missing tests/data/dice_challenge14/command.csv";
  const double h = 4.0;  // grid spacing, px (nodes at x = 0, 4, ..., 2044)
  const int r = 4;       // 9 x 9 plane fit: window W = 9 h = 36 px
  const double W = (2 * r + 1) * h;
  const int ns[3] = {1, 3, 5};
  for (int c = 0; c < 3; ++c) {
    const int n = ns[c];
    auto f = test::make_field(
        512, 5, h,
        [=](double x, double) {
          return std::make_pair(x > 100 ? 0.1 * std::sin(n * k1 * (x - 100) * (x - 100)) : 0.0, 0.0);
        },
        0.0, 0.0);
    strain::StrainOptions o;
    o.gradient.fit_radius_nodes = r;
    const auto s = strain::compute(f, o, 0.0);
    std::size_t checked = 0, attenuated = 0;
    double worst = 0;
    for (std::size_t j = 0; j < f.nx(); ++j) {
      const double x = f.x[j];
      const std::size_t row = std::size_t(x);
      ASSERT_DOUBLE_EQ(cmd.x[row], x);
      const double truth = cmd.exx[c][row] * 1e-6;
      const double amp = 0.2 * n * k1 * std::max(0.0, x - 100);  // local amplitude of du/dx
      const double period = x > 100 ? kPi / (n * k1 * (x - 100)) : 1e30;
      const std::size_t k = f.index(2, j);
      // Green-Lagrange along x: Exx = du/dx + (du/dx)^2 / 2 exactly (v = 0).
      EXPECT_NEAR(s.exx[k], s.dudx[k] + 0.5 * s.dudx[k] * s.dudx[k], 1e-15);
      // Excluded: the onset at x = 100, where u'' jumps (not a sinusoid),
      // and the last r nodes, where the window is one-sided.
      const bool onset = std::abs(x - 100) < W, edge = j + std::size_t(r) >= f.nx();
      if (onset || edge) continue;
      if (period > 4 * W) {
        // A linear fit over W attenuates a sinusoid of period P by
        // 3 (sin a - a cos a) / a^3, a = pi W / P: under 6 % at P = 4 W.
        const double err = std::abs(s.dudx[k] - truth);
        EXPECT_LE(err, 0.065 * amp + 2e-6) << "n = " << n << ", x = " << x << ", P = " << period;
        worst = std::max(worst, err / std::max(amp, 1e-9));
        ++checked;
      } else if (period < 3 * W) {
        // The resolution limit is real: the amplitude is measurably lower.
        attenuated += std::abs(s.dudx[k]) < std::abs(truth) ? 1 : 0;
      }
    }
    EXPECT_GT(checked, 140u) << "n = " << n;
    std::printf("Sample 14 L%d: %zu nodes with P > 4 W = %.0f px, worst |error| / amplitude = %.3f\n", n,
                checked, 4 * W, worst);
    if (n == 5) {
      EXPECT_GT(attenuated, 20u);
    }
  }
}
