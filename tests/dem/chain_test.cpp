// Chain links: hanging-chain tensions, stretch beyond the gap, the free range,
// bending resistance beyond theta_max.
#include <gtest/gtest.h>

#include <cmath>

#include "shearlab/dem/engine.hpp"

namespace shearlab::dem {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kR = 1e-3;
const double kMass = 8500.0 * 4.0 / 3.0 * kPi * kR * kR * kR;

// A vertical chain of n beads hanging from bead 0 (fixed), spaced at the end
// of the free range.
Scene hanging_chain(int n, double g, double k_link) {
  Scene s;
  s.threads = 1;
  s.gravity_m_s2 = {0, 0, -g};
  s.links.k_link_N_m = k_link;
  s.local_damping = 0.3;  // settle quickly; no force at rest
  const double spacing = 2 * kR + s.links.gap_max_m;
  for (int k = 0; k < n; ++k) s.particles.positions_m.push_back({0, 0, -k * spacing});
  s.particles.radius_m = {kR};
  s.particles.fixed = {0};
  s.chains.chain_length = n;
  return s;
}

TEST(DemChain, HangingChainLinksCarryTheWeightBelowThem) {
  const int n = 6;
  Engine e(hanging_chain(n, 9.81, 1e6));
  e.step(40000);
  const auto links = e.links();
  ASSERT_EQ(links.size(), static_cast<std::size_t>(n - 1));
  for (int k = 0; k < n - 1; ++k) {
    // link k joins beads k and k+1 and holds the n-1-k beads below it
    const double expect = -(n - 1 - k) * kMass * 9.81;  // tensile: negative
    EXPECT_EQ(links[k].a, k);
    EXPECT_NEAR(links[k].force_N, expect, 1e-3 * std::abs(expect)) << "link " << k;
  }
  EXPECT_EQ(e.frictional_contact_count(), 0u);  // linked neighbours are never frictional contacts
}

TEST(DemChain, PulledChainStretchesBeyondTheGapOnlyByForceOverStiffness) {
  const int n = 4;
  const double g = 981.0, k = 2e4;  // 100 g: a measurable stretch
  Engine e(hanging_chain(n, g, k));
  e.step(60000);
  const auto links = e.links();
  for (int q = 0; q < n - 1; ++q) {
    const double F = (n - 1 - q) * kMass * g;
    const double stretch = links[q].distance_m - (2 * kR + 1e-3);
    EXPECT_NEAR(stretch, F / k, 2e-3 * F / k) << "link " << q;
  }
}

TEST(DemChain, LinkIsFreeBetweenTouchingAndTheGap) {
  Scene s;
  s.threads = 1;
  s.gravity_m_s2 = {0, 0, 0};
  s.particles.positions_m = {{0, 0, 0}, {2 * kR + 0.2e-3, 0, 0}};
  s.particles.radius_m = {kR};
  s.particles.velocities_m_s = {{-0.01, 0, 0}, {0.01, 0, 0}};  // separating
  s.chains.lists = {{0, 1}};
  Engine e(s);
  const double dt = e.info().dt_s;
  // free flight until the distance reaches d + gap: 0.8 mm at 0.02 m/s = 40 ms
  e.step(static_cast<std::int64_t>(0.03 / dt));
  EXPECT_DOUBLE_EQ(e.velocity(1)[0], 0.01);
  EXPECT_EQ(e.links()[0].force_N, 0.0);
  e.step(static_cast<std::int64_t>(0.03 / dt));
  // now caught by the link: moving back together, never beyond d + gap + small stretch
  EXPECT_LT(e.velocity(1)[0], 0.0);
  const double d = e.links()[0].distance_m;
  EXPECT_LT(d, 2 * kR + 1e-3 + 1e-5);
  EXPECT_GT(d, 2 * kR);
}

TEST(DemChain, TouchingLinkedBeadsPushAsALinkNotAFrictionalContact) {
  Scene s;
  s.threads = 1;
  s.gravity_m_s2 = {0, 0, -9.81};
  s.particles.positions_m = {{0, 0, 0}, {0, 0, 2 * kR - 1e-7}};
  s.particles.radius_m = {kR};
  s.particles.fixed = {0};
  s.local_damping = 0.3;
  s.chains.lists = {{0, 1}};
  Engine e(s);
  e.step(20000);
  const auto l = e.links();
  ASSERT_EQ(l.size(), 1u);
  EXPECT_NEAR(l[0].force_N, kMass * 9.81, 1e-4 * kMass * 9.81);  // compressive: positive
  EXPECT_NEAR(2 * kR - l[0].distance_m, kMass * 9.81 / s.contact.kn_N_m, 1e-3 * kMass * 9.81 / 1e5);
  EXPECT_EQ(e.frictional_contact_count(), 0u);
  auto c = e.contacts();
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].kind, ContactKind::Link);
}

