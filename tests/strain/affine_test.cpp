// Affine fields: the Green-Lagrange strain, principal strains and ZELs must be
// exact to rounding at every node, edges included, for both gradient methods;
// holes and NaN vectors must not spread.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>

#include "field_util.hpp"
#include "shearlab/core/error.hpp"
#include "shearlab/strain/strain.hpp"

using namespace shearlab;
using shearlab::test::affine_field;

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kTol = 1e-12;

// Truth from Eigen, independent of the module's closed forms.
struct Truth {
  double exx, eyy, exy, e1, e2, theta1_deg;
};
Truth truth(double a, double b, double c, double d) {
  Eigen::Matrix2d F;
  F << 1 + a, b, c, 1 + d;
  const Eigen::Matrix2d E = 0.5 * (F.transpose() * F - Eigen::Matrix2d::Identity());
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(E);
  Truth t{E(0, 0), E(1, 1), E(0, 1), es.eigenvalues()(1), es.eigenvalues()(0), 0};
  const Eigen::Vector2d n1 = es.eigenvectors().col(1);
  t.theta1_deg = std::fmod(std::atan2(n1(1), n1(0)) * 180 / kPi + 360.0, 180.0);
  return t;
}

// Angular distance modulo 180 degrees.
double angle_diff(double a, double b) {
  double d = std::fmod(std::abs(a - b), 180.0);
  return std::min(d, 180.0 - d);
}

strain::StrainOptions options(strain::GradientMethod m) {
  strain::StrainOptions o;
  o.gradient.method = m;
  return o;
}

void expect_uniform(const core::VectorField& f, double a, double b, double c, double d,
                    strain::GradientMethod method) {
  const Truth t = truth(a, b, c, d);
  const auto s = strain::compute(f, options(method), 0.0);
  ASSERT_EQ(s.size(), f.size()) << "the field must not shrink";
  for (std::size_t k = 0; k < s.size(); ++k) {
    ASSERT_EQ(s.valid[k], 1) << "node " << k;
    EXPECT_NEAR(s.dudx[k], a, kTol);
    EXPECT_NEAR(s.dudy[k], b, kTol);
    EXPECT_NEAR(s.dvdx[k], c, kTol);
    EXPECT_NEAR(s.dvdy[k], d, kTol);
    EXPECT_NEAR(s.exx[k], t.exx, kTol);
    EXPECT_NEAR(s.eyy[k], t.eyy, kTol);
    EXPECT_NEAR(s.exy[k], t.exy, kTol);
    EXPECT_NEAR(s.e1[k], t.e1, kTol);
    EXPECT_NEAR(s.e2[k], t.e2, kTol);
    EXPECT_GE(s.e1[k], s.e2[k]);
    EXPECT_LT(angle_diff(s.theta1_deg[k], t.theta1_deg), 1e-9);
    EXPECT_GE(s.theta1_deg[k], 0.0);
    EXPECT_LT(s.theta1_deg[k], 180.0);
    EXPECT_NEAR(s.volumetric[k], (1 + a) * (1 + d) - b * c - 1, kTol);
    EXPECT_NEAR(s.max_shear[k], t.e1 - t.e2, kTol);
  }
}

void expect_zels(const core::VectorField& f, double a, double b, double c, double d) {
  const Truth t = truth(a, b, c, d);
  ASSERT_GT(t.e1, 0);
  ASSERT_LT(t.e2, 0);
  // tan^2 phi = -e1 / e2 around the major axis.
  const double alpha = std::atan(std::sqrt(-t.e1 / t.e2)) * 180 / kPi;
  const auto s = strain::compute(f, options(strain::GradientMethod::PlaneFit), 0.0);
  const strain::Tensor2 E{t.exx, t.eyy, t.exy};
  for (std::size_t k = 0; k < s.size(); ++k) {
    ASSERT_TRUE(std::isfinite(s.zel1_deg[k]) && std::isfinite(s.zel2_deg[k]));
    EXPECT_LT(angle_diff(s.zel1_deg[k], t.theta1_deg + alpha), 1e-9);
    EXPECT_LT(angle_diff(s.zel2_deg[k], t.theta1_deg - alpha), 1e-9);
    EXPECT_NEAR(strain::normal_strain(E, s.zel1_deg[k]), 0.0, kTol);
    EXPECT_NEAR(strain::normal_strain(E, s.zel2_deg[k]), 0.0, kTol);
  }
}
}  // namespace

