// Engine-level guarantees (reproducibility, contact history across rebuilds,
// periodic boundaries, moving walls) and the run driver (HDF5, XDMF,
// checkpoint/restart, CLI).
#include "shearlab/dem/run.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <vector>

#include "shearlab/core/error.hpp"
#include "shearlab/core/hdf5.hpp"
#include "shearlab/dem/engine.hpp"
#include "test_util.hpp"

namespace shearlab::dem {
namespace {

constexpr double kR = 1e-3;

// n beads on a jittered lattice in a box with 5 walls, falling.
Scene box_scene(int n, int threads) {
  Scene s;
  s.threads = threads;
  const double L = 0.02;
  int k = 0;
  for (int iz = 0; k < n; ++iz)
    for (int iy = 0; iy < 8 && k < n; ++iy)
      for (int ix = 0; ix < 8 && k < n; ++ix, ++k)
        s.particles.positions_m.push_back({0.0015 + ix * 0.0024 + 1e-4 * std::sin(7.0 * k),
                                           0.0015 + iy * 0.0024 + 1e-4 * std::cos(3.0 * k),
                                           0.0015 + iz * 0.0024});
  s.particles.radius_m = {kR};
  s.particles.initial_velocity_m_s = {0, 0, -0.3};
  s.contact.mu_r = 0.1;
  for (int a = 0; a < 3; ++a)
    for (int side = 0; side < (a < 2 ? 2 : 1); ++side) {
      Wall w;
      w.normal = {0, 0, 0};
      w.point_m[a] = side ? L : 0.0;
      w.normal[a] = side ? -1.0 : 1.0;
      s.walls.push_back(w);
    }
  s.neighbor.sort_every_rebuilds = 3;
  return s;
}

TEST(DemEngine, SameSceneAndThreadsGiveBitIdenticalResults) {
  const Scene s = box_scene(200, 2);
  Engine a(s), b(s);
  a.step(2500);
  b.step(2500);
  ASSERT_GT(a.rebuild_count(), 5);
  const auto sa = a.snapshot(), sb = b.snapshot();
  EXPECT_EQ(sa.position_m, sb.position_m);
  EXPECT_EQ(sa.angular_velocity_rad_s, sb.angular_velocity_rad_s);
  EXPECT_GT(a.frictional_contact_count(), 0u);
  // 1 and 2 threads agree to rounding over a short run (different sum order)
  Scene s1 = s;
  s1.threads = 1;
  Engine c(s1);
  c.step(300);
  Engine d(s);
  d.step(300);
  for (std::size_t i = 0; i < c.size(); ++i) EXPECT_NEAR(c.position(i)[2], d.position(i)[2], 1e-9);
}

// The threads' shares are balanced by work (WorkSplit), and each thread's
// force buffer is gathered only where it can hold forces: a force lost at a
// share's edge (a pair partner, a link or bend end in the other share) would
// show here as a difference far above rounding.
TEST(DemEngine, TwoThreadsWithChainsAndWallsFollowOneThreadToRounding) {
  Scene s1 = box_scene(192, 1);
  s1.chains.chain_length = 8;  // each lattice row a chain: links and bends cross the shares
  s1.links.theta_max_deg = 20.0;
  s1.neighbor.sort_every_rebuilds = 1;
  for (std::size_t k = 0; k < s1.particles.positions_m.size(); ++k)  // the chains collide at once
    s1.particles.velocities_m_s.push_back({0.4 * std::sin(1.7 * k), 0.4 * std::cos(2.3 * k), -0.3});
  // Three threads too: the middle share's write window overlaps both of its
  // neighbours', and the gather's split (WorkSplit::gather) differs from the
  // pair pass's on every share.
  for (int threads : {2, 3}) {
    SCOPED_TRACE("threads " + std::to_string(threads));
    Scene s2 = s1;
    s2.threads = threads;
    Engine one(s1), two(s2);
    std::size_t touching = 0;  // the most pairs touching at once: the test must see contacts
    for (int k = 0; k < 30; ++k) {
      one.step(100);
      two.step(100);
      touching = std::max(touching, one.frictional_contact_count());
    }
    ASSERT_GT(one.rebuild_count(), 3);
    ASSERT_GT(touching, 10u);
    double fmax = 0;
    for (std::size_t i = 0; i < one.size(); ++i)
      for (int c = 0; c < 3; ++c) fmax = std::max(fmax, std::abs(one.force(i)[c]));
    ASSERT_GT(fmax, 0.0);
    for (std::size_t i = 0; i < one.size(); ++i)
      for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(one.position(i)[c], two.position(i)[c], 1e-10) << i;
        EXPECT_NEAR(one.force(i)[c], two.force(i)[c], 1e-8 * fmax) << i;
      }
    const auto la = one.links(), lb = two.links();
    ASSERT_EQ(la.size(), 168u);
    EXPECT_EQ(la.size(), lb.size());
  }
}

TEST(DemEngine, TwoThreadChainedRunResumesFromAStateBitForBit) {
  // Saved long after the start, when the rows and the threads' shares differ
  // from those of a fresh engine: the load must restore the split too. The
  // packing is flat (8 x 8 beads, 3 layers), so the cells' order is not the
  // z-major one a fresh list starts with (NeighborList::choose_order).
  Scene s = box_scene(192, 2);
  s.chains.chain_length = 8;
  s.neighbor.sort_every_rebuilds = 2;
  for (std::size_t k = 0; k < s.particles.positions_m.size(); ++k)
    s.particles.velocities_m_s.push_back({0.4 * std::sin(1.7 * k), 0.4 * std::cos(2.3 * k), -0.3});
  test::TempDir tmp;
  Engine straight(s);
  straight.step(2500);
  {
    auto f = core::H5File::create(tmp / "state.h5");
    straight.save_state(f, "/state");
  }
  Engine resumed(s);
  resumed.load_state(core::H5File::open(tmp / "state.h5"), "/state");
  straight.step(300);
  resumed.step(300);
  for (std::size_t i = 0; i < straight.size(); ++i) {
    EXPECT_EQ(straight.position(i), resumed.position(i)) << i;
    EXPECT_EQ(straight.velocity(i), resumed.velocity(i)) << i;
  }
}

TEST(DemEngine, StaticFrictionHoldsAcrossNeighbourRebuildsAndReordering) {
  // Bead 1 pressed sideways against the fixed bead 0 by gravity's x part;
  // its z part is held by static friction (rolling blocked by mu_r). Bead 2
  // flies by fast, forcing rebuilds (with reordering) every few steps.
  Scene s;
  s.threads = 2;
  const double g = 9.81;
  s.gravity_m_s2 = {-g, 0, -0.3 * g};
  s.contact.mu_s = 0.5;
  s.contact.mu_r = 2.0;
  const double m = 8500.0 * 4.0 / 3.0 * 3.14159265358979 * kR * kR * kR;
  s.particles.positions_m = {{0, 0, 0}, {2 * kR - m * g / 1e5, 0, 0}, {0.01, 0.01, 0.0}};
  s.particles.velocities_m_s = {{0, 0, 0}, {0, 0, 0}, {0, 5.0, 0}};
  s.particles.radius_m = {kR};
  s.particles.fixed = {0};
  s.neighbor.sort_every_rebuilds = 1;
  s.domain.min_m = {-0.02, -0.02, -0.02};
  s.domain.max_m = {0.02, 0.02, 0.02};
  Engine e(s);
  e.step(2000);
  const double z1 = e.position(1)[2];
  const auto r1 = e.rebuild_count();
  e.step(20000);
  EXPECT_GT(e.rebuild_count() - r1, 200);
  EXPECT_LT(std::abs(e.position(1)[2] - z1), 1e-9);
}

TEST(DemEngine, PeriodicBeadWrapsAndCollidesAcrossTheBoundary) {
  Scene s;
  s.threads = 1;
  s.gravity_m_s2 = {0, 0, 0};
  s.domain.min_m = {0, 0, 0};
  s.domain.max_m = {0.02, 0.02, 0.01};
  s.domain.periodic_x = true;
  s.contact.restitution = 1.0;
  s.contact.mu_s = 0;
  // two beads that meet across x = 0
  s.particles.positions_m = {{0.0012, 0.01, 0.005}, {0.0188, 0.01, 0.005}};
  s.particles.velocities_m_s = {{-0.1, 0, 0}, {0.1, 0, 0}};
  s.particles.radius_m = {kR};
  Engine e(s);
  e.step(static_cast<std::int64_t>(0.01 / e.info().dt_s));
  // elastic head-on collision of equal masses: velocities exchanged
  EXPECT_NEAR(e.velocity(0)[0], 0.1, 1e-3);
  EXPECT_NEAR(e.velocity(1)[0], -0.1, 1e-3);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_GE(e.position(i)[0], 0.0);
    EXPECT_LT(e.position(i)[0], 0.02);
  }
}

