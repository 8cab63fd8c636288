// Closed-form physics: resting bead, restitution, incline, rolling, energy
// conservation, the time-step limit.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "shearlab/core/error.hpp"
#include "shearlab/dem/engine.hpp"

namespace shearlab::dem {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kR = 1e-3;  // 2 mm beads
constexpr double kRho = 8500.0;
const double kMass = kRho * 4.0 / 3.0 * kPi * kR * kR * kR;

Wall floor_plane() {
  Wall w;
  w.type = WallType::Plane;
  w.point_m = {0, 0, 0};
  w.normal = {0, 0, 1};
  return w;
}

Scene one_bead(Vec3 pos, Vec3 vel = {0, 0, 0}) {
  Scene s;
  s.threads = 1;
  s.particles.positions_m = {pos};
  s.particles.radius_m = {kR};
  s.particles.velocities_m_s = {vel};
  s.walls = {floor_plane()};
  return s;
}

TEST(DemPhysics, RestingBeadCarriesItsWeightWithOverlapMgOverKn) {
  Scene s = one_bead({0, 0, kR});
  s.contact.kn_N_m = s.wall_contact.kn_N_m = 2e5;
  Engine e(s);
  e.step(20000);  // ~ 300 contact periods with e = 0.5: at rest
  const double mg = kMass * 9.81;
  EXPECT_NEAR(e.group_state(0).force_N[2], -mg, 1e-6 * mg);  // the floor is pushed down by mg
  EXPECT_NEAR(e.force(0)[2], 0.0, 1e-6 * mg);
  const double overlap = kR - e.position(0)[2];
  EXPECT_NEAR(overlap, mg / 2e5, 1e-5 * mg / 2e5);
  auto c = e.contacts();
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].kind, ContactKind::Wall);
  EXPECT_NEAR(c[0].normal_force_N[2], mg, 1e-6 * mg);
  EXPECT_NEAR(c[0].overlap_m, mg / 2e5, 1e-5 * mg / 2e5);
}

TEST(DemPhysics, DensityScalingMultipliesInertiaButLeavesTheWeight) {
  // 100x density scaling: the bead is 100x heavier to accelerate, but still
  // weighs m g, so it rests on the same overlap and loads the floor by m g.
  Scene s = one_bead({0, 0, kR});
  s.particles.density_scale = 100.0;
  Engine e(s);
  EXPECT_NEAR(e.info().min_mass_kg, 100 * kMass, 1e-12 * kMass);  // the inertia is scaled
  e.step(20000);
  const double mg = kMass * 9.81;
  EXPECT_NEAR(e.group_state(0).force_N[2], -mg, 1e-6 * mg);
  EXPECT_NEAR(kR - e.position(0)[2], mg / s.wall_contact.kn_N_m, 1e-5 * mg / s.wall_contact.kn_N_m);
  // The potential energy is that of the true mass.
  EXPECT_NEAR(e.energies().potential_gravity_J, mg * e.position(0)[2], 1e-9 * mg * kR);
}

// A 12^3 lattice of touching beads, moving at random, no gravity: with
// the given Verlet skin its neighbour rows are short (0.2 mm) or hold
// hundreds of partners (10 mm), longer than a pair batch (256), so the pair
// pass splits them over batches and carries the bead's sums across.
Scene touching_lattice(double skin_m) {
  Scene s;
  s.threads = 1;
  s.gravity_m_s2 = {0, 0, 0};
  s.neighbor.skin_m = skin_m;
  s.contact.mu_r = 0.1;  // every column of the batch carries data
  s.particles.overlap_tolerance_m = 1e-5;
  const int n = 12;
  const double a = 2 * kR - 1e-6;  // 1 um overlap with each of 6 neighbours
  std::mt19937 rng(12345);
  std::uniform_real_distribution<double> v(-0.5e-3, 0.5e-3);  // m/s
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        s.particles.positions_m.push_back({i * a, j * a, k * a});
        s.particles.velocities_m_s.push_back({v(rng), v(rng), v(rng)});
      }
  s.particles.radius_m = {kR};
  return s;
}

