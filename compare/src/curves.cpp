// Shear curves of experiments and DEM runs (curves.hpp).
#include "shearlab/compare/curves.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>

#include "shearlab/core/csv.hpp"
#include "shearlab/core/error.hpp"
#include "shearlab/core/fs.hpp"
#include "shearlab/core/hdf5.hpp"
#include "shearlab/dem/direct_shear.hpp"

namespace shearlab::compare {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
using core::closed;
using core::open_closed;

const core::Fields<SensorColumn>& column_fields() {
  static const core::Fields<SensorColumn> table = [] {
    core::Fields<SensorColumn> f;
    f.add("name", &SensorColumn::name, "", "Header of the column in the sensor log; \"\" = not logged");
    f.add("scale", &SensorColumn::scale, "SI per logged unit",
          "SI value = scale x logged value (1e-3 for mm, -1 to flip the sign)")
        .range(core::any_finite());
    f.cross_check([](const SensorColumn& c, const std::string& path, core::Violations& v) {
      v.check(c.scale != 0, path + ".scale", c.scale, "non-zero");
    });
    return f;
  }();
  return table;
}

const core::Fields<SensorColumns>& columns_fields() {
  static const core::Fields<SensorColumns> table = [] {
    using C = SensorColumns;
    core::Fields<C> f;
    f.group("time_s", &C::time_s, column_fields());
    f.group("shear_displacement_m", &C::shear_displacement_m, column_fields());
    f.group("shear_force_N", &C::shear_force_N, column_fields());
    f.group("normal_force_N", &C::normal_force_N, column_fields());
    f.group("vertical_displacement_m", &C::vertical_displacement_m, column_fields());
    return f;
  }();
  return table;
}

}  // namespace

const core::Fields<ExperimentOptions>& experiment_fields() {
  static const core::Fields<ExperimentOptions> table = [] {
    using E = ExperimentOptions;
    core::Fields<E> f;
    f.add("name", &E::name, "", "Label of the experiment in the report").not_empty();
    f.add("sensor_logs", &E::sensor_logs, "",
          "Sensor logs (CSV) of the repeats of one condition, relative to this file's folder")
        .min_size(1);
    f.group("columns", &E::columns, columns_fields());
    f.add("box_length_m", &E::box_length_m, "m", "Inner box length along the shear, L")
        .range(open_closed(0, 10).hint("the paper's box: 0.06"));
    f.add("box_width_m", &E::box_width_m, "m", "Inner box width, W").range(open_closed(0, 10));
    f.add("normal_stress_Pa", &E::normal_stress_Pa, "Pa",
          "Normal stress when the log has no normal force (columns.normal_force_N.name \"\")")
        .range(closed(0, 1e9));
    f.add("dilatancy_window_strain", &E::dilatancy_window_strain, "",
          "Dilatancy: least-squares slope over a centred window of this shear strain")
        .range(open_closed(0, 1));
    f.add("piv", &E::piv, "",
          "PIV file (.h5) of the experiment's images, relative to this file; \"\" = none");
    f.add(
        "images", &E::images, "",
        "Or the folder of the images: compare runs shearlab piv on it (relative to this file); \"\" = none");
    f.add("images_mm_per_px", &E::images_mm_per_px, "mm/px", "Scale of the images (needed with images)")
        .range(closed(0, 1e6));
    f.add("images_frame_interval_s", &E::images_frame_interval_s, "s",
          "Time between the images (needed with images)")
        .range(closed(0, 1e9));
    f.add("images_shear_speed_mm_per_s", &E::images_shear_speed_mm_per_s, "mm/s",
          "Shear speed of the box (needed with images)")
        .range(closed(0, 1e9));
    f.add("piv_preset", &E::piv_preset, "", "PIV preset for the images: \"beads\" or \"\" (the defaults)");
    f.add("piv_frame0_time_s", &E::piv_frame0_time_s, "s",
          "Time of the images' frame 0 after the sensor log's first row")
        .range(core::any_finite());
    f.add("piv_floor_row_px", &E::piv_floor_row_px, "px",
          "Image row of the box floor (velocity-profile heights are measured from it); < 0 = the bottom edge")
        .range(core::any_finite());
    f.add("bead_diameter_mm", &E::bead_diameter_mm, "mm", "Bead diameter (widths in bead diameters)")
        .range(open_closed(0, 1000));
    f.cross_check([](const E& o, const std::string& path, core::Violations& v) {
      if (o.columns.normal_force_N.name.empty())
        v.check(o.normal_stress_Pa > 0, path + ".normal_stress_Pa", o.normal_stress_Pa,
                "> 0 when the log has no normal force (columns.normal_force_N.name is \"\")");
      if (!o.images.empty()) {
        v.check(o.piv.empty(), path + ".piv", o.piv, "\"\" when images is given (one source of kinematics)");
        v.check(o.images_mm_per_px > 0, path + ".images_mm_per_px", o.images_mm_per_px, "> 0 with images");
        v.check(o.images_frame_interval_s > 0, path + ".images_frame_interval_s", o.images_frame_interval_s,
                "> 0 with images");
        v.check(o.images_shear_speed_mm_per_s > 0, path + ".images_shear_speed_mm_per_s",
                o.images_shear_speed_mm_per_s, "> 0 with images");
      }
      v.check(o.piv_preset.empty() || o.piv_preset == "beads", path + ".piv_preset", o.piv_preset,
              "\"beads\" or \"\"");
      for (const auto* c : {&o.columns.time_s, &o.columns.shear_displacement_m, &o.columns.shear_force_N,
                            &o.columns.vertical_displacement_m})
        v.check(!c->name.empty(), path + ".columns", std::string("\"\""),
                "a header for time, shear displacement, shear force and vertical displacement");
    });
    return f;
  }();
  return table;
}

