// Chain sample generator: link distances, bends, overlaps, the box,
// determinism, option errors, and loading the result into the engine.
#include "shearlab/dem/chain_growth.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <string>

#include "shearlab/core/error.hpp"
#include "shearlab/core/memory.hpp"
#include "shearlab/dem/engine.hpp"
#include "test_util.hpp"

namespace shearlab::dem {
namespace {

constexpr double kPi = 3.14159265358979323846;

ChainGrowthOptions small_options() {
  ChainGrowthOptions o;
  o.n_chains = 40;
  o.beads_per_chain = 8;
  o.radius_m = 1e-3;
  o.gap_max_m = 1e-3;
  o.theta_max_deg = 40.0;
  o.box_min_m = {-0.01, -0.01, 0.0};
  o.box_max_m = {0.01, 0.01, 0.02};
  o.seed = 7;
  return o;
}

Vec3 at(const ChainSample& s, std::size_t i) { return {s.x[i], s.y[i], s.z[i]}; }
double dist(const Vec3& a, const Vec3& b) {
  return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                   (a[2] - b[2]) * (a[2] - b[2]));
}

// Checks links, bends and the box; returns the largest bend, degrees.
double check_chains(const ChainGrowthOptions& o, const ChainSample& s) {
  const double r = o.radius_m, tol = 1e-12;
  const std::size_t n = static_cast<std::size_t>(o.beads_per_chain);
  EXPECT_EQ(s.size(), static_cast<std::size_t>(o.n_chains) * n);
  double worst_bend = 0.0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    EXPECT_EQ(s.chain_id[i], static_cast<int>(i / n));
    EXPECT_EQ(s.index_in_chain[i], static_cast<int>(i % n));
    const Vec3 p = at(s, i);
    for (int a = 0; a < 3; ++a) {
      EXPECT_GE(p[a], o.box_min_m[a] + r - tol) << "bead " << i;
      EXPECT_LE(p[a], o.box_max_m[a] - r + tol) << "bead " << i;
    }
    const std::size_t k = i % n;
    if (k >= 1) {
      const double l = dist(p, at(s, i - 1));
      EXPECT_GE(l, 2 * r - tol) << "link " << i - 1 << "-" << i;
      EXPECT_LE(l, 2 * r + o.gap_max_m + tol) << "link " << i - 1 << "-" << i;
    }
    if (k >= 2) {
      const Vec3 a = at(s, i - 2), b = at(s, i - 1);
      const Vec3 u{b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v{p[0] - b[0], p[1] - b[1], p[2] - b[2]};
      const double c = (u[0] * v[0] + u[1] * v[1] + u[2] * v[2]) / (dist(a, b) * dist(b, p));
      const double bend = std::acos(std::max(-1.0, std::min(1.0, c))) * 180.0 / kPi;
      worst_bend = std::max(worst_bend, bend);
      EXPECT_LE(bend, o.theta_max_deg + 1e-6) << "bend at bead " << i - 1;
    }
  }
  return worst_bend;
}

std::size_t brute_force_overlaps(const ChainSample& s, double min_dist) {
  std::size_t count = 0;
  for (std::size_t i = 0; i < s.size(); ++i)
    for (std::size_t j = i + 1; j < s.size(); ++j)
      if (dist(at(s, i), at(s, j)) < min_dist) ++count;
  return count;
}

TEST(ChainGrowth, LinksBendsAndBoxRespectTheLimits) {
  const auto o = small_options();
  const auto s = grow_chains(o);
  const double worst = check_chains(o, s);
  // The cap sampling uses the whole allowed range, not a narrower one.
  EXPECT_GT(worst, 0.8 * o.theta_max_deg);
  const double vb = 4.0 / 3.0 * kPi * 1e-9;
  EXPECT_NEAR(s.packing_fraction, 320 * vb / (0.02 * 0.02 * 0.02), 1e-12);
}

TEST(ChainGrowth, NoBeadsOverlapByBruteForce) {
  auto o = small_options();
  o.n_chains = 50;  // phi = 0.21, near the jamming density of the growth in this box
  const auto s = grow_chains(o);
  check_chains(o, s);
  EXPECT_EQ(brute_force_overlaps(s, 2 * o.radius_m * (1 - 1e-9)), 0u);
  // Gap-free links: beads touch exactly and still do not overlap.
  o.gap_max_m = 0.0;
  o.n_chains = 30;
  const auto t = grow_chains(o);
  check_chains(o, t);
  EXPECT_EQ(brute_force_overlaps(t, 2 * o.radius_m * (1 - 1e-9)), 0u);
}

TEST(ChainGrowth, StraightChainsWhenThetaMaxIsZero) {
  auto o = small_options();
  o.theta_max_deg = 0.0;
  o.n_chains = 10;
  o.beads_per_chain = 4;
  const auto s = grow_chains(o);
  EXPECT_LE(check_chains(o, s), 1e-5);
}

TEST(ChainGrowth, OneBeadPerChainGivesUnlinkedBeads) {
  auto o = small_options();
  o.beads_per_chain = 1;
  o.n_chains = 200;
  const auto s = grow_chains(o);
  check_chains(o, s);
  ASSERT_EQ(s.size(), 200u);
  for (std::size_t i = 0; i < s.size(); ++i) {
    EXPECT_EQ(s.chain_id[i], static_cast<int>(i));
    EXPECT_EQ(s.index_in_chain[i], 0);
  }
  EXPECT_EQ(brute_force_overlaps(s, 2 * o.radius_m * (1 - 1e-9)), 0u);
}

TEST(ChainGrowth, SameSeedIsIdenticalOtherSeedDiffers) {
  auto o = small_options();
  const auto a = grow_chains(o), b = grow_chains(o);
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.y, b.y);
  EXPECT_EQ(a.z, b.z);
  o.seed = 8;
  const auto c = grow_chains(o);
  ASSERT_EQ(c.size(), a.size());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (std::abs(a.x[i] - c.x[i]) > 1e-6) ++differ;
  EXPECT_GT(differ, a.size() / 2);
}