TEST(StrainAffine, SimpleShearGivesEyyHalfGammaSquaredAndZelAlongTheShearPlane) {
  const double g = 0.2;  // u = gamma y: lower rows (larger y) move right
  const auto f = affine_field(0, g, 0, 0);
  for (auto m : {strain::GradientMethod::PlaneFit, strain::GradientMethod::CentralDifference})
    expect_uniform(f, 0, g, 0, 0, m);
  const auto s = strain::compute(f, options(strain::GradientMethod::PlaneFit), 0.0);
  EXPECT_NEAR(s.eyy[0], g * g / 2, kTol);
  EXPECT_NEAR(s.exy[0], g / 2, kTol);
  EXPECT_NEAR(s.exx[0], 0.0, kTol);
  expect_zels(f, 0, g, 0, 0);
  // ZELs: the shear plane (0 deg) and tan phi = -2 Exy / Eyy = -2 / gamma.
  const double other = 180.0 - std::atan(2.0 / g) * 180 / kPi;
  for (std::size_t k = 0; k < s.size(); ++k) {
    const double z1 = s.zel1_deg[k], z2 = s.zel2_deg[k];
    EXPECT_LT(std::min(angle_diff(z1, 0), angle_diff(z2, 0)), 1e-9);
    EXPECT_LT(std::min(angle_diff(z1, other), angle_diff(z2, other)), 1e-9);
    // The dominant ZEL is the non-rotating one: the shear plane.
    EXPECT_LT(angle_diff(s.dominant_zel_deg[k], 0.0), 1e-9);
    EXPECT_NEAR(s.dominant_zel_shear[k], g, 1e-12);  // engineering shear along it
  }
}

TEST(StrainAffine, PureShearWithDilationIsExactWithZelsFromTheStrainRatio) {
  const double a = 0.05, d = -0.03;  // stretch along x, shorten along y, net dilation
  const auto f = affine_field(a, 0, 0, d);
  for (auto m : {strain::GradientMethod::PlaneFit, strain::GradientMethod::CentralDifference})
    expect_uniform(f, a, 0, 0, d, m);
  expect_zels(f, a, 0, 0, d);
  const auto s = strain::compute(f, options(strain::GradientMethod::PlaneFit), 0.0);
  EXPECT_NEAR(s.e1[5], a + a * a / 2, kTol);
  EXPECT_NEAR(s.e2[5], d + d * d / 2, kTol);
  EXPECT_NEAR(s.theta1_deg[5], 0.0, 1e-9);
  EXPECT_GT(s.volumetric[5], 0.0);
}

TEST(StrainAffine, ShearWithDilationIsExactWithZelsAroundTheMajorAxis) {
  const double a = 0.01, b = 0.15, c = -0.02, d = 0.03;
  const auto f = affine_field(a, b, c, d);
  for (auto m : {strain::GradientMethod::PlaneFit, strain::GradientMethod::CentralDifference})
    expect_uniform(f, a, b, c, d, m);
  expect_zels(f, a, b, c, d);
}

TEST(StrainAffine, RigidRotationOfFiveDegreesHasZeroStrainAndNoZel) {
  const double th = 5.0 * kPi / 180, cs = std::cos(th), sn = std::sin(th);
  // x' = R x, R rotating +x towards +y.
  const auto f = affine_field(cs - 1, -sn, sn, cs - 1);
  const auto s = strain::compute(f, options(strain::GradientMethod::PlaneFit), 0.0);
  for (std::size_t k = 0; k < s.size(); ++k) {
    EXPECT_NEAR(s.exx[k], 0.0, kTol);
    EXPECT_NEAR(s.eyy[k], 0.0, kTol);
    EXPECT_NEAR(s.exy[k], 0.0, kTol);
    EXPECT_NEAR(s.rotation_deg[k], 5.0, 1e-9);
    EXPECT_NEAR(s.volumetric[k], 0.0, kTol);
    EXPECT_TRUE(std::isnan(s.zel1_deg[k]) && std::isnan(s.zel2_deg[k])) << "node " << k;
    EXPECT_TRUE(std::isnan(s.dominant_zel_deg[k]));
  }
}