core::Json to_json(const ExperimentOptions& o) { return experiment_fields().to_json(o); }

ExperimentOptions experiment_from_json(const core::Json& j) {
  return experiment_fields().load(j, "experiment");
}

ExperimentOptions load_experiment(const std::string& path) {
  core::require_input_file(path, "an experiment .json file");
  ExperimentOptions o = experiment_from_json(core::load_json_file(path));
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  auto resolve = [&](std::string& p) {
    if (!p.empty() && std::filesystem::path(p).is_relative()) p = (dir / p).lexically_normal().string();
  };
  for (auto& s : o.sensor_logs) resolve(s);
  resolve(o.piv);
  resolve(o.images);
  return o;
}

double interpolate(const std::vector<double>& x, const std::vector<double>& y, double x0) {
  if (x.empty() || !(x0 >= x.front()) || !(x0 <= x.back())) return kNaN;
  const auto it = std::lower_bound(x.begin(), x.end(), x0);
  const std::size_t k = static_cast<std::size_t>(it - x.begin());
  if (k == 0) return y[0];
  const double t = (x0 - x[k - 1]) / (x[k] - x[k - 1]);
  return y[k - 1] + t * (y[k] - y[k - 1]);
}

ShearCurve read_sensor_log(const std::string& path, const ExperimentOptions& o) {
  const core::CsvTable t = core::read_csv(path);
  std::string headers;
  for (const auto& h : t.header) headers += (headers.empty() ? "" : ", ") + h;
  auto column = [&](const SensorColumn& c, const char* key) {
    const int k = t.find(c.name);
    if (k < 0)
      throw InputError("sensor log '" + path + "': no column '" + c.name + "' (experiment.columns." + key +
                       ".name); its columns are " + headers);
    std::vector<double> v = t.columns[static_cast<std::size_t>(k)];
    for (std::size_t r = 0; r < v.size(); ++r) {
      if (!std::isfinite(v[r]))
        throw InputError("sensor log '" + path + "': column '" + c.name +
                         "' is not a finite number on data row " + std::to_string(r + 1));
      v[r] *= c.scale;
    }
    return v;
  };
  if (t.rows() < 3)
    throw InputError("sensor log '" + path + "': " + std::to_string(t.rows()) +
                     " data rows, at least 3 needed");
  ShearCurve c;
  c.label = core::file_name(path);
  c.source = path;
  c.time_s = column(o.columns.time_s, "time_s");
  c.delta_m = column(o.columns.shear_displacement_m, "shear_displacement_m");
  const auto fx = column(o.columns.shear_force_N, "shear_force_N");
  const auto h = column(o.columns.vertical_displacement_m, "vertical_displacement_m");
  std::vector<double> fz;
  if (!o.columns.normal_force_N.name.empty()) fz = column(o.columns.normal_force_N, "normal_force_N");
  const double L = o.box_length_m, W = o.box_width_m;
  const std::size_t n = t.rows();
  for (std::size_t r = 1; r < n; ++r)
    if (!(c.time_s[r] > c.time_s[r - 1]))
      throw InputError("sensor log '" + path + "': time is not increasing at data row " +
                       std::to_string(r + 1) + " (" + std::to_string(c.time_s[r]) + " s after " +
                       std::to_string(c.time_s[r - 1]) + " s): sort the log or remove repeated rows");
  for (std::size_t r = 0; r < n; ++r) {
    // The shear displacement counts from the log's first row.
    const double d = c.delta_m[r] - c.delta_m[0];
    if (std::abs(d) >= L)
      throw InputError(
          "sensor log '" + path + "': shear displacement " + std::to_string(d) + " m on data row " +
          std::to_string(r + 1) + " reaches the box length " + std::to_string(L) +
          " m: is the column in mm? set experiment.columns.shear_displacement_m.scale (1e-3 for mm)");
    c.delta_m[r] = d;
    const double A = (L - std::abs(d)) * W;
    const double Fz = fz.empty() ? o.normal_stress_Pa * L * W : fz[r];
    if (!(Fz > 0))
      throw InputError("sensor log '" + path + "': normal force " + std::to_string(Fz) + " N on data row " +
                       std::to_string(r + 1) +
                       " is not positive: check experiment.columns.normal_force_N "
                       "(scale -1 flips a sign)");
    c.gamma.push_back(d / L);
    c.tau_Pa.push_back(fx[r] / A);
    c.sigma_Pa.push_back(Fz / A);
    c.eta.push_back(fx[r] / Fz);
  }
  for (std::size_t r = 1; r < n; ++r)
    if (!(c.delta_m[r] >= c.delta_m[r - 1]))
      throw InputError("sensor log '" + path + "': the shear displacement goes back at data row " +
                       std::to_string(r + 1) + ": a shear test moves one way (flip its sign with scale -1?)");
  c.dilatancy = dem::windowed_slope(c.delta_m, h, 0.5 * o.dilatancy_window_strain * L);
  return c;
}

