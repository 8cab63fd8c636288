// dem analyze's measures on hand-built networks with closed-form answers
// (Love-Weber stress of one contact, one link, one bend, a compressed
// lattice; rotations of a rigidly rotated sample; Z_nc and the adjacent link
// force; persistence; packing) and on a settled column from the engine,
// whose whole-column stress equals the lid's plus the weight's.
#include "shearlab/dem/analyze.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "shearlab/core/error.hpp"

namespace shearlab::dem {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kR = 1e-3;

State beads(const std::vector<Vec3>& p) {
  State s;
  s.name = "hand";
  s.position_m = p;
  s.rotation_rad.assign(p.size(), {0, 0, 0});
  s.radius_m.assign(p.size(), kR);
  s.chain_id.assign(p.size(), -1);
  s.chain_index.assign(p.size(), -1);
  return s;
}

Region box(double x0, double x1, double y0, double y1, double z0, double z1) {
  Region r;
  r.x_min_m = x0;
  r.x_max_m = x1;
  r.y_min_m = y0;
  r.y_max_m = y1;
  r.z_min_m = z0;
  r.z_max_m = z1;
  return r;
}

TEST(DemAnalyze, OneLoadedContactGivesTheLoveWeberStressFTimesBranchOverVolume) {
  const double l = 1.99e-3, F = 0.7, T = 0.2;
  State s = beads({{0, 0, 0}, {0, 0, l}});
  // force on a (the lower bead) points away from b: compression; a
  // tangential part along x
  s.frictional.push_back({0, 1, {T, 0, -F}, {0, 0, -l}});
  const Region r = box(-2e-3, 2e-3, -2e-3, 2e-3, -2e-3, 4e-3);
  const RevStress st = region_stress(s, bead_moments(s), r);
  const double V = r.volume_m3();
  EXPECT_NEAR(st.part[0][8], F * l / V, 1e-12 * F * l / V);   // zz, compression positive
  EXPECT_NEAR(st.part[0][2], -T * l / V, 1e-12 * F * l / V);  // xz = f_x r_z
  for (int k : {0, 1, 3, 4, 5, 6, 7}) EXPECT_EQ(st.part[0][k], 0.0) << k;
  for (int q = 1; q < kStressParts; ++q)
    for (double v : st.part[q]) EXPECT_EQ(v, 0.0);
  EXPECT_EQ(st.beads, 2u);
  // half of it in a volume holding only one of the two beads
  const RevStress half = region_stress(s, bead_moments(s), box(-2e-3, 2e-3, -2e-3, 2e-3, -2e-3, 1e-3));
  EXPECT_NEAR(half.part[0][8] * (4e-3 * 4e-3 * 3e-3), 0.5 * F * l, 1e-12);
}

TEST(DemAnalyze, OneStretchedLinkGivesATensileStressInTheLinkPartOnly) {
  const double l = 2.2e-3, T = 1.5;
  State s = beads({{l, 0, 0}, {0, 0, 0}});
  s.chain_id = {0, 0};
  s.chain_index = {1, 0};
  s.links.push_back({0, 1, -T, {l, 0, 0}});  // tensile: force on a = -T along +x, towards b
  const Region r = box(-2e-3, 4e-3, -1e-3, 1e-3, -1e-3, 1e-3);
  const RevStress st = region_stress(s, bead_moments(s), r);
  EXPECT_NEAR(st.part[1][0], -T * l / r.volume_m3(), 1e-12 * T * l / r.volume_m3());
  for (int k = 1; k < 9; ++k) EXPECT_EQ(st.part[1][k], 0.0);
  for (double v : st.part[0]) EXPECT_EQ(v, 0.0);
  const LinkStatistics ls = link_statistics(s);
  EXPECT_EQ(ls.tensile, 1u);
  EXPECT_DOUBLE_EQ(ls.mean_tensile_N, T);
  EXPECT_DOUBLE_EQ(ls.mean_N, -T);
  EXPECT_DOUBLE_EQ(ls.tensile_fraction, 1.0);
}

TEST(DemAnalyze, LinkForceHistogramIsANormalisedDensityOverPlusMinusTheLargestForce) {
  State s = beads({{0, 0, 0}, {2e-3, 0, 0}, {4e-3, 0, 0}, {6e-3, 0, 0}, {8e-3, 0, 0}});
  const double f[4] = {-1.0, -0.4, 0.3, 0.9};
  for (int k = 0; k < 4; ++k) s.links.push_back({k + 1, k, f[k], {2e-3, 0, 0}});
  const Histogram h = link_force_histogram(s, nullptr, 4);
  ASSERT_EQ(h.count.size(), 4u);
  EXPECT_DOUBLE_EQ(h.lo.front(), -1.0);
  EXPECT_DOUBLE_EQ(h.hi.back(), 1.0);
  EXPECT_EQ(h.count, (std::vector<std::size_t>{1, 1, 1, 1}));
  double integral = 0;
  for (std::size_t k = 0; k < 4; ++k) integral += h.pdf[k] * (h.hi[k] - h.lo[k]);
  EXPECT_NEAR(integral, 1.0, 1e-12);
  // a region holding the first two links only
  const Region first_two = box(-1e-3, 3.5e-3, -1e-3, 1e-3, -1e-3, 1e-3);
  const Histogram r = link_force_histogram(s, &first_two, 2);
  EXPECT_EQ(r.count, (std::vector<std::size_t>{2, 0}));  // -1 and -0.4
  EXPECT_DOUBLE_EQ(r.lo.front(), -1.0);
  EXPECT_TRUE(link_force_histogram(beads({{0, 0, 0}}), nullptr, 4).count.empty());  // no links
}

TEST(DemAnalyze, ABendsThreeBodyForcesGiveSumOfFTimesXSplitInThirds) {
  const double l = 2e-3, h = 0.5e-3, F = 0.3;
  State s = beads({{-l, 0, h}, {0, 0, 0}, {l, 0, h}});
  BendRecord b;
  b.a = 0;
  b.b = 1;
  b.c = 2;
  b.force_a_N = {-F, 0, 0};
  b.force_c_N = {F, 0, 0};
  b.force_b_N = {0, 0, 0};
  s.bends.push_back(b);
  const BeadMoments w = bead_moments(s);
  // sum f_i (x) x_i: xx = 2 F l, the rest 0 (no torque: the forces balance)
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(w.w[i][2][0], 2 * F * l / 3, 1e-15);
    for (int k = 1; k < 9; ++k) EXPECT_NEAR(w.w[i][2][k], 0.0, 1e-18);
  }
}

