// Normalised horizontal velocity profiles over the sample's height, from any
// displacement sequence (PIV of the lab's images, PIV of DEM renders, the
// DEM's own truth), and the sigmoid that the paper fits to them (Fig. 4):
//
//   vx / v_shear (y) = lo + (hi - lo) / (1 + exp(-(y - centre) / width))
//
// y in image rows (px, down); the lower half moves, so vx / v_shear runs
// from ~0 at the top (held half) to ~1 at the bottom.
#pragma once

#include <cmath>
#include <cstddef>
#include <vector>

#include "shearlab/core/piv_file.hpp"

namespace shearlab::compare {

struct ProfileOptions {
  /// Middle part of the width that is averaged, as a fraction of the grid's
  /// columns, (0, 1] (the paper: the middle third).
  double column_fraction = 1.0 / 3.0;
  /// A row needs at least this many valid vectors over the pairs and
  /// columns, >= 1.
  std::size_t min_vectors = 3;
};

struct VelocityProfile {
  std::vector<double> y_px;     ///< grid rows (image rows, down)
  std::vector<double> vx_norm;  ///< mean vx / v_shear (NaN where too few vectors)
  std::vector<double> std;      ///< standard deviation of the vectors averaged
  std::vector<std::size_t> count;
  std::size_t pairs = 0;
};

/// The mean of u (px per pair) over the middle columns and the given pairs,
/// converted with the calibration (mm_per_px, frame_interval_s,
/// shear_speed_mm_per_s: all needed, else ConfigError naming the missing one)
/// to vx / v_shear. Pairs must share the header's grid.
VelocityProfile velocity_profile(const core::PivHeader& header, const std::vector<core::PivPair>& pairs,
                                 const std::vector<std::size_t>& use, const ProfileOptions& o = {});

struct SigmoidFit {
  double lo = 0, hi = 1, centre_px = 0, width_px = 1;
  double rmse = 0;  ///< over the rows fitted
  std::size_t rows = 0;
  bool ok = false;  ///< converged with at least 5 rows
};

/// Least-squares fit of the sigmoid to the finite rows (Levenberg-Marquardt
/// from the profile's own steepest point).
SigmoidFit fit_sigmoid(const std::vector<double>& y, const std::vector<double>& v);

/// The sigmoid's value at y.
double sigmoid(const SigmoidFit& f, double y);

/// Its 10-90 % width, 2 ln 9 w, in the unit of y.
inline double sigmoid_width_10_90(const SigmoidFit& f) { return 2.0 * std::log(9.0) * f.width_px; }

}  // namespace shearlab::compare
