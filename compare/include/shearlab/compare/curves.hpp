// Shear curves of experiments and DEM runs in one form (docs/compare.md): the
// stress ratio eta and the dilatancy against the shear strain gamma, with
// the DEM's definitions (dem/direct_shear.hpp) applied to a lab's sensor log:
//
//   gamma = delta / L,  tau = F_x / ((L - delta) W),  sigma = F_z / ((L - delta) W),
//   eta = F_x / F_z,    dilatancy = dh / d(delta) (least-squares slope over a
//                       centred window of dilatancy_window_strain)
//
// An experiment is a JSON description (ExperimentOptions: the sensor logs of
// its repeats, their column names and scales, the box) and optionally the
// PIV file of its images; repeats are averaged into mean +- std bands, as the
// paper's shaded curves.
#pragma once

#include <string>
#include <vector>

#include "shearlab/core/fields.hpp"
#include "shearlab/core/json_options.hpp"

namespace shearlab::compare {

/// The sensor log's column for each quantity (the lab's own headers) and the
/// factor that turns the logged value into SI.
struct SensorColumn {
  std::string name;    ///< header in the CSV; "" = not logged
  double scale = 1.0;  ///< SI value = scale x logged value (e.g. 1e-3 for mm, -1 to flip a sign)
};

struct SensorColumns {
  SensorColumn time_s{"time_s", 1.0};
  /// Horizontal displacement of the moving (lower) half.
  SensorColumn shear_displacement_m{"shear_displacement_m", 1.0};
  /// Shear force on the load cell, > 0 resisting the motion.
  SensorColumn shear_force_N{"shear_force_N", 1.0};
  /// Normal force on the sample; "" = constant normal_stress_Pa.
  SensorColumn normal_force_N{"normal_force_N", 1.0};
  /// Vertical displacement of the top (> 0 = dilation).
  SensorColumn vertical_displacement_m{"vertical_displacement_m", 1.0};
};

struct ExperimentOptions {
  /// Label in the report.
  std::string name = "experiment";
  /// Sensor logs (CSV, one header line) of the repeats of one condition;
  /// relative paths are relative to the experiment file's folder.
  std::vector<std::string> sensor_logs;
  SensorColumns columns;
  /// Inner box length L along the shear and width W, m.
  double box_length_m = 0.06, box_width_m = 0.06;
  /// Normal stress when the log has no normal force (columns.normal_force_N
  /// name ""), Pa; 0 otherwise.
  double normal_stress_Pa = 0;
  /// Dilatancy: least-squares slope over a centred window of this shear strain.
  double dilatancy_window_strain = 0.01;
  /// PIV file (shearlab.piv, calibrated) of the experiment's images; "" = none.
  std::string piv;
  /// Or the folder of the images themselves: `shearlab compare` measures
  /// them (shearlab piv, preset piv_preset) into the report folder, with
  /// this calibration. "" = none.
  std::string images;
  double images_mm_per_px = 0, images_frame_interval_s = 0, images_shear_speed_mm_per_s = 0;
  /// PIV preset for images ("beads" or "" for the defaults).
  std::string piv_preset = "beads";
  /// Time of the images' frame 0 after the sensor log's first row, s.
  double piv_frame0_time_s = 0;
  /// Image row (px, down) of the box floor in the images: profile heights
  /// are measured from it; < 0 = the image's bottom edge.
  double piv_floor_row_px = -1;
  /// Bead diameter, mm (shear-zone widths in bead diameters).
  double bead_diameter_mm = 2.0;
};

const core::Fields<ExperimentOptions>& experiment_fields();
core::Json to_json(const ExperimentOptions& o);
/// Reads and validates (ConfigError naming the key); paths stay as written.
ExperimentOptions experiment_from_json(const core::Json& j);
/// Reads an experiment file and resolves its paths against its folder.
ExperimentOptions load_experiment(const std::string& path);

/// One curve, rows in increasing gamma.
struct ShearCurve {
  std::string label, source;
  std::vector<double> time_s, gamma, eta, dilatancy, tau_Pa, sigma_Pa, delta_m;
};

/// A sensor log as a curve. InputError naming the file and the problem: a
/// missing column (and the headers it has), fewer than 3 rows, a NaN, time
/// not strictly increasing (the row), a shear displacement beyond the box
/// length (wrong unit? the message names the scale key), a normal force <= 0.
ShearCurve read_sensor_log(const std::string& path, const ExperimentOptions& o);

/// A finished DEM direct shear run's series as a curve (its own columns).
ShearCurve read_dem_curve(const std::string& run_h5);

/// Curves on a common gamma grid (every step from 0 to the smallest final
/// gamma), linearly interpolated; mean and sample standard deviation (0
/// for one member).
struct CurveBand {
  std::string label;
  std::vector<double> gamma, eta_mean, eta_std, dilatancy_mean, dilatancy_std;
  std::size_t members = 0;
};
CurveBand average_curves(const std::vector<ShearCurve>& curves, const std::string& label,
                         double step = 0.002);

/// How far a DEM band is from the experiment's, on gamma in [0, gamma_max]
/// where both exist.
struct CurveMetrics {
  double rmse_eta = 0, rmse_dilatancy = 0;
  double peak_eta_exp = 0, peak_eta_dem = 0;
  double gamma_at_peak_exp = 0, gamma_at_peak_dem = 0;
  std::size_t points = 0;
};
CurveMetrics compare_curves(const CurveBand& exp, const CurveBand& dem, double gamma_max = 0.2);

/// Linear interpolation of y(x) at x0 (x increasing); NaN outside.
double interpolate(const std::vector<double>& x, const std::vector<double>& y, double x0);

}  // namespace shearlab::compare