TEST(DemAnalyze, UniformlyCompressedLatticeGivesTheImposedStressInEveryRev) {
  // simple cubic lattice of spacing a, every bond pushing with F: sigma =
  // F / a^2 on the diagonal, 0 off it
  const int n = 7;
  const double a = 1.98e-3, F = 0.9;
  std::vector<Vec3> p;
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) p.push_back({i * a, j * a, k * a});
  State s = beads(p);
  auto id = [&](int i, int j, int k) { return static_cast<std::int64_t>((k * n + j) * n + i); };
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const int d[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
        for (const auto& e : d) {
          const int i2 = i + e[0], j2 = j + e[1], k2 = k + e[2];
          if (i2 >= n || j2 >= n || k2 >= n) continue;
          // a = the farther bead, b the nearer: branch a - b = +a e
          const Vec3 br{e[0] * a, e[1] * a, e[2] * a};
          s.frictional.push_back({id(i2, j2, k2), id(i, j, k), {e[0] * F, e[1] * F, e[2] * F}, br});
        }
      }
  // interior beads 1..5 (full bonds), REV planes between lattice planes
  Region r = box(0.5 * a, 5.5 * a, 0.5 * a, 5.5 * a, 0.5 * a, 5.5 * a);
  const BeadMoments w = bead_moments(s);
  const auto revs = rev_stresses(s, w, r, 2 * a, a);
  ASSERT_EQ(revs.size(), 4u);
  const double sigma = F / (a * a);
  for (const auto& v : revs) {
    EXPECT_EQ(v.beads, 2u * 5 * 5);
    for (int k = 0; k < 9; ++k) EXPECT_NEAR(v.total[k], (k % 4 == 0) ? sigma : 0.0, 1e-9 * sigma) << k;
  }
  EXPECT_NEAR(revs.front().along, 0.2, 1e-12);
  r.initiation_at_x_min = false;  // L/L0 from the other end: the same REVs in reverse
  const auto back = rev_stresses(s, w, r, 2 * a, a);
  EXPECT_NEAR(back.front().along, 0.2, 1e-12);
  EXPECT_NEAR(back.front().x_lo_m, revs.back().x_lo_m, 1e-15);
}