TEST(ChainGrowth, TwentyThousandBeadsInAFullSizeBox) {
  ChainGrowthOptions o;  // defaults: 2 mm beads, 1 mm gap, 40 deg
  o.n_chains = 2000;
  o.beads_per_chain = 10;
  o.box_min_m = {0, 0, 0};
  o.box_max_m = {0.1, 0.1, 0.06};
  const auto s = grow_chains(o);
  check_chains(o, s);
  EXPECT_NEAR(s.packing_fraction, 20000 * 4.0 / 3.0 * kPi * 1e-9 / 6e-4, 1e-12);
}

TEST(ChainGrowth, LongChainsFillTheFullSizeBoxByBacktracking) {
  // 48-bead chains are ~120 mm long, twice the box: without backtracking at
  // dead ends only ~24 fit (phi 0.03); with it ~158 (phi 0.22, seed 1).
  ChainGrowthOptions o;  // defaults: 60 x 60 x 40 mm box
  o.beads_per_chain = 48;
  o.n_chains = 100;
  const auto s = grow_chains(o);
  check_chains(o, s);
  EXPECT_GT(s.packing_fraction, 0.13);
}

template <class E>
void expect_error(const std::function<void(ChainGrowthOptions&)>& edit, const std::string& needle) {
  auto o = small_options();
  edit(o);
  try {
    grow_chains(o);
    ADD_FAILURE() << "no error for " << needle;
  } catch (const E& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(ChainGrowth, BadOptionsAreNamedConfigErrors) {
  expect_error<ConfigError>([](auto& o) { o.beads_per_chain = 0; },
                            "chain_growth.beads_per_chain = 0 is out of range: must be in [1, 100000]");
  expect_error<ConfigError>([](auto& o) { o.n_chains = 0; }, "chain_growth.n_chains = 0");
  expect_error<ConfigError>([](auto& o) { o.radius_m = 0; }, "chain_growth.radius_m = 0");
  expect_error<ConfigError>([](auto& o) { o.gap_max_m = 2.5e-3; },
                            "chain_growth.gap_max_m = 0.0025 is out of range: must be in [0, 0.002]");
  expect_error<ConfigError>([](auto& o) { o.gap_max_m = -1e-4; }, "chain_growth.gap_max_m");
  expect_error<ConfigError>([](auto& o) { o.theta_max_deg = 200; }, "chain_growth.theta_max_deg = 200");
  expect_error<ConfigError>([](auto& o) { o.box_max_m[1] = -0.0085; },
                            "chain_growth.box_max_m[1] - chain_growth.box_min_m[1] = 0.0015 m");
  expect_error<ConfigError>([](auto& o) { o.max_tries_per_bead = 0; }, "chain_growth.max_tries_per_bead = 0");
  expect_error<ConfigError>([](auto& o) { o.n_chains = 1000; }, "could place only");
  expect_error<ConfigError>([](auto& o) { o.n_chains = 1000; }, " of 1000 chains: enlarge the box");
}

TEST(ChainGrowth, JsonRoundTripAndUnknownKeys) {
  auto o = small_options();
  const auto back = chain_growth_from_json(to_json(o));
  EXPECT_EQ(to_json(back).dump(), to_json(o).dump());
  core::Json j = to_json(o);
  j["beads"] = 3;
  EXPECT_THROW(chain_growth_from_json(j), ConfigError);
}

Wall plane(const Vec3& point, const Vec3& normal) {
  Wall w;
  w.type = WallType::Plane;
  w.point_m = point;
  w.normal = normal;
  return w;
}

TEST(ChainGrowth, SampleLoadsIntoTheEngineAndSettlesUnderGravity) {
  const auto o = small_options();
  const auto sample = grow_chains(o);
  Scene s;
  s.threads = 1;
  s.local_damping = 0.3;
  s.particles.positions_m = sample.positions();
  s.particles.radius_m = {o.radius_m};
  s.chains.chain_length = o.beads_per_chain;
  s.links.gap_max_m = o.gap_max_m;
  s.links.theta_max_deg = o.theta_max_deg;
  const Vec3 lo = o.box_min_m, hi = o.box_max_m;
  s.walls = {plane(lo, {1, 0, 0}),  plane(hi, {-1, 0, 0}), plane(lo, {0, 1, 0}),
             plane(hi, {0, -1, 0}), plane(lo, {0, 0, 1}),  plane(hi, {0, 0, -1})};
  s.domain.min_m = lo;
  s.domain.max_m = hi;
  Engine e(s);  // validates overlaps and link distances
  ASSERT_EQ(e.size(), sample.size());
  EXPECT_EQ(e.links().size(), static_cast<std::size_t>(o.n_chains * (o.beads_per_chain - 1)));
  double z0 = 0, z1 = 0;
  for (std::size_t i = 0; i < e.size(); ++i) z0 += e.position(i)[2];
  e.step(400);
  for (std::size_t i = 0; i < e.size(); ++i) {
    const Vec3 p = e.position(i);
    z1 += p[2];
    for (int a = 0; a < 3; ++a) {
      ASSERT_TRUE(std::isfinite(p[a]));
      EXPECT_GE(p[a], lo[a] + 0.5 * o.radius_m) << "bead " << i;
      EXPECT_LE(p[a], hi[a] - 0.5 * o.radius_m) << "bead " << i;
    }
  }
  EXPECT_LT(z1, z0);  // the sample falls
}

// A chain far longer than its box used to search for hours: the candidate
// budget ends it with a message naming the key to change.
TEST(ChainGrowth, ChainsThatCannotFitGiveUpInBoundedTime) {
  ChainGrowthOptions o;
  o.n_chains = 1;
  o.beads_per_chain = 100000;  // 200 m of chain in a 60 mm box
  o.max_candidates_per_bead = 5;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    grow_chains(o);
    FAIL() << "grew";
  } catch (const ConfigError& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind("chain_growth: gave up after 500000 candidate positions", 0), 0u) << m;
    EXPECT_NE(
        m.find("lower chain_growth.beads_per_chain (direct_shear.sample.beads_per_chain in a direct shear "
               "scene)"),
        std::string::npos)
        << m;
  }
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 30.0);
}