TEST(StrainAffine, ZelsAreNanBelowTheNoiseFloor) {
  const auto f = affine_field(1e-4, 0, 0, -1e-4);
  auto o = options(strain::GradientMethod::PlaneFit);
  o.zel.noise_floor = 1e-3;
  const auto s = strain::compute(f, o, 0.0);
  for (std::size_t k = 0; k < s.size(); ++k) EXPECT_TRUE(std::isnan(s.zel1_deg[k]));
  o.zel.noise_floor = 1e-5;
  const auto s2 = strain::compute(f, o, 0.0);
  for (std::size_t k = 0; k < s2.size(); ++k) EXPECT_TRUE(std::isfinite(s2.zel1_deg[k]));
  // Uniaxial extension (e2 = 0): no ZEL, never a made-up angle.
  const auto s3 = strain::compute(affine_field(0.02, 0, 0, 0), o, 0.0);
  for (std::size_t k = 0; k < s3.size(); ++k) EXPECT_TRUE(std::isnan(s3.zel1_deg[k]));
}

TEST(StrainAffine, AnglesAreInDegreesFromXTowardsYModulo180) {
  // Extension along the direction 120 deg (from +x towards +y = downward).
  const double phi = 120.0 * kPi / 180, e = 0.02;
  const double c = std::cos(phi), s = std::sin(phi);
  const auto f = affine_field(e * c * c, e * c * s, e * c * s, e * s * s);
  const auto r = strain::compute(f, options(strain::GradientMethod::PlaneFit), 0.0);
  EXPECT_NEAR(r.theta1_deg[0], 120.0, 1e-9);
  EXPECT_NEAR(strain::wrap180(-30.0), 150.0, 1e-12);
  EXPECT_NEAR(strain::wrap180(360.0), 0.0, 1e-12);
}

TEST(StrainHoles, MaskedHolesAndNanVectorsDoNotSpreadNan) {
  const double a = 0.01, b = 0.1, c = 0.0, d = 0.02;
  auto f = affine_field(a, b, c, d, 40, 30, 8.0);
  // A disk of radius 3 nodes masked out, plus scattered NaN vectors.
  auto hole = [&](std::size_t i, std::size_t j) {
    const double di = double(i) - 15.0, dj = double(j) - 20.0;
    return di * di + dj * dj <= 9.0;
  };
  for (std::size_t i = 0; i < f.ny(); ++i)
    for (std::size_t j = 0; j < f.nx(); ++j) {
      const auto k = f.index(i, j);
      if (hole(i, j) || (i * 7 + j * 3) % 37 == 0) {
        f.u[k] = std::nan("");
        f.v[k] = std::nan("");
        f.valid[k] = 0;
      }
    }
  const Truth t = truth(a, b, c, d);
  // Is an invalid node within Chebyshev distance 1 of node k?
  auto next_to_invalid = [&](std::size_t k) {
    const long i = long(k / f.nx()), j = long(k % f.nx());
    for (long a = std::max(0L, i - 1); a <= std::min(long(f.ny()) - 1, i + 1); ++a)
      for (long b = std::max(0L, j - 1); b <= std::min(long(f.nx()) - 1, j + 1); ++b)
        if (!f.valid[f.index(std::size_t(a), std::size_t(b))]) return true;
    return false;
  };
  for (auto m : {strain::GradientMethod::PlaneFit, strain::GradientMethod::CentralDifference}) {
    const auto s = strain::compute(f, options(m), 0.0);
    ASSERT_EQ(s.size(), f.size());
    std::size_t lost = 0;
    for (std::size_t k = 0; k < s.size(); ++k) {
      if (f.valid[k] && m == strain::GradientMethod::CentralDifference && std::isnan(s.exx[k])) {
        // Central differences lose a node only when an axis has no valid
        // neighbour: NaN stays within their 3 x 3 neighbourhood.
        EXPECT_TRUE(next_to_invalid(k)) << "node " << k;
        ++lost;
        continue;
      }
      if (f.valid[k]) {
        // The plane fit uses the remaining valid vectors: nothing is lost.
        ASSERT_TRUE(std::isfinite(s.exx[k])) << "NaN spread to valid node " << k;
        EXPECT_NEAR(s.exx[k], t.exx, kTol);
        EXPECT_NEAR(s.exy[k], t.exy, kTol);
        EXPECT_NEAR(s.eyy[k], t.eyy, kTol);
      } else {
        EXPECT_TRUE(std::isnan(s.exx[k])) << "strain invented at invalid node " << k;
      }
    }
    EXPECT_LT(lost, 10u);
  }
  // Filling: hole nodes within the fit radius of valid data get the exact
  // strain; NaN remains only deep inside the hole.
  auto o = options(strain::GradientMethod::PlaneFit);
  o.gradient.fill_invalid = true;
  const auto s = strain::compute(f, o, 0.0);
  std::size_t filled = 0;
  for (std::size_t i = 0; i < f.ny(); ++i)
    for (std::size_t j = 0; j < f.nx(); ++j) {
      const auto k = f.index(i, j);
      if (std::isnan(s.exx[k])) {
        EXPECT_TRUE(hole(i, j)) << "NaN outside the hole at " << i << "," << j;
      } else {
        EXPECT_NEAR(s.exy[k], t.exy, kTol);
        filled += f.valid[k] ? 0 : 1;
      }
    }
  EXPECT_GT(filled, 20u);
}