TEST(DemAnalyze, RigidlyRotatedSampleGivesEqualRotationsAndASymmetricProfile) {
  std::vector<Vec3> p;
  for (int i = 0; i < 20; ++i)
    for (int k = 0; k < 3; ++k) p.push_back({(i + 0.5) * 1e-3, 0.5e-3, k * 1e-3});
  State ref = beads(p), s = beads(p);
  for (auto& r : s.rotation_rad) r = {0, 0.3, 0};
  const Region r = box(0, 20e-3, 0, 1e-3, -1e-3, 3e-3);
  const AlongProfile pr = along_profile(s, r, 5, &ref);
  for (std::size_t k = 0; k < 5; ++k) {
    EXPECT_EQ(pr.beads[k], 12u);
    EXPECT_NEAR(pr.rotation_rad[k], 0.3, 1e-15);
    EXPECT_NEAR(pr.rotation_y_rad[k], 0.3, 1e-15);
  }
  const RotationSymmetry sym = rotation_symmetry(s, r, &ref);
  EXPECT_NEAR(sym.centroid, 0.5, 1e-12);
  EXPECT_NEAR(sym.asymmetry, 0.0, 1e-12);
  EXPECT_NEAR(sym.mean_rad, 0.3, 1e-15);
  // rotations concentrated at the initiation end
  for (std::size_t i = 0; i < p.size(); ++i) s.rotation_rad[i] = {0, p[i][0] < 5e-3 ? 1.0 : 0.0, 0};
  const RotationSymmetry one = rotation_symmetry(s, r, &ref);
  EXPECT_NEAR(one.asymmetry, 1.0, 1e-12);
  EXPECT_NEAR(one.centroid, 0.125, 1e-12);
}

TEST(DemAnalyze, ZncCountsFrictionalContactsAndAdjacentLinkForceSumsTheLinks) {
  // chain 0-1-2, bead 1 touching free beads 3 and 4
  State s = beads({{0, 0, 0}, {2e-3, 0, 0}, {4e-3, 0, 0}, {2e-3, 2e-3, 0}, {2e-3, -2e-3, 0}});
  s.chain_id = {0, 0, 0, -1, -1};
  s.chain_index = {0, 1, 2, -1, -1};
  s.links = {{1, 0, -0.4, {2e-3, 0, 0}}, {2, 1, 0.1, {2e-3, 0, 0}}};
  s.frictional = {{3, 1, {0, 0.2, 0}, {0, 2e-3, 0}}, {4, 1, {0, -0.2, 0}, {0, -2e-3, 0}}};
  const auto z = non_covalent_coordination(s);
  EXPECT_EQ(z, (std::vector<int>{0, 2, 0, 1, 1}));
  const auto f = adjacent_link_force(s);
  EXPECT_DOUBLE_EQ(f[1], -0.3);
  EXPECT_DOUBLE_EQ(f[0], -0.4);
  EXPECT_DOUBLE_EQ(f[3], 0.0);
  const ZncRelation rel = znc_relation(s);  // chain beads only
  ASSERT_EQ(rel.z_nc, (std::vector<int>{0, 2}));
  EXPECT_EQ(rel.beads, (std::vector<std::size_t>{2, 1}));
  EXPECT_DOUBLE_EQ(rel.mean_N[0], -0.15);
  EXPECT_DOUBLE_EQ(rel.mean_N[1], -0.3);
}