TEST(DemEngine, MovingWallGroupsDragBeadsAndReportTheirForce) {
  // a bead resting on a floor that moves at 1 cm/s: friction accelerates it
  Scene s;
  s.threads = 1;
  const double m = 8500.0 * 4.0 / 3.0 * 3.14159265358979 * kR * kR * kR;
  s.particles.positions_m = {{0, 0, kR - m * 9.81 / 1e5}};
  s.particles.radius_m = {kR};
  Wall w;
  w.type = WallType::Rect;
  w.point_m = {0, 0, 0};
  w.half_u_m = {0.05, 0, 0};
  w.half_v_m = {0, 0.05, 0};
  w.group = "belt";
  s.walls = {w};
  WallGroup g;
  g.name = "belt";
  g.mode = GroupMode::Velocity;
  g.velocity_m_s = {0.01, 0, 0};
  s.groups = {g};
  Engine e(s);
  const int belt = e.group_index("belt");
  e.step(static_cast<std::int64_t>(0.05 / e.info().dt_s));
  EXPECT_NEAR(e.group_state(belt).displacement_m[0], 0.01 * e.time_s(), 1e-9);
  EXPECT_NEAR(e.group_state(belt).force_N[2], -m * 9.81, 1e-6);
  // rolls with the belt: v = 2/7 v_belt for a sphere dragged from rest
  EXPECT_NEAR(e.velocity(0)[0], 2.0 / 7.0 * 0.01, 1e-4);
}

