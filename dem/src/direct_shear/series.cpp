// The direct shear series and tables (series.hpp); direct_shear_columns and
// windowed_slope of the public header.
#include "series.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "../run_io.hpp"
#include "shearlab/core/csv.hpp"

namespace shearlab::dem {

const std::vector<std::string>& direct_shear_columns() {
  static const std::vector<std::string> c{"step",
                                          "time_s",
                                          "shear_strain",
                                          "shear_displacement_m",
                                          "shear_stress_Pa",
                                          "normal_stress_Pa",
                                          "nominal_normal_stress_Pa",
                                          "stress_ratio",
                                          "dilatancy",
                                          "volumetric_strain",
                                          "packing_fraction",
                                          "platen_height_m",
                                          "z",
                                          "z_nc",
                                          "inertial_number",
                                          "kinetic_energy_ratio",
                                          "contact_area_m2",
                                          "upper_fx_N",
                                          "lower_fx_N",
                                          "platen_fx_N",
                                          "platen_fz_N",
                                          "normal_stress_min_Pa",
                                          "normal_stress_max_Pa",
                                          "escaped",
                                          "bends_beyond_max_fraction",
                                          "bends_beyond_max_2deg_fraction",
                                          "bend_max_deg"};
  return c;
}

std::vector<double> windowed_slope(const std::vector<double>& x, const std::vector<double>& y,
                                   double half_window) {
  // A window of the same number of rows on both sides (rows are nearly
  // evenly spaced in delta), so the slope is centred and exact for a
  // parabola; near the ends it is cut to the rows that exist.
  const std::size_t n = x.size();
  std::vector<double> s(n, std::numeric_limits<double>::quiet_NaN());
  if (n < 2) return s;
  const double spacing = (x.back() - x.front()) / static_cast<double>(n - 1);
  const std::size_t m =
      spacing > 0
          ? std::max<std::size_t>(1, static_cast<std::size_t>(std::floor(half_window / spacing + 1e-6)))
          : 1;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t lo = i >= m ? i - m : 0, hi = std::min(n - 1, i + m);
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    const double c = static_cast<double>(hi - lo + 1);
    for (std::size_t k = lo; k <= hi; ++k) {
      sx += x[k];
      sy += y[k];
      sxx += x[k] * x[k];
      sxy += x[k] * y[k];
    }
    const double den = c * sxx - sx * sx;
    if (den > 0) s[i] = (c * sxy - sx * sy) / den;
  }
  return s;
}