TEST(DemAnalyze, PersistenceOfFreelyRotatingChainsIsMinusBondOverLogCosTheta) {
  // chains with a fixed bend angle theta and random dihedrals: <t_i . t_i+s>
  // = cos(theta)^s, l_p = -l_b / ln cos(theta)
  const double theta = 30.0 * kPi / 180.0, lb = 2e-3;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> phi(0, 2 * kPi);
  std::vector<Vec3> p;
  std::vector<std::int32_t> cid, cix;
  for (int c = 0; c < 400; ++c) {
    Vec3 x{0, 0, 0.1 * c}, t{1, 0, 0}, u{0, 1, 0};
    for (int k = 0; k < 12; ++k) {
      p.push_back(x);
      cid.push_back(c);
      cix.push_back(k);
      for (int d = 0; d < 3; ++d) x[d] += lb * t[d];
      // rotate t by theta about a random axis normal to it
      const Vec3 w{t[1] * u[2] - t[2] * u[1], t[2] * u[0] - t[0] * u[2], t[0] * u[1] - t[1] * u[0]};
      const double ph = phi(rng);
      Vec3 nrm;
      for (int d = 0; d < 3; ++d) nrm[d] = std::cos(ph) * u[d] + std::sin(ph) * w[d];
      Vec3 t2;
      for (int d = 0; d < 3; ++d) t2[d] = std::cos(theta) * t[d] + std::sin(theta) * nrm[d];
      for (int d = 0; d < 3; ++d) u[d] = -std::sin(theta) * t[d] + std::cos(theta) * nrm[d];
      t = t2;
    }
  }
  State s = beads(p);
  s.chain_id = cid;
  s.chain_index = cix;
  const Persistence pe = persistence(s);
  EXPECT_NEAR(pe.bond_length_m, lb, 1e-12);
  EXPECT_NEAR(pe.correlation[1], std::cos(theta), 1e-9);  // one bend: exact
  const double expected = -lb / std::log(std::cos(theta));
  EXPECT_NEAR(pe.length_m, expected, 0.05 * expected);
  // straight chains: no decay
  State straight = beads({{0, 0, 0}, {2e-3, 0, 0}, {4e-3, 0, 0}, {6e-3, 0, 0}});
  straight.chain_id = {0, 0, 0, 0};
  straight.chain_index = {0, 1, 2, 3};
  EXPECT_TRUE(std::isinf(persistence(straight).length_m));
  EXPECT_TRUE(std::isnan(persistence(beads({{0, 0, 0}})).length_m));  // no chains
}

TEST(DemAnalyze, PackingFractionCountsTheSpheresVolumeInsideTheSlab) {
  const Region r = box(0, 4e-3, 0, 4e-3, 0, 4e-3);
  const double v = 4.0 / 3.0 * kPi * kR * kR * kR;
  EXPECT_NEAR(packing_fraction(beads({{2e-3, 2e-3, 2e-3}}), r), v / r.volume_m3(), 1e-12);
  EXPECT_NEAR(packing_fraction(beads({{2e-3, 2e-3, 4e-3}}), r), 0.5 * v / r.volume_m3(),
              1e-12);                                                // cut in half
  EXPECT_EQ(packing_fraction(beads({{5e-3, 2e-3, 2e-3}}), r), 0.0);  // centre outside in x
}

TEST(DemAnalyze, VelocityProfileOfATanhBandGivesItsClosedFormWidths) {
  // v = (1 - tanh((z - z0) / w)) / 2: -dv/dz = sech^2 / (2 w), the width at
  // level p is 2 w acosh(1 / sqrt(p))
  const double w = 3e-3, z0 = 20e-3, dd = 1e-4;
  std::vector<Vec3> p0, p1;
  for (int i = 0; i < 30; ++i)
    for (int k = 0; k < 400; ++k) {
      const double x = (i + 0.5) * 1e-3, z = (k + 0.5) * 0.1e-3;
      p0.push_back({x, 0, z});
      p1.push_back({x + dd * 0.5 * (1 - std::tanh((z - z0) / w)), 0, z});
    }
  State a = beads(p0), b = beads(p1);
  a.shear_displacement_m = 0.01;
  b.shear_displacement_m = 0.01 + dd;
  const Region r = box(0, 30e-3, 0, 1e-3, 17e-3, 23e-3);
  const std::vector<double> levels = {0.3, 0.5, 0.7, 0.9};
  const VelocityProfile v = velocity_profile(a, b, r, 0.5e-3, levels);
  ASSERT_EQ(v.width_m.size(), 4u);
  for (std::size_t k = 0; k < 4; ++k) {
    const double expected = 2 * w * std::acosh(1 / std::sqrt(levels[k]));
    EXPECT_NEAR(v.width_m[k], expected, 0.3e-3)
        << levels[k];  // the bin (0.5 mm) limits it: measured <= 0.25 mm
  }
  EXPECT_NEAR(v.max_gradient_1_m, 1 / (2 * w), 0.02 / (2 * w));
  EXPECT_NEAR(v.v.front(), 1.0, 1e-3);  // moving with the lower half at the bottom
  EXPECT_NEAR(v.v.back(), 0.0, 1e-3);
  // no shear between the states: no profile, NaN widths
  const VelocityProfile none = velocity_profile(a, a, r, 0.5e-3, levels);
  EXPECT_TRUE(std::isnan(none.width_m[0]));
}