ShearCurve read_dem_curve(const std::string& run_h5) {
  if (!core::file_exists(run_h5)) throw InputError("'" + run_h5 + "' does not exist: check the path");
  const core::H5File f = core::H5File::open(run_h5);
  if (!f.exists("/direct_shear/series"))
    throw InputError("'" + run_h5 + "' is not a finished DEM direct shear run (no /direct_shear/series)");
  ShearCurve c;
  c.label = core::file_name(run_h5);
  c.source = run_h5;
  const std::string s = "/direct_shear/series";
  c.time_s = f.read_table_column(s, "time_s");
  c.gamma = f.read_table_column(s, "shear_strain");
  c.delta_m = f.read_table_column(s, "shear_displacement_m");
  c.eta = f.read_table_column(s, "stress_ratio");
  c.dilatancy = f.read_table_column(s, "dilatancy");
  c.tau_Pa = f.read_table_column(s, "shear_stress_Pa");
  c.sigma_Pa = f.read_table_column(s, "normal_stress_Pa");
  return c;
}

CurveBand average_curves(const std::vector<ShearCurve>& curves, const std::string& label, double step) {
  CurveBand b;
  b.label = label;
  b.members = curves.size();
  if (curves.empty() || !(step > 0)) return b;
  double gmax = std::numeric_limits<double>::infinity();
  for (const auto& c : curves) gmax = std::min(gmax, c.gamma.empty() ? 0.0 : c.gamma.back());
  for (double g = 0; g <= gmax + 1e-12; g += step) b.gamma.push_back(std::min(g, gmax));
  for (double g : b.gamma) {
    double se = 0, se2 = 0, sd = 0, sd2 = 0;
    std::size_t ne = 0, nd = 0;
    for (const auto& c : curves) {
      const double e = interpolate(c.gamma, c.eta, g), d = interpolate(c.gamma, c.dilatancy, g);
      if (std::isfinite(e)) {
        se += e;
        se2 += e * e;
        ++ne;
      }
      if (std::isfinite(d)) {
        sd += d;
        sd2 += d * d;
        ++nd;
      }
    }
    auto stats = [](double s, double s2, std::size_t n, std::vector<double>& mean,
                    std::vector<double>& sd_out) {
      const double m = n ? s / n : kNaN;
      mean.push_back(m);
      sd_out.push_back(n > 1 ? std::sqrt(std::max(0.0, (s2 - n * m * m) / (n - 1))) : (n ? 0.0 : kNaN));
    };
    stats(se, se2, ne, b.eta_mean, b.eta_std);
    stats(sd, sd2, nd, b.dilatancy_mean, b.dilatancy_std);
  }
  return b;
}

CurveMetrics compare_curves(const CurveBand& e, const CurveBand& d, double gamma_max) {
  CurveMetrics m;
  double s_eta = 0, s_dil = 0;
  std::size_t n_dil = 0;
  m.peak_eta_exp = m.peak_eta_dem = -std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < e.gamma.size(); ++k) {
    const double g = e.gamma[k];
    if (g > gamma_max + 1e-12) break;
    const double de = interpolate(d.gamma, d.eta_mean, g);
    if (!std::isfinite(de) || !std::isfinite(e.eta_mean[k])) continue;
    s_eta += (de - e.eta_mean[k]) * (de - e.eta_mean[k]);
    ++m.points;
    const double dd = interpolate(d.gamma, d.dilatancy_mean, g);
    if (std::isfinite(dd) && std::isfinite(e.dilatancy_mean[k])) {
      s_dil += (dd - e.dilatancy_mean[k]) * (dd - e.dilatancy_mean[k]);
      ++n_dil;
    }
  }
  m.rmse_eta = m.points ? std::sqrt(s_eta / m.points) : kNaN;
  m.rmse_dilatancy = n_dil ? std::sqrt(s_dil / n_dil) : kNaN;
  auto peak = [&](const CurveBand& b, double& eta, double& gam) {
    for (std::size_t k = 0; k < b.gamma.size() && b.gamma[k] <= gamma_max + 1e-12; ++k)
      if (std::isfinite(b.eta_mean[k]) && b.eta_mean[k] > eta) {
        eta = b.eta_mean[k];
        gam = b.gamma[k];
      }
  };
  peak(e, m.peak_eta_exp, m.gamma_at_peak_exp);
  peak(d, m.peak_eta_dem, m.gamma_at_peak_dem);
  return m;
}

}  // namespace shearlab::compare