TEST(ChainGrowth, SamplesBeyondTheMachinesMemoryAreRefusedBeforeAllocating) {
  ChainGrowthOptions o;
  o.n_chains = 400000000;
  o.beads_per_chain = 1;
  if (core::physical_memory_bytes() > 853e9) GTEST_SKIP() << "this machine holds 853 GB";
  try {
    grow_chains(o);
    FAIL() << "grew";
  } catch (const ConfigError& e) {
    const std::string m = e.what();
    EXPECT_NE(
        m.find("chain_growth.n_chains * chain_growth.beads_per_chain = 400000000 beads need about 853 GB "
               "(84 B per bead to grow, 2048 B to simulate), more than this machine's "),
        std::string::npos)
        << m;
    EXPECT_NE(m.find("lower chain_growth.n_chains (direct_shear.sample.chains in a direct shear scene)"),
              std::string::npos)
        << m;
  }
}

// The reports: `--set sample.beads_per_chain=100000` (the direct shear's
// documented maximum) hung, `--set sample.chains=100000000` ended in
// std::bad_alloc. Both are one-line errors, exit 2, in seconds.
TEST(ChainGrowth, DirectShearSamplesThatCannotBeGrownAreOneLineErrors) {
  const std::string quick = "'" + test::source_dir() + "/data_samples/dem/quick.json'";
  for (const auto& [set, needle] :
       {std::pair<std::string, std::string>{
            "sample.beads_per_chain=100000",
            "lower chain_growth.beads_per_chain (direct_shear.sample.beads_per_chain"},
        {"sample.chains=100000000", "lower chain_growth.n_chains (direct_shear.sample.chains"}}) {
    const auto r = test::run_cli("dem check " + quick + " --set " + set);
    EXPECT_EQ(r.exit_code, 2) << set << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << set << ": " << r.err;
  }
}

}  // namespace
}  // namespace shearlab::dem
