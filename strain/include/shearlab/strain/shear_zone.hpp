// Shear zones (paper, "Suppression of Shear Localization"): the vertical
// gradient of the horizontal velocity |dVx/dy|, time-averaged over a
// steady-state window, and the regions where it reaches given fractions of
// its maximum; the zone width per column and its mean.
//
// Threshold for level p (options.shear_zone.threshold):
//   fraction_of_max (default): |dVx/dy| >= p * max     (figure caption)
//   within_of_max:             |dVx/dy| >= (1 - p) * max (literal text)
// For u = U/2 (1 + tanh((y - y0)/w)) the gradient is U/(2w) sech^2, so the
// fraction_of_max region of level p is |y - y0| <= w acosh(1/sqrt(p)): width
// 2 w acosh(1/sqrt(p)) (tests/strain checks this).
//
// Width of a column: the extent of the contiguous run of nodes above the
// threshold that contains the column's maximum, with both ends placed by
// linear interpolation between the last node above and the first node below
// (the end node itself where the run meets the field edge or a NaN; such
// columns are counted in `truncated`). A column whose maximum is below the
// threshold has width 0; a column without data has NaN. The band's angle comes
// from a line through the column maxima, and mean_width_normal = mean_width
// cos(angle) is the width across a straight inclined band.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "shearlab/core/piv_file.hpp"
#include "shearlab/strain/options.hpp"
#include "shearlab/strain/strain.hpp"

namespace shearlab::strain {

/// One threshold level.
struct ZoneLevel {
  double level = 0;                ///< p as given
  double threshold = 0;            ///< |dVx/dy| limit actually applied
  std::vector<std::uint8_t> mask;  ///< ny * nx, 1 inside the region
  std::vector<double> width;       ///< per column, length unit of the grid
  std::vector<double> centre;      ///< per column: y of the column maximum
  double mean_width = 0;           ///< mean over columns with data (grid unit)
  /// mean_width x cos(band_angle): the width normal to a straight band whose
  /// columns cut it obliquely (equal to mean_width for a level band).
  double mean_width_normal = 0;
  std::size_t truncated = 0;  ///< columns whose run meets an edge/NaN
};

struct ShearZones {
  std::vector<double> abs_gradient;  ///< |dVx/dy| per node (NaN where none)
  double max_gradient = 0;           ///< its maximum
  /// The band's orientation: the angle (deg, image axes, + = descending to
  /// the right) of the straight line fitted through the columns' maxima,
  /// weighted by them, over the columns whose maximum reaches half the
  /// map's (an outlier pass drops columns more than 2 grid spacings off).
  /// 0 when fewer than 3 columns qualify. The widths are measured along
  /// columns; for a straight band the normal width is cos(angle) times that.
  double band_angle_deg = 0;
  std::vector<ZoneLevel> levels;
};

/// Zones of a gradient map on grid (x, y) per the options.
ShearZones shear_zones(const std::vector<double>& x, const std::vector<double>& y,
                       const std::vector<double>& dvxdy, const ShearZoneOptions& o);

/// The time-averaged result of a sequence.
struct SequenceResult {
  std::vector<double> x, y;  ///< grid (input length unit)
  // Per pair (all pairs of the file, in index order).
  std::vector<std::int64_t> frame_a, frame_b;
  std::vector<double> time_mid_s;       ///< NaN without frame_interval_s
  std::vector<double> gamma_mid;        ///< cumulative shear strain at the pair's midpoint
  std::vector<double> gamma_increment;  ///< measured (or nominal) shear strain of the pair
  std::vector<std::uint8_t> in_window;
  std::size_t pairs_in_window = 0;
  // Time averages over the window (node-wise over the pairs where valid).
  std::vector<double> dvxdy;  ///< mean of du/dy / dt (1/s, or 1/frame without dt)
  std::string dvxdy_unit;
  StrainField mean;  ///< mean exx, eyy, exy, du/dx..., recomputed derived maps
  ShearZones zones;
  StrainSummary summary;  ///< of the last pair
};

/// Called once per pair with its strain (to write it out as it comes).
using PairSink = void (*)(void* user, std::size_t index, const core::PivPair& pair, const StrainField& s);

/// Strain of every pair and the time-averaged shear-zone analysis over the
/// window. Throws ConfigError / InputError for a window outside the sequence,
/// a time window without frame interval, or an empty sequence.
SequenceResult analyze_sequence(const std::vector<core::PivPair>& pairs, const core::Calibration& calibration,
                                const StrainOptions& options, PairSink sink = nullptr, void* user = nullptr,
                                bool progress = false);

}  // namespace shearlab::strain