// Two layers of beads at rest in the box, a lid just above them (group
// "lid" in this mode).
Scene box_with_lid(int threads, GroupMode mode) {
  Scene s = box_scene(128, threads);
  s.particles.initial_velocity_m_s = {0, 0, 0};
  Wall lid;
  lid.point_m = {0, 0, 0.0015 + 0.0024 + kR + 5e-5};
  lid.normal = {0, 0, -1};
  lid.group = "lid";
  s.walls.push_back(lid);
  WallGroup g;
  g.name = "lid";
  g.mode = mode;
  s.groups = {g};
  return s;
}

TEST(DemEngine, ServoGroupHoldsItsTargetForce) {
  Scene s = box_with_lid(1, GroupMode::Servo);
  s.gravity_m_s2 = {0, 0, 0};
  s.local_damping = 0.5;
  WallGroup& g = s.groups[0];
  g.servo_axis = {0, 0, -1};
  g.servo_target_force_N = 2.0;
  g.servo_gain_m_s_N = 0.01;
  g.servo_max_speed_m_s = 0.05;
  Engine e(s);
  e.step(60000);
  const auto st = e.group_state(e.group_index("lid"));
  EXPECT_NEAR(st.force_N[2], 2.0, 0.02 * 2.0);  // beads push the lid up with the target force
}

// A lid driven by a controller outside the engine, which reads the lid's
// force and sets its velocity every step, as the direct shear rig drives its
// lower half.
Scene controlled_lid_scene(int threads) {
  Scene s = box_with_lid(threads, GroupMode::Velocity);
  s.chains.chain_length = 4;
  return s;
}

void drive_lid(Engine& e, int lid) {
  const double f = e.group_state(lid).force_N[2];
  e.set_group_velocity(lid, {0, 0, -0.2 + 0.1 * std::tanh(f)});
}

// step(n, between) runs the next drift inside the step's force region: the
// controller between the steps must see and steer the same run as between
// step(1) calls, bit for bit, on one thread and on two.
TEST(DemEngine, StepsWithABetweenCallbackMatchSingleStepsBitForBit) {
  for (int threads : {1, 2}) {
    const Scene s = controlled_lid_scene(threads);
    Engine single(s), batched(s);
    const int lid = single.group_index("lid");
    std::vector<double> lid_force_single, lid_force_batched;
    for (int k = 0; k < 3000; ++k) {
      drive_lid(single, lid);
      single.step(1);
      lid_force_single.push_back(single.group_state(lid).force_N[2]);
    }
    for (int batch = 0; batch < 3; ++batch) {
      drive_lid(batched, lid);
      batched.step(1000, [&] {
        lid_force_batched.push_back(batched.group_state(lid).force_N[2]);
        drive_lid(batched, lid);
      });
      lid_force_batched.push_back(batched.group_state(lid).force_N[2]);
    }
    ASSERT_GT(single.rebuild_count(), 5);
    // the lid presses on the beads
    ASSERT_GT(*std::max_element(lid_force_single.begin(), lid_force_single.end()), 0.1);
    EXPECT_EQ(lid_force_single, lid_force_batched) << threads;
    EXPECT_EQ(single.step_count(), batched.step_count());
    const auto a = single.snapshot(), b = batched.snapshot();
    EXPECT_EQ(a.position_m, b.position_m) << threads;
    EXPECT_EQ(a.velocity_m_s, b.velocity_m_s) << threads;
    EXPECT_EQ(a.angular_velocity_rad_s, b.angular_velocity_rad_s) << threads;
  }
}

