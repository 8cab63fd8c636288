// The angle-of-repose scene: the surface fit on heaps of known angle, the
// published frictionless case, rolling resistance raising the angle, resume,
// and the configuration's one-line errors.
#include "shearlab/dem/repose.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>

#include "shearlab/core/error.hpp"
#include "shearlab/core/fs.hpp"
#include "shearlab/core/hdf5.hpp"
#include "test_util.hpp"

namespace shearlab::dem {
namespace {

constexpr double kPi = 3.14159265358979323846;

/// A heap of beads of radius r: a cone of the given angle and base radius
/// whose surface beads lie at random positions with their tops on the
/// surface, and random beads under it (deterministic LCG).
std::vector<Vec3> cone(double angle_deg, double base_radius, double r) {
  std::vector<Vec3> c;
  const double t = std::tan(angle_deg * kPi / 180), h = base_radius * t;
  std::uint64_t state = 12345;
  auto uniform = [&] {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(state >> 11) / 9007199254740992.0;
  };
  for (int k = 0; k < 20000; ++k) {
    const double rho = base_radius * std::sqrt(uniform()), phi = 2 * kPi * uniform();
    const double top = h - rho * t;
    if (top < 2 * r) continue;
    const double depth = k % 2 ? 0.0 : (top - 2 * r) * uniform();  // half on the surface, half inside
    c.push_back({rho * std::cos(phi), rho * std::sin(phi), top - r - depth});
  }
  return c;
}

TEST(ReposeFit, RecoversTheAngleOfAConeOfBeads) {
  for (const double angle : {15.0, 25.0, 35.0}) {
    const auto beads = cone(angle, 0.04, 1e-3);
    const auto s = heap_surface(beads, 1e-3, 8, 2e-3, 0.06);
    const auto a = fit_repose_angle(s, 8, 0.15, 0.85);
    EXPECT_NEAR(a.angle_deg, angle, 0.5) << "cone of " << angle << " deg";
    EXPECT_LT(a.std_error_deg, 0.5);
    for (const double v : a.sector_deg) EXPECT_TRUE(std::isfinite(v));
  }
}

TEST(ReposeFit, ABeadThatRolledAwayDoesNotMoveTheAngle) {
  auto beads = cone(25.0, 0.04, 1e-3);
  const auto a0 = fit_repose_angle(heap_surface(beads, 1e-3, 8, 2e-3, 0.1), 8, 0.15, 0.85);
  // A bead far out on the base, and one stacked higher than the heap out
  // there: both lie beyond the first empty bin, so neither the fit nor the
  // heap's height sees them.
  beads.push_back({0.07, 0.001, 1e-3});
  beads.push_back({0.08, 0.001, 0.02});
  const auto a1 = fit_repose_angle(heap_surface(beads, 1e-3, 8, 2e-3, 0.1), 8, 0.15, 0.85);
  EXPECT_DOUBLE_EQ(a0.angle_deg, a1.angle_deg);
  EXPECT_DOUBLE_EQ(a0.heap_height_m, a1.heap_height_m);
}

TEST(ReposeFit, AFlatLayerHasNoAngle) {
  std::vector<Vec3> beads;
  for (int i = 0; i < 20; ++i) beads.push_back({1e-3 + 2e-3 * i, 0.0, 1e-3});
  const auto a = fit_repose_angle(heap_surface(beads, 1e-3, 4, 2e-3, 0.1), 4, 0.15, 0.85);
  // Every bin is at the top, none inside [0.15, 0.85] of the height.
  EXPECT_TRUE(std::isnan(a.angle_deg));
}

/// The smallest heap that still has a slope to fit: ~200 beads, seconds.
ReposeOptions tiny(double mu_s, double mu_r) {
  ReposeOptions o;
  o.container.radius_m = 0.006;
  o.container.fill_height_m = 0.012;
  o.contact.mu_s = mu_s;
  o.contact.mu_r = mu_r;
  o.threads = 1;
  return o;
}

ReposeSummary run(const ReposeOptions& o, const std::string& out, std::int64_t stop_after = -1,
                  bool resume = false) {
  RunOptions r;
  r.output_path = out;
  r.progress = false;
  r.stop_after_step = stop_after;
  r.resume = resume;
  return run_repose(o, to_json(o), r);
}

// Frictionless spheres have a macroscopic friction coefficient of about 0.1
// (Peyneau & Roux, Phys. Rev. E 78 (2008) 011307: mu* = 0.10, 5.7 deg), so
// their heap keeps no slope steeper than that; frictional spheres keep more,
// and rolling resistance raises the angle further (Zhou et al., Phys. Rev. E
// 64 (2001) 021301).
TEST(Repose, FrictionlessSpheresKeepNoSlopeBeyondTheirPackingsFrictionAngleAndFrictionAndRollingResistanceRaiseIt) {
  test::TempDir dir;
  auto o0 = tiny(0.0, 0.0);
  o0.wall_contact.mu_s = 0;
  const auto s0 = run(o0, dir / "frictionless.h5");
  const auto s1 = run(tiny(0.4, 0.0), dir / "sliding.h5");
  const auto s2 = run(tiny(0.4, 0.1), dir / "rolling.h5");
  // Flat to within the fit: a frictionless heap spreads to a layer whose
  // fitted slope may come out a hair below zero (-8e-7 deg on one sample).
  EXPECT_GT(s0.angle.angle_deg, -0.5);
  EXPECT_LT(s0.angle.angle_deg, 7.0);
  EXPECT_GT(s1.angle.angle_deg, s0.angle.angle_deg + 4.0);
  EXPECT_GT(s2.angle.angle_deg, s1.angle.angle_deg + 3.0);
  EXPECT_LT(s2.angle.angle_deg, 40.0);
  std::printf("angles: frictionless %.2f, mu_s 0.4 %.2f, mu_r 0.1 %.2f deg\n", s0.angle.angle_deg,
              s1.angle.angle_deg, s2.angle.angle_deg);
  // The file holds the angle, its surface and the stage series.
  const auto f = core::H5File::open(dir / "rolling.h5");
  EXPECT_DOUBLE_EQ(f.attr_double("/repose", "angle_deg"), s2.angle.angle_deg);
  EXPECT_EQ(f.read_table_column("/repose/surface", "radius_m").size(), s2.angle.used.size());
  const auto stage = f.read_table_column("/repose/series", "stage");
  ASSERT_FALSE(stage.empty());
  EXPECT_EQ(stage.front(), 0.0);
  EXPECT_EQ(stage.back(), 2.0);
  EXPECT_GT(s2.lift_s, 0.0);
}

TEST(Repose, AResumedRunGivesTheAngleOfTheUninterruptedOne) {
  test::TempDir dir;
  const auto o = tiny(0.4, 0.05);
  const auto whole = run(o, dir / "whole.h5");
  // Stop in the lift (the fill of this heap takes a few 10^4 steps).
  const auto part = run(o, dir / "cut.h5", whole.run.final_step / 2);
  ASSERT_TRUE(part.run.stopped_early);
  const auto rest = run(o, dir / "cut.h5", -1, true);
  EXPECT_TRUE(rest.run.resumed);
  EXPECT_EQ(rest.run.final_step, whole.run.final_step);
  EXPECT_DOUBLE_EQ(rest.angle.angle_deg, whole.angle.angle_deg);
}

TEST(ReposeConfig, NonPhysicalAndInconsistentKeysAreOneLineErrors) {
  auto expect_error = [](const std::string& patch, const std::string& what) {
    core::Json j = core::Json::parse(R"({"scene": "repose"})");
    j.merge_patch(core::Json::parse(patch));
    try {
      repose_from_json(j);
      ADD_FAILURE() << "accepted " << patch;
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  expect_error(R"({"container": {"radius_m": 0.003}})", "repose.container.radius_m");
  expect_error(R"({"container": {"lift_speed_m_s": -1}})", "repose.container.lift_speed_m_s");
  expect_error(R"({"stages": {"settle_min_s": 2, "settle_max_s": 1}})", "repose.stages.settle_max_s");
  expect_error(R"({"measure": {"fit_from": 0.9, "fit_to": 0.5}})", "repose.measure.fit_from");
  expect_error(R"({"contact": {"kn_N_m": -5}})", "repose.contact.kn_N_m");
  expect_error(R"({"contanier": {}})", "contanier");
}

TEST(ReposeCli, RunsTheSceneAndPrintsTheAngle) {
  test::TempDir dir;
  const auto r = test::run_cli(
      "dem run " + test::source_dir() + "/data_samples/dem/repose_N1.json -o " + (dir / "r.h5") +
      " --set container.radius_m=0.006 --set container.fill_height_m=0.012 --threads 1");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("angle of repose"), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("r_profile.png"), std::string::npos) << r.out;
  EXPECT_TRUE(core::file_exists(dir / "r_profile.png"));
  const auto again = test::run_cli("dem run " + test::source_dir() + "/data_samples/dem/repose_N1.json -o " +
                                   (dir / "r.h5"));
  EXPECT_NE(again.exit_code, 0);
  EXPECT_NE(again.err.find("--force"), std::string::npos) << again.err;
}

}  // namespace
}  // namespace shearlab::dem