TEST(DemPairPass, RowsLongerThanABatchGiveEveryBeadItsWholeSum) {
  Engine wide(touching_lattice(10e-3)), narrow(touching_lattice(0.2e-3));
  ASSERT_GT(wide.info().max_neighbor_row, 256);  // split over batches
  ASSERT_LT(narrow.info().max_neighbor_row, 256);
  wide.step(20);
  narrow.step(20);
  // Newton's third law: the forces sum to zero (a piece of a bead's own sum
  // lost across a batch boundary would leave its partners' reactions
  // unbalanced), and each bead's force and torque are those of the short
  // rows (the same contacts, summed in another order).
  double fmax = 0, tmax = 0;
  Vec3 total{0, 0, 0};
  for (std::size_t i = 0; i < wide.size(); ++i) {
    for (int c = 0; c < 3; ++c) {
      fmax = std::max(fmax, std::abs(narrow.force(i)[c]));
      tmax = std::max(tmax, std::abs(narrow.torque(i)[c]));
      total[c] += wide.force(i)[c];
    }
  }
  ASSERT_GT(fmax, 0.0);
  ASSERT_GT(tmax, 0.0);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(total[c], 0.0, 1e-9 * fmax);
  for (std::size_t i = 0; i < wide.size(); ++i)
    for (int c = 0; c < 3; ++c) {
      ASSERT_NEAR(wide.force(i)[c], narrow.force(i)[c], 1e-9 * fmax) << "bead " << i;
      ASSERT_NEAR(wide.torque(i)[c], narrow.torque(i)[c], 1e-9 * tmax) << "bead " << i;
    }
}

double head_on_restitution(double e_set) {
  Scene s;
  s.threads = 1;
  s.gravity_m_s2 = {0, 0, 0};
  s.particles.positions_m = {{0, 0, 0}, {2 * kR + 1e-5, 0, 0}};
  s.particles.radius_m = {kR};
  s.particles.velocities_m_s = {{0.1, 0, 0}, {-0.1, 0, 0}};
  s.contact.restitution = e_set;
  // The dashpot sees the half-step velocity (as in LAMMPS), a first-order
  // error ~ zeta omega dt: converge it with a small step (docs/dem.md gives
  // the bias at the default step).
  s.time.dt_safety = 0.004;
  Engine e(s);
  e.step(20000);
  const double v_after = e.velocity(1)[0] - e.velocity(0)[0];
  return v_after / 0.2;
}

TEST(DemPhysics, HeadOnImpactReturnsTheSetRestitutionWithinOnePercent) {
  for (double es : {0.3, 0.5, 0.9}) {
    const double got = head_on_restitution(es);
    EXPECT_NEAR(got, es, 0.01 * es) << "set e = " << es;
  }
}

TEST(DemPhysics, WallImpactReturnsTheSetRestitution) {
  Scene s = one_bead({0, 0, kR + 1e-5}, {0, 0, -0.2});
  s.gravity_m_s2 = {0, 0, 0};
  s.wall_contact.restitution = 0.6;
  s.time.dt_safety = 0.004;
  Engine e(s);
  e.step(20000);
  EXPECT_NEAR(e.velocity(0)[2] / 0.2, 0.6, 0.006);
}

// A bead on an incline, rolling blocked by mu_r > mu_s so it behaves as a
// block: sticks for tan(a) < mu_s, otherwise slides with g (sin a - mu cos a).
// The incline is the floor with gravity tilted by a.
Scene incline(double alpha) {
  const double g = 9.81;
  Scene s = one_bead({0, 0, kR - kMass * g * std::cos(alpha) / 1e5});
  s.gravity_m_s2 = {g * std::sin(alpha), 0, -g * std::cos(alpha)};
  s.wall_contact.mu_s = 0.5;
  s.wall_contact.mu_r = 2.0;
  return s;
}

TEST(DemPhysics, BeadOnInclineSticksBelowTheFrictionAngle) {
  const double alpha = std::atan(0.8 * 0.5);
  Engine e(incline(alpha));
  e.step(2000);
  const double x1 = e.position(0)[0];
  e.step(20000);
  EXPECT_LT(std::abs(e.position(0)[0] - x1), 1e-9);  // no creep once the springs are loaded
  EXPECT_LT(std::abs(e.velocity(0)[0]), 1e-6);
}

TEST(DemPhysics, BeadOnInclineSlidesWithTheCoulombAcceleration) {
  const double alpha = std::atan(1.5 * 0.5);
  Engine e(incline(alpha));
  e.step(2000);
  const double t1 = e.time_s(), v1 = e.velocity(0)[0];
  e.step(20000);
  const double a = (e.velocity(0)[0] - v1) / (e.time_s() - t1);
  const double expect = 9.81 * (std::sin(alpha) - 0.5 * std::cos(alpha));
  EXPECT_NEAR(a, expect, 0.01 * expect);
}

Scene sliding_bead(double mu_r) {
  Scene s = one_bead({0, 0, kR - kMass * 9.81 / 1e5}, {0.1, 0, 0});
  s.wall_contact.mu_s = 0.3;
  s.wall_contact.mu_r = mu_r;
  return s;
}