// Inside the callback the beads are half a step ahead: reading them is
// refused. A callback that throws leaves a whole state: the step under way
// is finished, and the run goes on as if it had stopped there.
TEST(DemEngine, BetweenStepsCallbackRefusesBeadReadsAndAThrowLeavesAWholeStep) {
  const Scene s = controlled_lid_scene(1);
  Engine e(s), ref(s);
  const int lid = e.group_index("lid");
  EXPECT_THROW(e.step(5, [&] { (void)e.position(0); }), std::logic_error);
  EXPECT_THROW(e.step(5, [&] { (void)e.energies(); }), std::logic_error);
  EXPECT_THROW(e.step(5, [&] { e.step(1); }), std::logic_error);
  EXPECT_EQ(e.step_count(), 6);  // each throw came after step 1's drift was done: 2 steps per call
  ref.step(6);
  EXPECT_EQ(e.snapshot().position_m, ref.snapshot().position_m);
  EXPECT_EQ(e.snapshot().velocity_m_s, ref.snapshot().velocity_m_s);
  e.step(10, [&] { drive_lid(e, lid); });  // and it is usable afterwards
  EXPECT_EQ(e.step_count(), 16);
}

// A loaded lid (a dead load: mass M, constant force F along -z) set down
// touching a fixed bead: on the linear spring k without damping it swings
// between overlap 0 and 2F/k with the period 2 pi sqrt(M / k); with damping
// it comes to rest at F/k, carrying F.
Engine loaded_lid(double restitution, double mass_kg, double force_N) {
  Scene s;
  s.threads = 1;
  s.gravity_m_s2 = {0, 0, 0};
  s.particles.positions_m = {{0, 0, 0}};
  s.particles.radius_m = {kR};
  s.particles.fixed = {0};
  s.wall_contact.restitution = restitution;
  Wall lid;
  lid.point_m = {0, 0, kR};
  lid.normal = {0, 0, -1};
  lid.group = "lid";
  s.walls = {lid};
  WallGroup g;
  g.name = "lid";
  g.mode = GroupMode::Load;
  g.servo_axis = {0, 0, -1};
  g.load_force_N = force_N;
  g.mass_kg = mass_kg;
  s.groups = {g};
  s.domain.min_m = {-0.01, -0.01, -0.01};
  s.domain.max_m = {0.01, 0.01, 0.01};
  return Engine(s);
}

TEST(DemEngine, LoadedLidSwingsOnItsContactWithTheClosedFormPeriodAndRestsAtItsLoad) {
  const double M = 0.01, F = 1.0, k = Scene{}.wall_contact.kn_N_m;
  const double period = 2 * 3.14159265358979 * std::sqrt(M / k);
  Engine e = loaded_lid(1.0, M, F);
  const int lid = e.group_index("lid");
  const double dt = e.info().dt_s;
  ASSERT_LT(dt, period / 200);
  // Deepest overlap and when it is reached over one period: half a period.
  double deepest = 0, t_deepest = 0;
  while (e.time_s() < period) {
    e.step(1);
    const double overlap = -e.group_state(lid).displacement_m[2];
    if (overlap > deepest) {
      deepest = overlap;
      t_deepest = e.time_s();
    }
  }
  EXPECT_NEAR(deepest, 2 * F / k, 0.002 * 2 * F / k);
  EXPECT_NEAR(t_deepest, 0.5 * period, 2 * dt);
  // Back at the top after a period, not lower (no energy gained).
  EXPECT_LT(-e.group_state(lid).displacement_m[2], 0.01 * F / k);

  Engine d = loaded_lid(0.3, M, F);
  // The dashpot damps the lid only weakly, zeta sqrt(m / M) with the bead's
  // mass m: let it ring down.
  d.step(static_cast<std::int64_t>(300 * period / dt));
  const auto st = d.group_state(d.group_index("lid"));
  EXPECT_NEAR(-st.displacement_m[2], F / k, 1e-4 * F / k);
  EXPECT_NEAR(st.force_N[2], F, 1e-4 * F);  // the bead pushes the lid up with its load
  EXPECT_NEAR(st.velocity_m_s[2], 0, 1e-6);
}

// One bead between a floor rising at u (a dilating sample, seen from the
// platen) and a servo lid. A proportional servo must move at u, so it lags
// by exactly e = u / G; integral action removes that lag.
double servo_lag_N(double integral_time_s) {
  Scene s;
  s.threads = 1;
  s.gravity_m_s2 = {0, 0, 0};
  s.particles.positions_m = {{0, 0, 1e-3}};
  s.particles.radius_m = {1e-3};
  s.contact.restitution = 0.3;
  s.wall_contact = s.contact;
  Wall floor;
  floor.normal = {0, 0, 1};
  floor.group = "floor";
  Wall lid;
  lid.point_m = {0, 0, 2e-3};
  lid.normal = {0, 0, -1};
  lid.group = "lid";
  s.walls = {floor, lid};
  WallGroup fg;
  fg.name = "floor";
  fg.mode = GroupMode::Velocity;
  fg.velocity_m_s = {0, 0, 1e-3};
  WallGroup lg;
  lg.name = "lid";
  lg.mode = GroupMode::Servo;
  lg.servo_axis = {0, 0, -1};
  lg.servo_target_force_N = 1.0;
  lg.servo_gain_m_s_N = 0.01;
  lg.servo_max_speed_m_s = 1.0;
  lg.servo_integral_time_s = integral_time_s;
  s.groups = {fg, lg};
  s.domain.min_m = {-0.01, -0.01, -0.01};
  s.domain.max_m = {0.01, 0.01, 0.05};
  Engine e(s);
  e.step(static_cast<std::int64_t>(0.05 / e.info().dt_s));
  return e.group_state(e.group_index("lid")).force_N[2] - 1.0;  // pushed back harder than asked
}