// Three beads bent by 60 degrees in the free range of the links.
Scene bent_triplet(double k_theta) {
  Scene s;
  s.threads = 1;
  s.gravity_m_s2 = {0, 0, 0};
  const double L = 2 * kR + 0.5e-3;
  const double th = 60.0 * kPi / 180.0;
  s.particles.positions_m = {{-L, 0, 0}, {0, 0, 0}, {L * std::cos(th), L * std::sin(th), 0}};
  s.particles.radius_m = {kR};
  s.chains.lists = {{0, 1, 2}};
  s.links.theta_max_deg = 40.0;
  s.links.k_theta_Nm_rad = k_theta;
  s.local_damping = 0.5;
  return s;
}

TEST(DemChain, BendingBeyondThetaMaxIsResistedByTheAngularSpring) {
  const double k = 1e-4;
  Engine e(bent_triplet(k));
  // Initial three-body force on an end bead: k (theta - theta_max) / L, normal to its bond.
  const double L = 2 * kR + 0.5e-3;
  const auto f0 = e.force(0);
  const double fmag = std::sqrt(f0[0] * f0[0] + f0[1] * f0[1] + f0[2] * f0[2]);
  EXPECT_NEAR(fmag, k * (20.0 * kPi / 180.0) / L, 1e-9 * fmag);
  EXPECT_NEAR(f0[0], 0.0, 1e-12);  // perpendicular to the bond (along x)
  const auto f1 = e.force(1), f2 = e.force(2);
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(f0[a] + f1[a] + f2[a], 0.0, 1e-12);  // no net force
  e.step(20000);
  EXPECT_LT(e.snapshot().bend_angle_deg[1], 40.0);  // pushed back into the free range
}

TEST(DemChain, LoadedBendSettlesWhereTheAngularSpringBalancesTheLoad) {
  // Beads 0 and 1 clamped along x; gravity (along -y) bends bead 2 down.
  // Equilibrium: k_theta (theta - theta_max) / L = m g cos(theta).
  Scene s;
  s.threads = 1;
  const double g = 9810.0, L = 2 * kR + 1e-3, k = 4e-6;
  s.gravity_m_s2 = {0, -g, 0};
  const double th0 = 45.0 * kPi / 180.0;
  s.particles.positions_m = {{-L, 0, 0}, {0, 0, 0}, {L * std::cos(th0), -L * std::sin(th0), 0}};
  s.particles.radius_m = {kR};
  s.particles.fixed = {0, 1};
  s.chains.lists = {{0, 1, 2}};
  s.links.k_theta_Nm_rad = k;
  s.local_damping = 0.5;
  Engine e(s);
  e.step(100000);
  const double th_max = 40.0 * kPi / 180.0;
  // solve k (t - t_max) = m g L' cos(t) by bisection, L' = the stretched link
  const double Lnow = e.links()[1].distance_m;
  double lo = th_max, hi = kPi / 2;
  for (int it = 0; it < 100; ++it) {
    const double mid = 0.5 * (lo + hi);
    (k * (mid - th_max) - kMass * g * Lnow * std::cos(mid) < 0 ? lo : hi) = mid;
  }
  EXPECT_NEAR(e.snapshot().bend_angle_deg[1], lo * 180.0 / kPi, 0.05);
  EXPECT_GT(lo * 180.0 / kPi, 45.0);  // the load really bends it past theta_max
}

// The stop's moment k (theta - theta_max) + c dtheta/dt, c = 2 zeta sqrt(k m
// l^2 / 6): bead 2 of the 60-degree triplet moving normal to its bond at w
// bends it at dtheta/dt = w / L; the force on bead 2 is the moment over L.
double stop_force_on_end_bead(double w, double zeta) {
  const double k = 1e-3, th = 60.0 * kPi / 180.0;
  Scene s = bent_triplet(k);
  s.local_damping = 0;  // the force as the law gives it
  s.links.bend_damping_ratio = zeta;
  s.particles.velocities_m_s = {{0, 0, 0}, {0, 0, 0}, {-w * std::sin(th), w * std::cos(th), 0}};
  Engine e(s);
  const auto f = e.force(2);
  return std::sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
}

TEST(DemChain, BendingStopDashpotAddsItsClosedFormMoment) {
  const double k = 1e-3, L = 2 * kR + 0.5e-3, zeta = 0.5, w = 0.02;
  const double c = 2 * zeta * std::sqrt(k * kMass * (2 * kR) * (2 * kR) / 6.0);
  const double elastic = k * (20.0 * kPi / 180.0);
  EXPECT_NEAR(stop_force_on_end_bead(0.0, zeta), elastic / L, 1e-9 * elastic / L);
  EXPECT_NEAR(stop_force_on_end_bead(w, zeta), (elastic + c * w / L) / L, 1e-9 * elastic / L);
  EXPECT_NEAR(stop_force_on_end_bead(w, 0.0), elastic / L, 1e-9 * elastic / L);
  // Opening fast, the dashpot would outweigh the spring: a stop never pulls.
  EXPECT_EQ(stop_force_on_end_bead(-500 * w, zeta), 0.0);
}