namespace ds {

namespace {

/// Unit of a series column, from the unit suffix of its name ("1": a
/// dimensionless ratio or count per bead).
std::string column_unit(const std::string& name) {
  static const std::pair<const char*, const char*> suffixes[] = {
      {"_m2", "m^2"}, {"_Pa", "Pa"}, {"_N", "N"}, {"_J", "J"}, {"_m", "m"}, {"_s", "s"}, {"_deg", "deg"}};
  for (const auto& [suffix, unit] : suffixes) {
    const std::string sfx = suffix;
    if (name.size() > sfx.size() && name.compare(name.size() - sfx.size(), sfx.size(), sfx) == 0) return unit;
  }
  if (name == "step") return "steps";
  if (name == "escaped") return "beads";
  if (name == "stage") return "0 pour, 1 tap, 2 consolidate";
  return "1";
}

/// Stores a row-major [rows, columns.size()] matrix as a table readable by
/// column name (core::H5File::write_table).
void write_named_table(core::H5File& f, const std::string& path, const std::vector<std::string>& columns,
                       const std::vector<double>& row_major) {
  std::vector<std::string> units;
  for (const auto& c : columns) units.push_back(column_unit(c));
  detail::write_row_major_table(f, path, columns, units, row_major);
}

}  // namespace

const std::vector<std::string>& prep_columns() {
  static const std::vector<std::string> c{"step",
                                          "time_s",
                                          "stage",
                                          "kinetic_J",
                                          "unbalanced_ratio",
                                          "sample_top_m",
                                          "platen_height_m",
                                          "normal_stress_Pa",
                                          "packing_fraction",
                                          "z_nc"};
  return c;
}

void write_prep_row(core::H5File& f, const ShearRig& P, const Engine& e, int stage, double unbalanced_ratio) {
  const auto en = e.energies();
  const double top = P.sample_top() - P.bottom_z();
  std::vector<double> row{static_cast<double>(e.step_count()),
                          e.time_s(),
                          static_cast<double>(stage),
                          en.kinetic_translational_J + en.kinetic_rotational_J,
                          unbalanced_ratio,
                          top,
                          P.height(),
                          P.platen_stress(),
                          stage == kConsolidate ? P.packing(P.height()) : P.packing(top),
                          P.z_nc()};
  f.append_rows("/direct_shear/preparation", row, row.size());
}

void write_static_attrs(core::H5File& f, const DirectShearOptions& o, const Geometry& G, const Engine& e,
                        double platen_mass_kg) {
  const std::string g = "/direct_shear";
  f.set_attr(g, "beads", static_cast<std::int64_t>(e.size()));
  f.set_attr(g, "chains", static_cast<std::int64_t>(G.n_chains));
  f.set_attr(g, "beads_per_chain", G.n_per_chain);
  f.set_attr(g, "box_length_m", G.L);
  f.set_attr(g, "box_width_m", G.W);
  f.set_attr(g, "box_depth_m", G.H);
  f.set_attr(g, "gap_m", G.g);
  f.set_attr(g, "shear_plane_z_m", 0.5 * (G.z_gap_lo + G.z_gap_hi));
  f.set_attr(g, "transparent_wall", o.box.transparent_wall);
  f.set_attr(g, "normal_stress_target_Pa", o.shear.normal_stress_Pa);
  f.set_attr(g, "shear_speed_m_s", o.shear.speed_m_s);
  f.set_attr(g, "platen", o.shear.platen);
  f.set_attr(g, "platen_mass_kg", platen_mass_kg);
  f.set_attr(g, "platen_definition",
             o.shear.platen == "dead_load"
                 ? "while shearing: a platen of platen_mass_kg (as used: density-scaled, or the lightest "
                   "the step resolves) under the constant force normal_stress_target_Pa L W, free to move "
                   "vertically; the servo in the consolidation"
                 : "a servo sets the platen's speed from the force error (shear.servo_* keys)");
  // The stop's stiffness as used (sample.k_theta_per_sigma_d3 sigma_n d^3,
  // or links.k_theta_Nm_rad): the config alone needs a computation.
  f.set_attr(g, "bending_stop_k_theta_Nm_rad", o.k_theta_Nm_rad());
  f.set_attr(g, "target_displacement_m", o.target_displacement());
  f.set_attr(g, "shear_strain_definition", "shear displacement of the lower half / box_length_m");
  f.set_attr(g, "shear_stress_definition",
             "F_x / A with F_x = (F_upper_x + F_platen_x - F_lower_x) / 2 and A = (L - delta) W the current "
             "shear-plane area; forces the beads exert on the walls, means over each output interval");
  f.set_attr(g, "normal_stress_definition",
             "F_z / A: the platen force over the same current shear-plane area as the shear stress");
  f.set_attr(g, "nominal_normal_stress_definition",
             "F_z / (L W): the platen force over the full box area, the stress the servo holds");
  f.set_attr(g, "stress_ratio_definition",
             "shear_stress_Pa / normal_stress_Pa = F_x / F_z (both over the same area)");
  f.set_attr(g, "bend_statistics_definition",
             "over all bends (consecutive bead triples of a chain): fraction with angle > "
             "links.theta_max_deg, fraction with angle > theta_max_deg + 2, largest angle (deg), "
             "at the row's step");
  f.set_attr(g, "dilatancy_definition",
             "d(platen_height)/d(shear_displacement), least-squares slope over a centred window");
  f.set_attr(g, "dilatancy_window_strain", o.shear.dilatancy_window_strain);
  f.set_attr(g, "inertial_number_definition",
             "(speed / region thickness) * bead diameter * sqrt(density * density_scale / normal stress)");
  const double hr = o.shear.region_thickness_diameters * 2 * G.r;
  f.set_attr(g, "region_thickness_m", hr);
  f.set_attr(g, "region_z_min_m", 0.5 * (G.z_gap_lo + G.z_gap_hi) - 0.5 * hr);
  f.set_attr(g, "region_z_max_m", 0.5 * (G.z_gap_lo + G.z_gap_hi) + 0.5 * hr);
  f.set_attr(g, "region_length_m", G.L);
  f.set_attr(g, "wall_names",
             "0 bottom, 1-4 lower x_min x_max y_min y_max, 5 lower flange, 6-9 upper x_min x_max y_min "
             "y_max, 10 upper flange, 11 platen");
  f.set_attr(g, "transparent_wall_index", o.box.transparent_wall == "y_min" ? 3 : 4);
  f.set_attr(g, "transparent_wall_upper_index", o.box.transparent_wall == "y_min" ? 8 : 9);
}

std::vector<double> finish_tables(core::H5File& f, const DirectShearOptions& o, const ShearRig& P,
                                  const Protocol& p, DirectShearSummary& sum) {
  // Dilatancy over a centred window, then the tables by column name:
  // h5py f["direct_shear/series"]["stress_ratio"],
  // pandas pd.DataFrame(f["direct_shear/series"][()]).
  std::vector<std::size_t> dims;
  const auto raw = f.read_double("/direct_shear/raw", &dims);
  const std::size_t rows = dims.at(0), nc = dims.at(1);
  std::vector<double> delta(rows), h(rows);
  for (std::size_t i = 0; i < rows; ++i) {
    delta[i] = raw[i * nc + cDelta];
    h[i] = raw[i * nc + cH];
  }
  const auto dil = windowed_slope(delta, h, 0.5 * o.shear.dilatancy_window_strain * P.geo().L);
  std::vector<double> table = raw;
  for (std::size_t i = 0; i < rows; ++i) table[i * nc + cDil] = dil[i];
  write_named_table(f, "/direct_shear/series", direct_shear_columns(), table);
  f.remove("/direct_shear/raw");
  f.remove("/direct_shear/columns");
  if (f.exists("/direct_shear/preparation")) {
    const auto prep = f.read_double("/direct_shear/preparation");
    f.remove("/direct_shear/preparation");
    write_named_table(f, "/direct_shear/preparation", prep_columns(), prep);
  }
  f.remove("/direct_shear/preparation_columns");
  double peak = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < rows; ++i) peak = std::max(peak, table[i * nc + cEta]);
  sum.peak_stress_ratio = peak;
  sum.final_stress_ratio = table[(rows - 1) * nc + cEta];
  sum.final_strain = table[(rows - 1) * nc + cGamma];
  sum.escaped = static_cast<std::size_t>(table[(rows - 1) * nc + cEsc]);
  const std::string g = "/direct_shear";
  f.set_attr(g, "packing_fraction_after_consolidation", p.phi0);
  f.set_attr(g, "height_after_consolidation_m", p.h0);
  f.set_attr(g, "normal_stress_after_consolidation_Pa", p.sigma0);
  f.set_attr(g, "pour_s", p.prep_time_s[0]);
  f.set_attr(g, "tap_s", p.prep_time_s[1]);
  f.set_attr(g, "consolidation_s", p.prep_time_s[2]);
  f.set_attr(g, "max_normal_stress_error", p.max_stress_error);
  f.set_attr(g, "max_inertial_number", p.max_inertial);
  f.set_attr(g, "escaped_beads", static_cast<std::int64_t>(sum.escaped));
  f.set_attr(g, "wall_s_this_invocation", sum.run.wall_s);
  f.set_attr(g, "wall_s_by_stage_this_invocation",
             std::vector<double>(sum.stage_wall_s, sum.stage_wall_s + 4));
  std::string wtext;
  for (const auto& w : sum.warnings) wtext += (wtext.empty() ? "" : "; ") + w;
  f.set_attr(g, "warnings", wtext);
  return table;
}

void write_series_csv(const std::string& path, const std::vector<double>& table) {
  const std::size_t nc = direct_shear_columns().size(), rows = table.size() / nc;
  core::CsvTable t;
  t.header = direct_shear_columns();
  t.columns.assign(nc, std::vector<double>(rows));
  for (std::size_t i = 0; i < rows; ++i)
    for (std::size_t c = 0; c < nc; ++c) t.columns[c][i] = table[i * nc + c];
  core::write_csv(path, t);
}

}  // namespace ds
}  // namespace shearlab::dem