TEST(DemEngine, ProportionalServoLagsByRateOverGainAndIntegralActionRemovesIt) {
  const double u = 1e-3, gain = 0.01;
  EXPECT_NEAR(servo_lag_N(0.0), u / gain, 0.01 * u / gain);  // 0.1 N
  EXPECT_LT(std::abs(servo_lag_N(0.002)), 1e-3 * u / gain);
}

// Checkpoints are stored under names with a layout version: a checkpoint of
// an older layout, or with a field missing or of the wrong length, is a
// one-line error naming the field; the order the datasets were written in
// does not matter.
class DemCheckpoint : public ::testing::Test {
 protected:
  static Scene chained() {
    Scene s = box_scene(64, 1);
    s.chains.chain_length = 4;  // consecutive lattice beads, 2.4 mm apart
    return s;
  }
  void SetUp() override {
    Engine e(chained());
    e.step(300);
    auto f = core::H5File::create(tmp_ / "c.h5");
    e.save_state(f, "/checkpoint");
  }
  std::string error_loading(const std::string& path) {
    Engine e(chained());
    auto f = core::H5File::open(path);
    try {
      e.load_state(f, "/checkpoint");
    } catch (const InputError& err) {
      return err.what();
    }
    return "";
  }
  test::TempDir tmp_;
};

TEST_F(DemCheckpoint, OlderLayoutIsAOneLineErrorNamingTheVersion) {
  {
    auto f = core::H5File::open(tmp_ / "c.h5", true);
    f.set_attr("/checkpoint", "layout_version", std::int64_t{1});
  }
  const std::string msg = error_loading(tmp_ / "c.h5");
  EXPECT_NE(msg.find("layout version 1"), std::string::npos) << msg;
  EXPECT_NE(msg.find("without --resume"), std::string::npos) << msg;
  EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
}

TEST_F(DemCheckpoint, MissingOrResizedFieldIsAnErrorNamingTheField) {
  {
    auto f = core::H5File::open(tmp_ / "c.h5", true);
    f.remove("/checkpoint/beads/vz_m_s");
  }
  std::string msg = error_loading(tmp_ / "c.h5");
  EXPECT_NE(msg.find("'/checkpoint/beads/vz_m_s' is missing"), std::string::npos) << msg;
  {
    auto f = core::H5File::open(tmp_ / "c.h5", true);
    f.write("/checkpoint/beads/vz_m_s", std::vector<double>(63, 0.0));
    f.remove("/checkpoint/groups/servo_axis");
    f.write("/checkpoint/groups/servo_axis", std::vector<double>(2, 0.0));
  }
  msg = error_loading(tmp_ / "c.h5");
  EXPECT_NE(msg.find("'/checkpoint/beads/vz_m_s' holds 63 values where this scene needs 64"),
            std::string::npos)
      << msg;
}

// A scene whose bending stop or step changed since the checkpoint (the
// direct shear test derives k_theta from sigma_n) must not continue it.
TEST_F(DemCheckpoint, ACheckpointOfOtherSpringsIsAOneLineErrorNamingTheField) {
  Scene stiffer = chained();
  stiffer.links.k_theta_Nm_rad *= 2;  // sets no step here: only the stop's own field tells
  Engine e(stiffer);
  ASSERT_EQ(e.info().dt_s, Engine(chained()).info().dt_s);
  std::string msg;
  try {
    e.load_state(core::H5File::open(tmp_ / "c.h5"), "/checkpoint");
  } catch (const InputError& err) {
    msg = err.what();
  }
  EXPECT_NE(msg.find("state/k_theta_Nm_rad"), std::string::npos) << msg;
  EXPECT_NE(msg.find("without --resume"), std::string::npos) << msg;
  EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  Scene other_step = chained();
  other_step.time.dt_safety *= 0.5;
  Engine d(other_step);
  msg.clear();
  try {
    d.load_state(core::H5File::open(tmp_ / "c.h5"), "/checkpoint");
  } catch (const InputError& err) {
    msg = err.what();
  }
  EXPECT_NE(msg.find("state/dt_s"), std::string::npos) << msg;
}

