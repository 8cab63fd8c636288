// Incremental Green-Lagrange strain of one displacement field.
//
// Conventions (image axes, as everywhere in shearlab): x = column to the
// right, y = row DOWNWARD. The field's positions are the reference (frame A)
// positions X and u, v the displacement to frame B, so the gradient is
// Lagrangian: F = I + grad u with grad u = [[du/dx, du/dy], [dv/dx, dv/dy]].
//
//   Green-Lagrange  E = 1/2 (F^T F - I)
//     Exx = du/dx + 1/2 (du/dx^2 + dv/dx^2)
//     Eyy = dv/dy + 1/2 (du/dy^2 + dv/dy^2)
//     Exy = 1/2 (du/dy + dv/dx) + 1/2 (du/dx du/dy + dv/dx dv/dy)
//
// A rigid rotation gives E = 0 exactly; the simple shear u = gamma y, v = 0
// (the lower part of the image moves to the right when gamma > 0) gives
// Exx = 0, Exy = gamma / 2, Eyy = gamma^2 / 2.
//
// Angles are in degrees from +x towards +y (on screen: clockwise, since y
// points down), reduced modulo 180 to [0, 180). Principal strains e1 >= e2;
// theta1 is the direction of e1. Zero-extension lines (ZELs) are the two
// directions n with n^T E n = 0; in the principal frame they sit at +-alpha
// from the major axis with tan^2 alpha = -e1 / e2, so they exist only where
// e1 > 0 > e2: zel1 = theta1 + alpha, zel2 = theta1 - alpha (mod 180), NaN
// where e1 <= noise_floor or e2 >= -noise_floor.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "shearlab/core/field.hpp"
#include "shearlab/strain/options.hpp"

namespace shearlab::strain {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Displacement gradient at a node: du/dx, du/dy, dv/dx, dv/dy.
struct Gradient {
  double ux = 0, uy = 0, vx = 0, vy = 0;
};

/// Symmetric 2-D strain tensor (tensor shear Exy, not engineering).
struct Tensor2 {
  double xx = 0, yy = 0, xy = 0;
};

struct Principal {
  double e1 = 0, e2 = 0;  ///< e1 >= e2
  double theta1_deg = 0;  ///< direction of e1 in [0, 180)
};

struct ZelPair {
  double zel1_deg = kNaN, zel2_deg = kNaN;  ///< theta1 + alpha, theta1 - alpha
};

/// E = 1/2 (F^T F - I), F = I + grad u (see the header comment).
Tensor2 green_lagrange(const Gradient& g);
/// Eigenvalues and the major direction (theta1 = 1/2 atan2(2 Exy, Exx - Eyy)).
Principal principal(const Tensor2& e);
/// The two ZEL directions, NaN unless e1 > noise_floor and e2 < -noise_floor.
ZelPair zero_extension_lines(const Tensor2& e, double noise_floor);
/// Rigid rotation of F in degrees from +x towards +y:
/// atan2(F21 - F12, F11 + F22), exact for F = R(theta).
double rotation_deg(const Gradient& g);
/// Area change det F - 1 (> 0 dilation): the finite volumetric strain in 2-D.
double volumetric_strain(const Gradient& g);
/// Normal strain n^T E n along the direction at angle_deg.
double normal_strain(const Tensor2& e, double angle_deg);
/// Reduces an angle to [0, 180).
double wrap180(double angle_deg);
/// Of the two ZELs, the one whose material line rotates least,
/// |t^T (grad u) n| with t perpendicular to n: in simple shear that is the
/// shear plane itself (the slip line), the other ZEL rotates with the shear.
/// NaN if neither exists.
double dominant_zel_deg(const ZelPair& z, const Gradient& g);

/// The per-node products of compute(); all arrays have ny * nx entries in
/// the field's row-major order; NaN where the strain is not defined.
struct StrainField {
  std::vector<double> x, y;  ///< the input grid, unchanged in size
  std::string length_unit;   ///< unit of x, y
  std::vector<double> dudx, dudy, dvdx, dvdy;
  std::vector<double> exx, eyy, exy;       ///< Green-Lagrange
  std::vector<double> e1, e2, theta1_deg;  ///< principal strains, major direction
  std::vector<double> zel1_deg, zel2_deg;  ///< local ZELs (NaN where none)
  std::vector<double> volumetric;          ///< det F - 1
  std::vector<double> max_shear;           ///< e1 - e2 (engineering)
  std::vector<double> rotation_deg;        ///< rigid rotation of F
  /// Dominant ZEL: the ZEL of the strain and gradient averaged over the
  /// zel window (NaN where none), and the engineering shear strain along it
  /// 2 t^T E n (its "magnitude").
  std::vector<double> dominant_zel_deg, dominant_zel_shear;
  std::vector<std::uint8_t> valid;  ///< 1 where the gradient is defined

  std::size_t nx() const { return x.size(); }
  std::size_t ny() const { return y.size(); }
  std::size_t size() const { return x.size() * y.size(); }
};

/// What compute() did, for the log and the output files.
struct StrainSummary {
  int fit_radius_x = 0, fit_radius_y = 0;  ///< plane-fit half-sizes used, nodes
  int zel_radius_x = 0, zel_radius_y = 0;  ///< dominant-ZEL half-sizes used, nodes
  bool calibrated = false;                 ///< mm_per_px known
  std::size_t nodes = 0, valid_in = 0, valid_out = 0;
  std::size_t zel_nodes = 0;  ///< nodes with a (local) ZEL pair
};

/// Node neighbourhood sizes derived from the options and the grid spacing.
struct Radii {
  int fit_x = 1, fit_y = 1, zel_x = 2, zel_y = 2;
};
/// mm_per_unit: the calibration actually in force (0 = none). Throws
/// ConfigError if a size in bead diameters is asked for without one.
Radii neighbourhood_radii(const core::VectorField& field, const StrainOptions& o, double mm_per_unit);

/// Gradient of u and v at every node (NaN where undefined); used by compute()
/// and the benchmarks. Plane fit or central differences per the options.
void displacement_gradient(const core::VectorField& field, const GradientOptions& o, int rx, int ry,
                           std::vector<double>& dudx, std::vector<double>& dudy, std::vector<double>& dvdx,
                           std::vector<double>& dvdy);

/// Mean of values over a (2 rx + 1) x (2 ry + 1) box of nodes (clipped at the
/// edges), counting only finite entries; NaN where the box has none.
std::vector<double> box_mean(const std::vector<double>& values, std::size_t nx, std::size_t ny, int rx,
                             int ry);

/// Box means of several channels at once over the nodes where every channel
/// is finite (the dominant-ZEL average of derive_maps).
std::vector<std::vector<double>> box_means(const std::vector<const std::vector<double>*>& channels,
                                           std::size_t nx, std::size_t ny, int rx, int ry);

/// Recomputes the derived maps (principal strains, ZELs, dominant ZEL,
/// volumetric, max shear, rotation) of s from its exx, eyy, exy and gradient
/// arrays (used for time averages).
void derive_maps(StrainField& s, const StrainOptions& options, int zel_rx, int zel_ry);

/// Strain of one field. mm_per_unit is the calibration in force (0 = none;
/// callers pass options.calibration.mm_per_px or the PIV file's). Throws
/// InputError if the field is empty, irregular or has no valid vector.
StrainField compute(const core::VectorField& field, const StrainOptions& options, double mm_per_unit,
                    StrainSummary* summary = nullptr);

}  // namespace shearlab::strain