TEST(DemPhysics, SlidingBeadStartsRollingAtFiveSeventhsOfItsSpeed) {
  Engine e(sliding_bead(0.0));
  // Slip ends after t = 2 v0 / (7 mu g) = 9.7 ms.
  e.step(static_cast<std::int64_t>(0.03 / e.info().dt_s));
  const double v = e.velocity(0)[0];
  EXPECT_NEAR(v, 5.0 / 7.0 * 0.1, 0.005 * 5.0 / 7.0 * 0.1);
  EXPECT_NEAR(e.angular_velocity(0)[1] * kR, v, 1e-3 * v);  // rolling without slip
  e.step(static_cast<std::int64_t>(0.03 / e.info().dt_s));
  EXPECT_NEAR(e.velocity(0)[0], v, 1e-3 * v);  // and keeps rolling with mu_r = 0
}

TEST(DemPhysics, RollingResistanceDeceleratesAtFiveSeventhsMuRgAndStops) {
  const double mu_r = 0.05;
  Engine e(sliding_bead(mu_r));
  const double dt = e.info().dt_s;
  e.step(static_cast<std::int64_t>(0.03 / dt));
  const double t1 = e.time_s(), v1 = e.velocity(0)[0];
  e.step(static_cast<std::int64_t>(0.05 / dt));
  const double a = (v1 - e.velocity(0)[0]) / (e.time_s() - t1);
  const double expect = 5.0 / 7.0 * mu_r * 9.81;  // rolling sphere: M = mu_r R m g
  EXPECT_NEAR(a, expect, 0.03 * expect);
  // stops within 1.2x the predicted time
  const double t_stop = v1 / expect;
  e.step(static_cast<std::int64_t>((t1 + 1.2 * t_stop - e.time_s()) / dt));
  EXPECT_LT(std::abs(e.velocity(0)[0]), 1e-3 * 0.1);
  const double x_stop = e.position(0)[0];
  e.step(static_cast<std::int64_t>(0.05 / dt));
  EXPECT_LT(std::abs(e.position(0)[0] - x_stop), 1e-5);
}

TEST(DemPhysics, TotalEnergyDriftsLessThan1e4WithoutDampingAndFriction) {
  Scene s;
  s.threads = 1;
  s.time.dt_safety = 0.02;  // energy error per collision ~ (omega dt)^2
  s.contact.restitution = s.wall_contact.restitution = 1.0;
  s.contact.mu_s = s.wall_contact.mu_s = 0.0;
  s.contact.tangential_damping_ratio = s.wall_contact.tangential_damping_ratio = 0.0;
  // 5 x 5 x 4 beads with random-ish velocities in a closed box
  const double L = 0.016;
  for (int k = 0; k < 100; ++k) {
    const int ix = k % 5, iy = (k / 5) % 5, iz = k / 25;
    s.particles.positions_m.push_back({0.002 + ix * 0.003, 0.002 + iy * 0.003, 0.002 + iz * 0.003});
    s.particles.velocities_m_s.push_back(
        {0.2 * std::sin(1.3 * k), 0.2 * std::cos(2.1 * k), 0.2 * std::sin(0.7 * k + 1)});
  }
  s.particles.radius_m = {kR};
  for (int a = 0; a < 3; ++a)
    for (int side = 0; side < 2; ++side) {
      Wall w;
      w.point_m = {0, 0, 0};
      w.normal = {0, 0, 0};
      w.point_m[a] = side ? L : 0.0;
      w.normal[a] = side ? -1.0 : 1.0;
      s.walls.push_back(w);
    }
  Engine e(s);
  const double e0 = e.energies().total();
  double worst = 0;
  for (int block = 0; block < 100; ++block) {
    e.step(1000);
    worst = std::max(worst, std::abs(e.energies().total() - e0) / std::abs(e0));
  }
  EXPECT_EQ(e.step_count(), 100000);
  EXPECT_LT(worst, 1e-4);
  EXPECT_GT(e.rebuild_count(), 10);  // the beads did move around
}

TEST(DemPhysics, StepAboveTheStabilityLimitIsRefusedWithTheLimit) {
  Scene s = one_bead({0, 0, kR});
  s.time.dt_s = 1e-4;
  try {
    Engine e(s);
    FAIL() << "no error";
  } catch (const ConfigError& err) {
    const std::string m = err.what();
    EXPECT_NE(m.find("dem.time.dt_s = 0.0001"), std::string::npos) << m;
    EXPECT_NE(m.find("stability limit"), std::string::npos) << m;
    // limit = 2 / sqrt(2 k_n / m)
    const double lim = 2.0 / std::sqrt(2 * 1e5 / kMass);
    char buf[64];
    std::snprintf(buf, sizeof buf, "%g", lim);
    EXPECT_NE(m.find(buf), std::string::npos) << m << " should contain " << buf;
  }
  s.time.dt_s = 0.5 * 2.0 / std::sqrt(2 * 1e5 / kMass);
  EXPECT_NO_THROW(Engine{s});
}

}  // namespace
}  // namespace shearlab::dem