TEST_F(DemCheckpoint, FieldsWrittenInAnotherOrderRestartBitForBit) {
  // Copy every dataset into a new checkpoint in reverse order of names.
  const std::string src = tmp_ / "c.h5", dst = tmp_ / "reversed.h5";
  {
    auto in = core::H5File::open(src);
    auto out = core::H5File::create(dst);
    out.create_group("/checkpoint");
    out.set_attr("/checkpoint", "layout_version", in.attr_int("/checkpoint", "layout_version"));
    std::vector<std::string> groups = in.list("/checkpoint");
    std::reverse(groups.begin(), groups.end());
    for (const auto& g : groups) {
      auto names = in.list("/checkpoint/" + g);
      std::reverse(names.begin(), names.end());
      for (const auto& n : names) {
        const std::string p = "/checkpoint/" + g + "/" + n;
        // Integer fields keep their type: try each reader the layout uses.
        if (n == "offsets" ||
            (g == "state" && (n == "step" || n == "rebuilds" || n == "beads" || n == "threads")))
          out.write(p, in.read_int64(p));
        else if (n == "active" || n == "near_wall")
          out.write(p, in.read_uint8(p));
        else if (g == "links" || g == "bends" || n == "j" || n == "wall_slots" || n == "id" ||
                 n == "chain_id" || n == "chain_index" || n == "link_previous" || n == "link_next")
          out.write(p, in.read_int32(p));
        else
          out.write(p, in.read_double(p));
      }
    }
  }
  Engine straight(chained()), resumed(chained());
  straight.step(300);
  {
    auto f = core::H5File::open(dst);
    resumed.load_state(f, "/checkpoint");
  }
  straight.step(200);
  resumed.step(200);
  for (std::size_t i = 0; i < straight.size(); ++i) {
    EXPECT_EQ(straight.position(i), resumed.position(i)) << i;
    EXPECT_EQ(straight.angular_velocity(i), resumed.angular_velocity(i)) << i;
  }
  EXPECT_EQ(straight.links().size(), 48u);
}

Scene small_run_scene() {
  Scene s = box_scene(200, 2);
  s.time.steps = 3000;
  s.output.series_every = 100;
  s.output.snapshot_every = 1000;
  s.output.checkpoint_every = 700;
  s.chains.chain_length = 0;
  return s;
}

TEST(DemRun, SidecarShowsBeadsAndWallsAtEverySnapshotWhereTheGroupsHaveMoved) {
  test::TempDir tmp;
  Scene s = small_run_scene();
  s.output.checkpoint_every = 0;
  s.time.steps = 2000;
  Wall belt;  // a rectangle well above the beads, moving along +x
  belt.type = WallType::Rect;
  belt.point_m = {0.01, 0.01, 0.05};
  belt.normal = {0, 0, -1};
  belt.half_u_m = {0.004, 0, 0};
  belt.half_v_m = {0, 0.003, 0};
  belt.group = "belt";
  s.walls.push_back(belt);
  WallGroup g;
  g.name = "belt";
  g.mode = GroupMode::Velocity;
  g.velocity_m_s = {0.01, 0, 0};
  s.groups = {g};
  RunOptions o;
  o.progress = false;
  o.output_path = tmp / "walls.h5";
  run_scene(s, to_json(s), o);
  auto f = core::H5File::open(o.output_path);
  const auto snaps = f.list("/snapshots");
  ASSERT_EQ(snaps.size(), 3u);  // steps 0, 1000, 2000
  const std::string last = "/snapshots/" + snaps.back();
  const std::size_t walls = s.walls.size();  // 5 planes + the belt
  EXPECT_EQ(f.dims(last + "/walls/points"), (std::vector<std::size_t>{4 * walls, 3}));
  EXPECT_EQ(f.dims(last + "/walls/quads"), (std::vector<std::size_t>{walls, 2 * 2}));
  const auto p0 = f.read_double("/snapshots/" + snaps.front() + "/walls/points");
  const auto p1 = f.read_double(last + "/walls/points");
  const double shift = 0.01 * f.attr_double(last, "time_s");
  const std::size_t k = 3 * 4 * (walls - 1);  // first corner of the belt
  EXPECT_NEAR(p0[k], 0.01 - 0.004, 1e-12);
  EXPECT_NEAR(p0[k + 1], 0.01 - 0.003, 1e-12);
  EXPECT_NEAR(p1[k] - p0[k], shift, 1e-9);
  EXPECT_NEAR(p1[k + 2], 0.05, 1e-12);
  EXPECT_EQ(f.read_int32(last + "/walls/group").back(), f.read_int32(last + "/walls/group").front() + 1);
  // The floor (plane z = 0) is drawn at z = 0 under the beads.
  const auto floor = 3 * 4 * 4;  // wall 4: the plane with normal +z
  for (int c = 0; c < 4; ++c) EXPECT_NEAR(p1[floor + 3 * c + 2], 0.0, 1e-12);
  const std::string xmf = test::slurp(tmp / "walls.xmf");
  EXPECT_NE(xmf.find("TopologyType=\"Quadrilateral\""), std::string::npos);
  EXPECT_NE(xmf.find("walls.h5:" + last + "/walls/points"), std::string::npos);
  const std::string why = test::h5py_unavailable();
  if (!why.empty()) GTEST_SKIP() << why;
  const auto c = test::check_xdmf({tmp / "walls.xmf"});
  EXPECT_EQ(c.exit_code, 0) << c.out << c.err;
  EXPECT_NE(c.out.find("6 grids"), std::string::npos) << c.out;  // 3 bead + 3 wall snapshots
}