TEST(StrainHoles, NeighbourhoodTooEmptyGivesNanNotGarbage) {
  auto f = affine_field(0.01, 0.1, 0, 0, 12, 12, 8.0);
  // Only one valid row: the plane is undetermined in y everywhere.
  for (std::size_t k = 0; k < f.size(); ++k) f.valid[k] = (k / f.nx() == 5) ? 1 : 0;
  const auto s = strain::compute(f, options(strain::GradientMethod::PlaneFit), 0.0);
  for (std::size_t k = 0; k < s.size(); ++k) EXPECT_TRUE(std::isnan(s.exx[k]));
}

TEST(StrainErrors, AllInvalidFieldIsAnInputError) {
  auto f = affine_field(0.01, 0, 0, 0);
  std::fill(f.valid.begin(), f.valid.end(), 0);
  try {
    strain::compute(f, strain::StrainOptions{}, 0.0);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("all 432 vectors are invalid"), std::string::npos) << e.what();
  }
}

TEST(StrainNeighbourhood, BeadDiameterWindowsNeedACalibrationAndConvertToNodes) {
  const auto f = affine_field(0.01, 0, 0, 0);  // spacing 16 px
  strain::StrainOptions o;
  o.gradient.fit_window_bd = 3.0;
  EXPECT_THROW(strain::neighbourhood_radii(f, o, 0.0), ConfigError);
  // 0.1 mm/px, b_d = 2 mm = 20 px: 3 b_d = 60 px, half 30 px = 1.875 nodes -> 2;
  // ZEL window 5 b_d = 100 px, half 50 px -> 3 nodes.
  const auto r = strain::neighbourhood_radii(f, o, 0.1);
  EXPECT_EQ(r.fit_x, 2);
  EXPECT_EQ(r.fit_y, 2);
  EXPECT_EQ(r.zel_x, 3);
  o.gradient.fit_window_bd = 0;
  o.gradient.fit_radius_nodes = 4;
  EXPECT_EQ(strain::neighbourhood_radii(f, o, 0.0).fit_x, 4);
  EXPECT_EQ(strain::neighbourhood_radii(f, o, 0.0).zel_x, 2);  // zel.radius_nodes
}

TEST(StrainNeighbourhood, BoxMeanCountsOnlyFiniteValuesAndClipsAtEdges) {
  std::vector<double> v = {1, 2, 3, 4, std::nan(""), 6, 7, 8, 9};
  const auto m = strain::box_mean(v, 3, 3, 1, 1);
  EXPECT_DOUBLE_EQ(m[0], (1 + 2 + 4) / 3.0);
  EXPECT_DOUBLE_EQ(m[4], (1 + 2 + 3 + 4 + 6 + 7 + 8 + 9) / 8.0);
  // Several channels: only nodes where all are finite count.
  std::vector<double> w = {1, 1, 1, 1, 1, 1, 1, 1, std::nan("")};
  const auto mm = strain::box_means({&v, &w}, 3, 3, 1, 1);
  EXPECT_DOUBLE_EQ(mm[0][4], (1 + 2 + 3 + 4 + 6 + 7 + 8) / 7.0);
  EXPECT_DOUBLE_EQ(mm[1][4], 1.0);
  EXPECT_DOUBLE_EQ(mm[0][8], (6 + 8) / 2.0);  // nodes 5 and 7 of the corner box
  EXPECT_DOUBLE_EQ(mm[1][8], 1.0);
  const auto m0 = strain::box_mean(v, 3, 3, 0, 0);
  EXPECT_TRUE(std::isnan(m0[4]));
  EXPECT_DOUBLE_EQ(m0[8], 9.0);
}
