// Options of `shearlab strain` (strain::compute and strain::analyze_sequence).
//
// Every field has its default in class, with meaning, unit and range; the
// JSON form (`shearlab config --defaults strain`) nests them in the groups
// below, key for key, and unknown keys are errors. validate() checks every
// range before any work starts and names key, value and constraint of
// each violation (strain_fields(), the one table of the keys).
//
// Length units: the input field's positions are in its own unit (px for a
// PIV file; whatever the CSV used). A calibration (calibration.mm_per_px > 0,
// taken from the PIV file when not given here) turns them into mm, and
// calibration.bead_diameter_mm turns mm into bead diameters (b_d), the unit
// in which the paper sizes its neighbourhoods (5 b_d x 5 b_d for the
// dominant zero-extension lines).
#pragma once

#include <string>
#include <vector>

#include "shearlab/core/fields.hpp"

namespace shearlab::strain {

/// How the displacement gradient is estimated at each grid node.
enum class GradientMethod {
  /// Least-squares plane u = a + b (x - x0) + c (y - y0) through the valid
  /// vectors of a (2 rx + 1) x (2 ry + 1) neighbourhood (clipped at the field
  /// edges, i.e. one-sided there). Exact on affine fields; averages noise
  /// over the window at the price of resolution (see docs/strain.md).
  PlaneFit,
  /// Central differences of the two neighbours along each axis, one-sided
  /// where a neighbour is missing or at an edge. Fastest, noisiest.
  CentralDifference,
};

/// How "regions within p of the maximum gradient" are read.
enum class ZoneThreshold {
  /// |dVx/dy| >= p * max: the paper's figure caption ("regions at different
  /// percentages of the maximum vertical gradient"), and the reading that
  /// gives the widths 2 w acosh(1/sqrt(p)) for a tanh band. Larger p gives a
  /// narrower region (90 % = the core).
  FractionOfMax,
  /// |dVx/dy| >= (1 - p) * max: the literal reading of "within p of the
  /// maximum" (within 30 % = at least 70 % of the maximum). Larger p gives a
  /// wider region.
  WithinOfMax,
};

/// Which pairs of a sequence form the steady-state window that is averaged.
enum class WindowMode {
  All,          ///< every pair
  Frames,       ///< range = [first, last] frame index (pair midpoint inside)
  TimeS,        ///< range = [t0, t1] s; needs calibration.frame_interval_s
  ShearStrain,  ///< range = [gamma0, gamma1] of the cumulative shear strain
};

const char* to_string(GradientMethod m);
const char* to_string(ZoneThreshold t);
const char* to_string(WindowMode m);
GradientMethod parse_gradient_method(const std::string& text, const std::string& where);
ZoneThreshold parse_zone_threshold(const std::string& text, const std::string& where);
WindowMode parse_window_mode(const std::string& text, const std::string& where);

struct GradientOptions {
  GradientMethod method = GradientMethod::PlaneFit;
  /// Half-size of the plane-fit neighbourhood in grid nodes: 1 gives a 3 x 3
  /// window. Range [1, 50]. Ignored when fit_window_bd > 0. The default has
  /// the least total error (bias + noise) on narrow bands and on bead images
  /// through PIV; 2 (5 x 5) wins only on wide, noisy bands (docs/strain.md,
  /// "Choosing the fit size").
  int fit_radius_nodes = 1;
  /// Side of the plane-fit window in bead diameters (needs a calibration);
  /// converted to a radius per axis of max(1, round(side / 2 / spacing))
  /// nodes. 0 = use fit_radius_nodes. Range [0, 100].
  double fit_window_bd = 0.0;
  /// A plane fit needs at least this fraction of the full (2 rx + 1)(2 ry + 1)
  /// window valid (and points spanning both axes), else the node is NaN.
  /// Range (0, 1].
  double min_valid_fraction = 0.25;
  /// false: nodes whose own vector is invalid get NaN strain (no strain is
  /// invented where nothing was measured). true: they get the plane fit of
  /// their valid neighbours (fills small holes). Plane fit only.
  bool fill_invalid = false;
};

struct CalibrationOptions {
  /// mm per length unit of the input positions and displacements (mm per px
  /// for PIV). 0 = take it from the PIV file (none for CSV input).
  /// Range [0, 1e6].
  double mm_per_px = 0.0;
  /// Bead diameter b_d in mm (the paper's beads: 2 mm). Range (0, 1e6].
  double bead_diameter_mm = 2.0;
  /// Time between consecutive frames in s. 0 = take it from the PIV file.
  /// Velocities are per s when known, else per frame. Range [0, 1e9].
  double frame_interval_s = 0.0;
};

struct ZelOptions {
  /// Zero-extension lines exist only where e1 > noise_floor and
  /// e2 < -noise_floor (Green-Lagrange strain, dimensionless); elsewhere the
  /// ZEL angles are NaN. Set it to the strain noise of your PIV (bench/strain
  /// measures it against the fit size). Range [0, 1].
  double noise_floor = 1e-6;
  /// Side of the neighbourhood over which the strain is averaged for the
  /// dominant ZEL, in bead diameters (paper: 5 b_d x 5 b_d). Needs a
  /// calibration; without one zel.radius_nodes is used. Range (0, 1000].
  double window_bd = 5.0;
  /// Half-size in nodes of the dominant-ZEL neighbourhood when no calibration
  /// is known (2 = 5 x 5 nodes). Range [0, 500].
  int radius_nodes = 2;
  /// Drawn segment length = draw_scale * |gamma_zel| * window side, where
  /// gamma_zel is the engineering shear strain along the dominant ZEL (i.e.
  /// the relative slip across the window, magnified; the paper magnifies its
  /// ZELs by 6). 0 = automatic: the longest segment spans 90 % of the
  /// sampling step. Range [0, 1e9].
  double draw_scale = 0.0;
};

struct ShearZoneOptions {
  /// Fractions p of the maximum |dVx/dy| that delimit the shear-zone regions,
  /// each in (0, 1), strictly increasing; maps colour the first four red,
  /// green, light blue, blue (the paper's 30, 50, 70, 90 %).
  std::vector<double> levels = {0.3, 0.5, 0.7, 0.9};
  ZoneThreshold threshold = ZoneThreshold::FractionOfMax;
};

struct WindowOptions {
  WindowMode mode = WindowMode::All;
  /// [lo, hi] in the unit of the mode (frame index, s, shear strain);
  /// empty for mode "all". A pair is in the window when the midpoint of its
  /// two frames lies in [lo, hi].
  std::vector<double> range;
  /// Nominal shear strain per frame (e.g. shear rate * frame interval /
  /// reference length) for mode "shear_strain". 0 = measure it: the
  /// increment of a pair is the mean of du/dy over its valid nodes (the
  /// relative displacement of the field's top and bottom over its height),
  /// summed along the sequence and signed so that the total is positive.
  /// Range [0, 1].
  double shear_strain_per_frame = 0.0;
};

struct OutputOptions {
  /// Write every pair's strain maps into the HDF5 file (float32), not only
  /// the time average.
  bool write_pairs = true;
  /// OpenMP threads; 0 = the OpenMP default. Range [0, 1024].
  int threads = 0;
};

struct StrainOptions {
  GradientOptions gradient;
  CalibrationOptions calibration;
  ZelOptions zel;
  ShearZoneOptions shear_zone;
  WindowOptions window;
  OutputOptions output;

  /// Throws one ConfigError naming every key out of range.
  void validate() const;
};

/// The keys of StrainOptions (core/fields.hpp): JSON form, reader, ranges, docs.
const core::Fields<StrainOptions>& strain_fields();

core::Json to_json(const StrainOptions& o);
/// Reads the keys present in j over the defaults; unknown keys and wrong
/// types are one ConfigError. Does not call validate().
StrainOptions strain_options_from_json(const core::Json& j);

}  // namespace shearlab::strain