TEST(DemRun, KilledRunResumesFromItsCheckpointBitForBit) {
  test::TempDir tmp;
  const Scene s = small_run_scene();
  const core::Json cfg = to_json(s);
  RunOptions o;
  o.progress = false;
  o.output_path = tmp / "full.h5";
  run_scene(s, cfg, o);

  RunOptions k = o;
  k.output_path = tmp / "killed.h5";
  k.stop_after_step = 1900;  // after the checkpoint at 1400, mid-interval
  auto part = run_scene(s, cfg, k);
  EXPECT_TRUE(part.stopped_early);
  EXPECT_FALSE(test::exists(k.output_path));
  EXPECT_TRUE(test::exists(k.output_path + ".ckpt"));
  k.stop_after_step = -1;
  k.resume = true;
  auto rest = run_scene(s, cfg, k);
  EXPECT_TRUE(rest.resumed);
  EXPECT_EQ(rest.resumed_from_step, 1400);
  EXPECT_FALSE(test::exists(k.output_path + ".ckpt"));

  auto a = core::H5File::open(o.output_path);
  auto b = core::H5File::open(k.output_path);
  EXPECT_EQ(a.read_double("/series/table"), b.read_double("/series/table"));
  EXPECT_EQ(a.list("/snapshots"), b.list("/snapshots"));
  for (const auto& snap : a.list("/snapshots")) {
    for (const char* d : {"position", "velocity", "angular_velocity", "rotation"})
      EXPECT_EQ(a.read_double("/snapshots/" + snap + "/" + d), b.read_double("/snapshots/" + snap + "/" + d))
          << snap << "/" << d;
    EXPECT_EQ(a.read_double("/snapshots/" + snap + "/contacts/tangential_force"),
              b.read_double("/snapshots/" + snap + "/contacts/tangential_force"));
  }
}

TEST(DemRun, OutputHoldsSeriesSnapshotsContactsAndAnXdmfSidecar) {
  test::TempDir tmp;
  Scene s = small_run_scene();
  s.output.checkpoint_every = 0;
  s.time.steps = 4000;
  s.output.series_every = 400;
  s.output.snapshot_every = 4000;
  s.chains.lists = {{0, 1}};  // beads 0 and 1 are 2.4 mm apart: linkable
  s.links.k_link_N_m = 1e5;   // keeps dt (and so the settling at step 4000) as without the link
  RunOptions o;
  o.progress = false;
  o.output_path = tmp / "run.h5";
  run_scene(s, to_json(s), o);
  auto f = core::H5File::open(o.output_path);
  f.require_schema("shearlab.dem", 2);
  const auto cols = f.read_strings("/series/columns");
  std::vector<std::size_t> dims;
  const auto table = f.read_double("/series/table", &dims);
  ASSERT_EQ(dims.size(), 2u);
  EXPECT_EQ(dims[0], 11u);  // steps 0, 400, ..., 4000
  EXPECT_EQ(dims[1], cols.size());
  EXPECT_EQ(cols[1], "time_s");
  const auto snaps = f.list("/snapshots");
  ASSERT_EQ(snaps.size(), 2u);  // 0 and 4000
  const std::string g = "/snapshots/" + snaps[1];
  EXPECT_EQ(f.dims(g + "/position"), (std::vector<std::size_t>{200, 3}));
  const auto kind = f.read_uint8(g + "/contacts/kind");
  EXPECT_GT(kind.size(), 30u);
  EXPECT_EQ(std::count(kind.begin(), kind.end(), 1), 1);  // the one link
  EXPECT_GT(std::count(kind.begin(), kind.end(), 2), 5);  // wall contacts
  EXPECT_EQ(f.read_int32(g + "/chain_id")[1], 0);
  EXPECT_EQ(f.read_int32(g + "/chain_index")[1], 1);
  EXPECT_EQ(f.read_int32(g + "/chain_id")[2], -1);
  const std::string xmf = test::slurp(tmp / "run.xmf");
  EXPECT_NE(xmf.find("Polyvertex"), std::string::npos);
  EXPECT_NE(xmf.find("run.h5:" + g + "/position"), std::string::npos);
  EXPECT_NE(xmf.find("chain_index"), std::string::npos);
}