TEST(DemAnalyze, BadContactIndicesAndBadRevSizesAreOneLineErrors) {
  State s = beads({{0, 0, 0}});
  s.frictional.push_back({0, 5, {0, 0, 1}, {0, 0, 1e-3}});
  EXPECT_THROW(bead_moments(s), InputError);
  const State t = beads({{0, 0, 0}});
  EXPECT_THROW(rev_stresses(t, bead_moments(t), box(0, 1, 0, 1, 0, 1), 0.0, 1e-3), ConfigError);
  AnalyzeOptions o;
  o.initiation = "left";
  EXPECT_THROW(o.validate(), ConfigError);
}

// A settled column under a servo lid in a periodic box: the volume-averaged
// Love-Weber stress of the whole column equals the lid's stress plus the
// weight term sum(m g z) / (A H) (the virial theorem in static equilibrium).
TEST(DemAnalyze, SettledColumnsStressEqualsTheLidStressPlusTheWeightTerm) {
  const double Lx = 8.4e-3, H0 = 14e-3, lid_force = 0.5;
  Scene sc;
  sc.threads = 1;
  sc.local_damping = 0.3;
  sc.domain.min_m = {0, 0, 0};
  sc.domain.max_m = {Lx, Lx, 0.03};
  sc.domain.periodic_x = sc.domain.periodic_y = true;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> jit(-0.05e-3, 0.05e-3);
  for (int k = 0; k < 6; ++k)
    for (int j = 0; j < 4; ++j)
      for (int i = 0; i < 4; ++i)
        sc.particles.positions_m.push_back({(i + 0.5) * 2.1e-3 + jit(rng), (j + 0.5) * 2.1e-3 + jit(rng),
                                            kR + k * 2.3e-3 + std::abs(jit(rng))});
  sc.particles.radius_m.assign(sc.particles.positions_m.size(), kR);
  Wall floor;
  floor.point_m = {0, 0, 0};
  floor.normal = {0, 0, 1};
  Wall lid;
  lid.point_m = {0, 0, H0};
  lid.normal = {0, 0, -1};
  lid.group = "lid";
  sc.walls = {floor, lid};
  WallGroup g;
  g.name = "lid";
  g.mode = GroupMode::Servo;
  g.servo_axis = {0, 0, -1};
  g.servo_target_force_N = lid_force;
  g.servo_gain_m_s_N = 0.02;
  g.servo_max_speed_m_s = 0.05;
  sc.groups = {g};
  Engine e(sc);
  e.step(150000);
  const State s = capture_state(e);
  const int lg = e.group_index("lid");
  const double H = H0 + e.group_state(lg).displacement_m[2];
  const double lid_stress = e.group_state(lg).force_N[2] / (Lx * Lx);  // the beads push the lid up
  ASSERT_NEAR(lid_stress * Lx * Lx, lid_force, 0.02 * lid_force);      // the servo holds its force
  double weight_moment = 0;
  for (std::size_t i = 0; i < s.size(); ++i)
    weight_moment += 4.0 / 3.0 * kPi * kR * kR * kR * 8500.0 * 9.81 * s.position_m[i][2];
  const Region r = box(0, Lx, 0, Lx, 0, H);
  const RevStress st = region_stress(s, bead_moments(s), r);
  EXPECT_EQ(st.beads, s.size());
  const double expected = lid_stress + weight_moment / (Lx * Lx * H);
  EXPECT_NEAR(st.total[8], expected, 0.002 * expected);         // measured 0.04 %
  EXPECT_GT(weight_moment / (Lx * Lx * H), 0.02 * lid_stress);  // the weight term matters at this bound
  EXPECT_EQ(st.part[1][8], 0.0);                                // no links, no bends
  EXPECT_EQ(st.part[2][8], 0.0);
}

}  // namespace
}  // namespace shearlab::dem
