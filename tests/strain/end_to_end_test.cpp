// End to end through the CLI: images -> `shearlab piv` -> `shearlab strain`.
//  1. A synthetic bead sequence (`shearlab synth`, beads of 14 px = 1 b_d)
//     with a known tanh shear band: the 30/50/70/90 % zone widths within one
//     bead diameter of 2 w acosh(1/sqrt(p)).
//  2. DIC Challenge Sample 14 (real images, tests/data/dice_challenge14):
//     exx from real PIV against the commanded strain where the local period
//     exceeds 4 fit windows. These bounds include the PIV engine's own noise.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>

#include "shearlab/core/csv.hpp"
#include "shearlab/core/hdf5.hpp"
#include "test_util.hpp"

using namespace shearlab;
using test::run_cli;

TEST(StrainEndToEnd, SyntheticBeadTanhBandZoneWidthsWithinOneBeadDiameter) {
  test::TempDir tmp;
  const double w = 30.0, bead_px = 14.0;
  auto r = run_cli("synth --field tanh_band --kind beads -n 4 -o " + (tmp / "frames") +
                   " --set field.U_px=4 --set field.w_px=30 --set image.bead_diameter_px=14 --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // 2 mm beads at 14 px: 1 b_d = 14 px.
  r = run_cli("piv " + (tmp / "frames") + " -o " + (tmp / "piv.h5") +
              " --preset beads --overlap 0.75 --mm-per-px " + std::to_string(2.0 / bead_px) + " -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = run_cli("strain " + (tmp / "piv.h5") + " -o " + (tmp / "strain.h5") +
              " --set gradient.method=central_difference --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::printf("%s", r.out.c_str());
  core::H5File f = core::H5File::open(tmp / "strain.h5");
  for (int pct : {30, 50, 70, 90}) {
    char g[32];
    std::snprintf(g, sizeof g, "/shear_zone/p%d", pct);
    const double truth_bd = 2 * w * std::acosh(1 / std::sqrt(pct / 100.0)) / bead_px;
    const double got_bd = f.attr_double(g, "mean_width_bd");
    EXPECT_NEAR(got_bd, truth_bd, 1.0) << pct << " %";
    std::printf("tanh band through PIV: %d %% width %.2f b_d, truth %.2f b_d\n", pct, got_bd, truth_bd);
  }
}

TEST(StrainEndToEnd, DicChallenge14StrainFromRealPivFollowsTheCommandWherePeriodExceedsFourWindows) {
  const std::string dir = test::data_dir() + "/dice_challenge14/";
  std::vector<std::vector<double>> cmd;
  {
    std::ifstream in(dir + "command.csv");
    std::string line;
    while (std::getline(in, line)) {
      std::vector<double> v(7);
      if (std::sscanf(line.c_str(), "%lf,%lf,%lf,%lf,%lf,%lf,%lf", &v[0], &v[1], &v[2], &v[3], &v[4], &v[5],
                      &v[6]) == 7)
        cmd.push_back(v);
    }
  }
  ASSERT_EQ(cmd.size(), 2048u);
  test::TempDir tmp;
  const double k1 = 3.3115e-6, kPi = 3.14159265358979323846;
  const int r = 4;
  const double h = 8.0, W = (2 * r + 1) * h;  // PIV grid spacing 8 px (32 px windows, 75 %)
  const int ns[3] = {1, 3, 5};
  for (int c = 0; c < 3; ++c) {
    const int n = ns[c];
    const std::string img = "\"" + dir + "Sample14 L" + std::to_string(n) + " Amp0.1b.tif\"";
    auto p = run_cli("piv \"" + dir + "Sample14 Reference.tif\" " + img + " -o " + (tmp / "f.csv") +
                     " --windows 64,32 --overlap 0.75 -q --force");
    ASSERT_EQ(p.exit_code, 0) << p.err;
    auto s = run_cli("strain " + (tmp / "f.csv") + " -o " + (tmp / "s.csv") +
                     " --set gradient.fit_radius_nodes=4 --force");
    ASSERT_EQ(s.exit_code, 0) << s.err;
    const auto t = core::read_csv(tmp / "s.csv");
    // Column means over the rows away from the image edges.
    std::map<double, std::pair<double, int>> cols;
    const auto& xs = t.column("x", "");
    const auto& ys = t.column("y", "");
    const auto& e = t.column("dudx", "");
    for (std::size_t k = 0; k < t.rows(); ++k)
      if (ys[k] > 100 && ys[k] < 489 && std::isfinite(e[k])) {
        cols[xs[k]].first += e[k];
        cols[xs[k]].second += 1;
      }
    double mt = 0, tt = 0, mm = 0;
    std::vector<std::pair<double, double>> pairs;
    for (const auto& [x, acc] : cols) {
      const double d = x - 100;
      if (d < W || x > 2047 - W) continue;  // onset and one-sided edge windows
      if (kPi / (n * k1 * d) <= 4 * W) continue;
      const std::size_t i = std::size_t(x);
      const double fr = x - double(i);
      const double truth =
          (cmd[i][2 * c + 2] * (1 - fr) + cmd[std::min<std::size_t>(i + 1, 2047)][2 * c + 2] * fr) * 1e-6;
      const double m = acc.first / acc.second;
      pairs.push_back({m, truth});
      mt += m * truth;
      tt += truth * truth;
      mm += m * m;
    }
    ASSERT_GT(pairs.size(), 50u);
    const double gain = mt / tt;
    double res = 0;
    for (const auto& [m, tr] : pairs) res += (m - gain * tr) * (m - gain * tr);
    res = std::sqrt(res / double(pairs.size()));
    std::printf(
        "Sample 14 L%d real PIV + 9x9 fit: %zu columns with P > 4 W, gain %.3f, residual rms %.0f ue, "
        "truth rms %.0f ue\n",
        n, pairs.size(), gain, res * 1e6, std::sqrt(tt / double(pairs.size())) * 1e6);
    // PIV (32 px windows) and the fit (72 px) each attenuate a little at P > 4 W.
    EXPECT_GT(gain, 0.88);
    EXPECT_LT(gain, 1.05);
    EXPECT_LT(res, 150e-6);  // PIV noise propagated: about 0.03 px / (h sqrt(N S2)) per node
  }
}