TEST(DemCli, RunWritesTheOutputAndRefusesToOverwriteWithoutForce) {
  test::TempDir tmp;
  Scene s = box_scene(64, 1);
  s.time.steps = 200;
  std::ofstream(tmp / "scene.json") << to_json(s).dump(2);
  auto r = test::run_cli("dem run " + (tmp / "scene.json") + " -o " + (tmp / "out.h5") +
                         " --set time.steps=300 --threads 1");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("steps/s"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("t = "), std::string::npos) << r.err;
  auto f = core::H5File::open(tmp / "out.h5");
  EXPECT_EQ(f.list("/snapshots").size(), 1u);
  EXPECT_NE(f.attr_string("/", "config_json").find("\"steps\":300"), std::string::npos);
  r = test::run_cli("dem run " + (tmp / "scene.json") + " -o " + (tmp / "out.h5"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--force"), std::string::npos) << r.err;
  r = test::run_cli("dem check " + (tmp / "scene.json") + " --set contact.mu=1");
  EXPECT_EQ(r.exit_code, 2);
  r = test::run_cli("dem check " + (tmp / "scene.json") + " --set contact.kn_N_m=-1");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("dem.contact.kn_N_m = -1"), std::string::npos) << r.err;
  r = test::run_cli("dem check " + (tmp / "scene.json"));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("64 beads"), std::string::npos) << r.out;
}

TEST(DemCli, ProcessKilledMidRunResumesToTheSameResult) {
  test::TempDir tmp;
  Scene s = small_run_scene();
  s.threads = 1;
  std::ofstream(tmp / "scene.json") << to_json(s).dump(2);
  const std::string scene = tmp / "scene.json";
  auto r = test::run_cli("dem run " + scene + " -o " + (tmp / "a.h5") + " -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = test::run_cli("dem run " + scene + " -o " + (tmp / "b.h5") + " -q --stop-after-step 2500");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_FALSE(test::exists(tmp / "b.h5"));
  r = test::run_cli("dem run " + scene + " -o " + (tmp / "b.h5") + " -q --resume");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto a = core::H5File::open(tmp / "a.h5");
  auto b = core::H5File::open(tmp / "b.h5");
  const auto last = a.list("/snapshots").back();
  EXPECT_EQ(a.read_double("/snapshots/" + last + "/position"),
            b.read_double("/snapshots/" + last + "/position"));
  // a resume with another configuration is refused
  r = test::run_cli("dem run " + scene + " -o " + (tmp / "c.h5") + " -q --stop-after-step 800");
  r = test::run_cli("dem run " + scene + " -o " + (tmp / "c.h5") + " -q --resume --set contact.mu_s=0.2");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("different configuration"), std::string::npos) << r.err;
}

TEST(DemCli, RunKilledBySigkillAtAnyMomentResumesToTheSameResult) {
  // A real SIGKILL at an arbitrary moment (before, during or after a
  // checkpoint); whatever it hits, --resume must end with the uninterrupted result.
  test::TempDir tmp;
  Scene s = box_scene(1000, 1);
  s.time.steps = 20000;
  s.output.series_every = 500;
  s.output.snapshot_every = 10000;
  s.output.checkpoint_every = 1000;
  std::ofstream(tmp / "scene.json") << to_json(s).dump(2);
  const std::string scene = tmp / "scene.json";
  auto r = test::run_cli("dem run " + scene + " -o " + (tmp / "a.h5") + " -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  int resumed = 0;
  for (const char* at : {"0.3", "0.8"}) {
    const std::string out = tmp / (std::string("k") + at + ".h5");
    r = test::run_cli("dem run " + scene + " -o " + out + " -q & pid=$!; sleep " + at +
                      "; kill -9 $pid; wait $pid");
    if (!test::exists(out)) {  // (on a very fast machine the run may have finished)
      ++resumed;
      r = test::run_cli("dem run " + scene + " -o " + out + " -q --resume");
      ASSERT_EQ(r.exit_code, 0) << r.err;
    }
    auto a = core::H5File::open(tmp / "a.h5");
    auto b = core::H5File::open(out);
    EXPECT_EQ(a.read_double("/series/table"), b.read_double("/series/table")) << "killed at " << at << " s";
    const auto last = a.list("/snapshots").back();
    EXPECT_EQ(a.read_double("/snapshots/" + last + "/position"),
              b.read_double("/snapshots/" + last + "/position"));
  }
  EXPECT_GE(resumed, 1);  // at least the early kill hit a running simulation
}

}  // namespace
}  // namespace shearlab::dem