TEST(DemChain, DefaultBendingStopHoldsThetaMaxUnderALoadOfOneHundredKilopascalsOnABead) {
  // Beads 0 and 1 clamped; bead 2 pulled normal to its bond by about the
  // mean contact force of a bead at 100 kPa (sigma d^2 = 0.4 N; 0.3 N, the largest load the gravity key
  // allows) bends the default stop (k_theta = 0.35 N m/rad) by F L / k_theta beyond theta_max.
  Scene s;
  s.threads = 1;
  const double F = 0.3, L = 2 * kR + 1e-3, th0 = 41.0 * kPi / 180.0;
  const double g = F / kMass;  // the load as a uniform field on bead 2 only: beads 0, 1 are fixed
  s.gravity_m_s2 = {0, -g, 0};
  s.particles.positions_m = {{-L, 0, 0}, {0, 0, 0}, {L * std::cos(th0), -L * std::sin(th0), 0}};
  s.particles.radius_m = {kR};
  s.particles.fixed = {0, 1};
  s.chains.lists = {{0, 1, 2}};
  s.local_damping = 0.3;
  Engine e(s);
  EXPECT_EQ(e.scene().links.k_theta_Nm_rad, 0.35);
  e.step(50000);
  // k (t - t_max) = F L' cos(t), L' the stretched link
  const double k = 0.35, th_max = 40.0 * kPi / 180.0, Lnow = e.links()[1].distance_m;
  double lo = th_max, hi = kPi / 2;
  for (int it = 0; it < 100; ++it) {
    const double mid = 0.5 * (lo + hi);
    (k * (mid - th_max) - F * Lnow * std::cos(mid) < 0 ? lo : hi) = mid;
  }
  const double got = e.snapshot().bend_angle_deg[1];
  EXPECT_NEAR(got, lo * 180.0 / kPi, 0.01);
  EXPECT_LT(got, 40.0 + 1.0);  // within a degree of the limit
  const auto st = e.bend_statistics();
  EXPECT_EQ(st.bends, 1u);
  EXPECT_EQ(st.fraction_beyond, 1.0);
  EXPECT_EQ(st.fraction_beyond_2deg, 0.0);
  EXPECT_NEAR(st.max_deg, got, 1e-9);
}

TEST(DemChain, ChainsHittingTheBendingStopConserveEnergyWithoutDamping) {
  // Four 6-bead chains, zig-zag at 36 degrees, tumbling in free space with
  // every dashpot off, so their bends swing onto the stop and back: its
  // forces derive from its energy, so the total is conserved to the
  // integrator's error.
  Scene s;
  s.threads = 1;
  s.gravity_m_s2 = {0, 0, 0};
  s.time.dt_safety = 0.01;  // error per stop contact ~ (omega dt)^2
  s.contact.restitution = 1.0;
  s.contact.mu_s = 0.0;
  s.contact.tangential_damping_ratio = 0.0;
  s.links.link_damping_ratio = 0.0;
  s.links.bend_damping_ratio = 0.0;
  const double L = 2 * kR + 0.5e-3, half = 18.0 * kPi / 180.0;
  for (int c = 0; c < 4; ++c) {
    std::vector<std::int64_t> list;
    for (int k = 0; k < 6; ++k) {
      list.push_back(static_cast<std::int64_t>(s.particles.positions_m.size()));
      s.particles.positions_m.push_back({k * L * std::cos(half), (k % 2) * L * std::sin(half), c * 0.01});
      s.particles.velocities_m_s.push_back(
          {0.3 * std::sin(1.7 * k + c), 0.3 * std::cos(2.3 * k + c), 0.2 * std::sin(0.9 * k + 2 * c)});
    }
    s.chains.lists.push_back(list);
  }
  s.particles.radius_m = {kR};
  Engine e(s);
  EXPECT_EQ(e.bend_statistics().fraction_beyond, 0.0);  // all free at the start
  const double e0 = e.energies().total();
  double worst = 0, on_stop = 0;
  for (int k = 0; k < 200; ++k) {
    e.step(1000);
    worst = std::max(worst, std::abs(e.energies().total() - e0));
    on_stop = std::max(on_stop, e.bend_statistics().fraction_beyond);
  }
  EXPECT_GT(on_stop, 0.1);  // the bends really reach the stop
  EXPECT_LT(worst, 1e-4 * e0);
}

TEST(DemChain, BendingBelowThetaMaxIsFree) {
  Engine e(bent_triplet(0.0));
  e.step(20000);
  EXPECT_NEAR(e.snapshot().bend_angle_deg[1], 60.0, 1e-9);
  Scene s = bent_triplet(1e-4);
  s.links.theta_max_deg = 70.0;
  Engine e2(s);
  e2.step(20000);
  EXPECT_NEAR(e2.snapshot().bend_angle_deg[1], 60.0, 1e-9);
}

}  // namespace
}  // namespace shearlab::dem
