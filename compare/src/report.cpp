// `shearlab compare`: curves, profiles, zones, metrics and the HTML report
// (report.hpp).
#include "shearlab/compare/report.hpp"

#include <openssl/evp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <sstream>

#include "shearlab/core/csv.hpp"
#include "shearlab/core/error.hpp"
#include "shearlab/core/fs.hpp"
#include "shearlab/core/hdf5.hpp"
#include "shearlab/core/piv_file.hpp"
#include "shearlab/core/plot.hpp"
#include "shearlab/dem/wall_view.hpp"
#include "shearlab/strain/output.hpp"
#include "shearlab/strain/shear_zone.hpp"

namespace shearlab::compare {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kLevels[4] = {0.3, 0.5, 0.7, 0.9};

/// One source of kinematics: a sequence of fields with the shear strain of
/// each pair's midpoint.
struct Kinematics {
  std::string label;
  core::PivHeader header;
  std::vector<core::PivPair> pairs;
  std::vector<double> gamma_mid;
  double bead_mm = 2.0;
  /// Image row of the box floor (heights are measured from it).
  double floor_row_px = 0;
  int beads_per_chain = 0;
};

/// What one source gives: its profile (height above the image's bottom
/// edge in bead diameters, ascending) with the sigmoid fit, and its zones.
struct KinematicResult {
  std::string label;
  std::vector<double> height_bd, vx_norm;
  SigmoidFit fit;
  std::size_t profile_pairs = 0, zone_pairs = 0;
  double widths_bd[4] = {kNaN, kNaN, kNaN, kNaN};
  double max_dvxdy = kNaN;
  std::string zone_png;
  int beads_per_chain = 0;
};

std::vector<std::size_t> pairs_in(const Kinematics& k, double lo, double hi) {
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < k.gamma_mid.size(); ++i)
    if (k.gamma_mid[i] >= lo && k.gamma_mid[i] <= hi) out.push_back(i);
  return out;
}

KinematicResult analyse(const Kinematics& k, const CompareOptions& o, const std::string& zone_dir,
                        std::vector<std::string>& warnings) {
  KinematicResult r;
  r.label = k.label;
  r.beads_per_chain = k.beads_per_chain;
  const auto prof = pairs_in(k, o.profile_strain_min, o.profile_strain_max);
  r.profile_pairs = prof.size();
  const double mm = k.header.calibration.mm_per_px;
  if (prof.empty()) {
    warnings.push_back(
        k.label + ": no pair in the profile window gamma " + std::to_string(o.profile_strain_min) + " - " +
        std::to_string(o.profile_strain_max) + " (pairs cover " +
        (k.gamma_mid.empty()
             ? std::string("nothing")
             : std::to_string(k.gamma_mid.front()) + " - " + std::to_string(k.gamma_mid.back())) +
        "); set --profile-strain");
  } else {
    const VelocityProfile p = velocity_profile(k.header, k.pairs, prof);
    for (std::size_t i = p.y_px.size(); i-- > 0;) {  // bottom row first: height ascending
      r.height_bd.push_back((k.floor_row_px - p.y_px[i]) * mm / k.bead_mm);
      r.vx_norm.push_back(p.vx_norm[i]);
    }
    r.fit = fit_sigmoid(r.height_bd, r.vx_norm);
  }
  const auto zones = pairs_in(k, o.zone_strain_min, o.zone_strain_max);
  r.zone_pairs = zones.size();
  if (zones.empty()) {
    warnings.push_back(k.label + ": no pair in the shear-zone window gamma " +
                       std::to_string(o.zone_strain_min) + " - " + std::to_string(o.zone_strain_max) +
                       "; set --zone-strain");
    return r;
  }
  std::vector<core::PivPair> sel;
  for (std::size_t i : zones) sel.push_back(k.pairs[i]);
  strain::StrainOptions so;
  so.calibration.bead_diameter_mm = k.bead_mm;
  const strain::SequenceResult s = strain::analyze_sequence(sel, k.header.calibration, so);
  const auto w = strain::width_report(s.zones, mm, k.bead_mm);
  for (std::size_t l = 0; l < w.size() && l < 4; ++l) r.widths_bd[l] = w[l].mean_width_bd;
  r.max_dvxdy = s.zones.max_gradient;
  const auto written =
      strain::write_maps(zone_dir, s.mean, s.dvxdy_unit, s.zones, so, mm, s.summary.zel_radius_x,
                         s.summary.zel_radius_y, " (" + k.label + ")");
  for (const auto& f : written)
    if (f.size() > 14 && f.compare(f.size() - 14, 14, "shear_zone.png") == 0) r.zone_png = f;
  return r;
}

Kinematics dem_kinematics(const std::string& run, const CompareOptions& o) {
  const dem::WallView view = dem::read_wall_view(run);
  dem::RenderOptions r;
  r.truth.window_px = o.truth_window_px;
  r.truth.step_px = o.truth_step_px;
  r.strain_min = std::max(0.0, std::min(o.profile_strain_min, o.zone_strain_min) - 0.002);
  r.strain_max = std::max(o.profile_strain_max, o.zone_strain_max) + 0.002;
  Kinematics k;
  k.label = core::file_name(run);
  k.bead_mm = 2000.0 * view.radius_m;
  const auto sel = dem::selected_frames(view, r);
  if (sel.size() < 2) return k;  // nothing in the windows: the warnings say so
  dem::WallTruth t = dem::wall_truth(view, r);
  const dem::CameraView cam = dem::camera_view(view, r.camera);
  k.floor_row_px = cam.row(0.0);  // the box floor, z = 0
  k.header = std::move(t.header);
  k.pairs = std::move(t.pairs);
  for (std::size_t i = 0; i + 1 < sel.size(); ++i)
    k.gamma_mid.push_back(0.5 * (view.frames[sel[i]].shear_strain + view.frames[sel[i + 1]].shear_strain));
  // Only where the halves overlap: the strip the lower half has left (x <
  // delta, below the gap) is a void, and the nodes at its edge carry
  // gradients of the beads above it, not of the shear band; they would set
  // the zones' maximum. Columns within half a window of it are left out.
  for (std::size_t i = 0; i < k.pairs.size(); ++i) {
    core::VectorField& f = k.pairs[i].field;
    const double delta = std::max(0.0, view.frames[sel[i + 1]].shear_displacement_m);
    const double x_cut = delta + 0.5 * o.truth_window_px / cam.px_per_m;
    for (std::size_t c = 0; c < f.nx(); ++c) {
      const double x = cam.x_of_column(f.x[c]);
      if (x >= x_cut) continue;
      for (std::size_t row = 0; row < f.ny(); ++row) {
        const std::size_t n = f.index(row, c);
        f.valid[n] = 0;
        f.u[n] = f.v[n] = kNaN;
      }
    }
  }
  const core::H5File f = core::H5File::open(run);
  if (f.has_attr("/direct_shear", "beads_per_chain"))
    k.beads_per_chain = static_cast<int>(f.attr_int("/direct_shear", "beads_per_chain"));
  return k;
}

Kinematics experiment_kinematics(const ExperimentOptions& e, const ShearCurve& log) {
  Kinematics k;
  k.label = e.name + " (PIV)";
  k.bead_mm = e.bead_diameter_mm;
  k.header = core::read_piv_header(e.piv);
  const auto& c = k.header.calibration;
  if (!c.has_shear_speed())
    throw InputError("experiment PIV '" + e.piv +
                     "' has no full calibration (mm_per_px, frame_interval_s, shear_speed_mm_per_s): run "
                     "shearlab piv with --mm-per-px, --frame-interval-s and --shear-speed-mm-per-s");
  k.pairs = core::read_piv_pairs(e.piv);
  k.floor_row_px = e.piv_floor_row_px >= 0 ? e.piv_floor_row_px : k.header.image_height_px - 0.5;
  for (const auto& p : k.pairs) {
    const double t = log.time_s.front() + e.piv_frame0_time_s +
                     0.5 * static_cast<double>(p.frame_a + p.frame_b) * c.frame_interval_s;
    k.gamma_mid.push_back(interpolate(log.time_s, log.gamma, t));
  }
  return k;
}

// ---- figures --------------------------------------------------------------

std::vector<double> plus(const std::vector<double>& a, const std::vector<double>& b, double s) {
  std::vector<double> r(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) r[i] = a[i] + s * b[i];
  return r;
}

const core::Rgb kExp{30, 30, 30}, kExpBand{120, 120, 120};

void curve_figure(const std::string& path, const CurveBand& exp, const std::vector<ShearCurve>& runs,
                  const CurveBand& dem, bool vs_dilatancy) {
  std::vector<const std::vector<double>*> xs, ys;
  const auto elo = plus(exp.eta_mean, exp.eta_std, -1), ehi = plus(exp.eta_mean, exp.eta_std, 1);
  if (vs_dilatancy) {
    xs.push_back(&exp.dilatancy_mean);
    for (const auto& r : runs) xs.push_back(&r.dilatancy);
  } else {
    xs.push_back(&exp.gamma);
    for (const auto& r : runs) xs.push_back(&r.gamma);
  }
  ys = {&elo, &ehi};
  for (const auto& r : runs) ys.push_back(&r.eta);
  const auto [x0, x1] = core::padded_range(xs, false, vs_dilatancy ? 0.05 : 0.0);
  const auto [y0, y1] = core::padded_range(ys, false, 0.05);
  core::Figure f(x0, x1, y0, y1, 640, true, 420);
  f.title(vs_dilatancy ? "Stress ratio against dilatancy" : "Stress ratio against shear strain");
  f.axes(vs_dilatancy ? "dilatancy dh/d#gd (1)" : "shear strain #gg (1)",
         "stress ratio #gy = F#dx#u / F#dz#u (1)", 1.0, true);
  std::vector<core::Figure::LegendEntry> legend;
  if (!vs_dilatancy && exp.members > 1) {
    f.band(exp.gamma, elo, ehi, kExpBand, 0.3);
    legend.push_back({kExpBand, exp.label + ": mean +- std of " + std::to_string(exp.members),
                      core::Figure::LegendKind::Swatch});
  }
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const core::Rgb c = core::category_rgb(i);
    f.line(vs_dilatancy ? runs[i].dilatancy : runs[i].gamma, runs[i].eta, c, 1.2);
    legend.push_back({c, "DEM " + runs[i].label, core::Figure::LegendKind::Line});
  }
  if (runs.size() > 1) {
    f.line(vs_dilatancy ? dem.dilatancy_mean : dem.gamma, dem.eta_mean, {200, 30, 30}, 3.0);
    legend.push_back(
        {{200, 30, 30}, "DEM mean of " + std::to_string(runs.size()), core::Figure::LegendKind::Line});
  }
  f.line(vs_dilatancy ? exp.dilatancy_mean : exp.gamma, exp.eta_mean, kExp, 2.5);
  legend.push_back({kExp, exp.label + (exp.members > 1 ? " (mean)" : ""), core::Figure::LegendKind::Line});
  f.legend(legend);
  f.save(path);
}

void profile_figure(const std::string& path, const std::vector<KinematicResult>& ks) {
  std::vector<const std::vector<double>*> xs, ys;
  for (const auto& k : ks) {
    xs.push_back(&k.vx_norm);
    ys.push_back(&k.height_bd);
  }
  const auto [x0, x1] = core::padded_range(xs, false, 0.05);
  const auto [y0, y1] = core::padded_range(ys, false, 0.02);
  core::Figure f(x0, x1, y0, y1, 420, true, 520);
  f.title("Normalised horizontal velocity");
  f.axes("v#dx#u / v#dshear#u (1)", "height above the box floor (b#dd#u)", 1.0, true);
  std::vector<core::Figure::LegendEntry> legend;
  for (std::size_t i = 0; i < ks.size(); ++i) {
    const core::Rgb c =
        i == 0 && ks[i].label.find("(PIV)") != std::string::npos ? kExp : core::category_rgb(i);
    f.line(ks[i].vx_norm, ks[i].height_bd, c, 2.0);
    std::string text = ks[i].label;
    if (ks[i].fit.ok) {
      std::vector<double> fx, fy;
      for (double h = y0; h <= y1; h += (y1 - y0) / 200) {
        fy.push_back(h);
        fx.push_back(sigmoid(ks[i].fit, h));
      }
      f.line(fx, fy, c, 0.8);
      char buf[96];
      std::snprintf(buf, sizeof buf, " (sigmoid 10-90 %%: %.2f b_d)", sigmoid_width_10_90(ks[i].fit));
      text += buf;
    }
    legend.push_back({c, text, core::Figure::LegendKind::Line});
  }
  legend.push_back({{0, 0, 0}, "thin: sigmoid fits", core::Figure::LegendKind::Text});
  f.legend(legend);
  f.save(path);
}

bool widths_figure(const std::string& path, const std::vector<KinematicResult>& ks) {
  std::vector<double> ns, all;
  for (const auto& k : ks)
    if (k.beads_per_chain > 0) {
      ns.push_back(k.beads_per_chain);
      for (double w : k.widths_bd) all.push_back(w);
    }
  // A trend needs two chain lengths.
  if (std::set<double>(ns.begin(), ns.end()).size() < 2) return false;
  const auto [x0, x1] = core::padded_range({&ns}, false, 0.1);
  const auto [y0, y1] = core::padded_range({&all}, false, 0.1);
  core::Figure f(x0, x1, std::min(0.0, y0), y1, 520, true, 360);
  f.title("Shear-zone width against chain length (DEM wall view)");
  f.axes("beads per chain N", "mean zone width (b#dd#u)", 1.0, true);
  std::vector<core::Figure::LegendEntry> legend;
  for (int l = 0; l < 4; ++l) {
    std::vector<std::pair<double, double>> pts;
    for (const auto& k : ks)
      if (k.beads_per_chain > 0) pts.push_back({static_cast<double>(k.beads_per_chain), k.widths_bd[l]});
    std::sort(pts.begin(), pts.end());
    std::vector<double> x, y;
    for (const auto& p : pts) {
      x.push_back(p.first);
      y.push_back(p.second);
    }
    const core::Rgb c = core::category_rgb(static_cast<std::size_t>(l));
    f.line(x, y, c, 2.0);
    legend.push_back({c, std::to_string(static_cast<int>(100 * kLevels[l])) + " % of max",
                      core::Figure::LegendKind::Line});
  }
  f.legend(legend);
  f.save(path);
  return true;
}

// ---- HTML -----------------------------------------------------------------

std::string base64(const std::string& bytes) {
  static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const unsigned v = (static_cast<unsigned char>(bytes[i]) << 16) |
                       (static_cast<unsigned char>(bytes[i + 1]) << 8) |
                       static_cast<unsigned char>(bytes[i + 2]);
    out += {t[v >> 18], t[(v >> 12) & 63], t[(v >> 6) & 63], t[v & 63]};
  }
  if (i + 1 == bytes.size()) {
    const unsigned v = static_cast<unsigned char>(bytes[i]) << 16;
    out += {t[v >> 18], t[(v >> 12) & 63], '=', '='};
  } else if (i + 2 == bytes.size()) {
    const unsigned v =
        (static_cast<unsigned char>(bytes[i]) << 16) | (static_cast<unsigned char>(bytes[i + 1]) << 8);
    out += {t[v >> 18], t[(v >> 12) & 63], t[(v >> 6) & 63], '='};
  }
  return out;
}

std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot read '" + path + "'");
  return std::string(std::istreambuf_iterator<char>(in), {});
}

std::string esc(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<')
      o += "&lt;";
    else if (c == '>')
      o += "&gt;";
    else if (c == '&')
      o += "&amp;";
    else if (c == '"')
      o += "&quot;";
    else
      o += c;
  }
  return o;
}

std::string num(double v, const char* f = "%.4g") {
  if (!std::isfinite(v)) return "–";
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

std::string img(const std::string& png, const std::string& alt, const char* cls = "fig") {
  return "<figure><img class=\"" + std::string(cls) + "\" alt=\"" + esc(alt) +
         "\" src=\"data:image/png;base64," + base64(read_bytes(png)) + "\"><figcaption>" + esc(alt) +
         "</figcaption></figure>\n";
}

}  // namespace

std::string sha256_file(const std::string& path) {
  // Streamed: a DEM run with its snapshots can hold gigabytes.
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot read '" + path + "' to checksum it");
  std::unique_ptr<EVP_MD_CTX, void (*)(EVP_MD_CTX*)> ctx(EVP_MD_CTX_new(), EVP_MD_CTX_free);
  if (!ctx || EVP_DigestInit_ex(ctx.get(), EVP_sha256(), nullptr) != 1)
    throw InputError("cannot hash '" + path + "': OpenSSL has no SHA-256");
  std::vector<char> buf(1 << 20);
  while (in) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    const auto got = in.gcount();
    if (got > 0) EVP_DigestUpdate(ctx.get(), buf.data(), static_cast<std::size_t>(got));
  }
  if (in.bad()) throw InputError("cannot read '" + path + "' to checksum it");
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  EVP_DigestFinal_ex(ctx.get(), md, &len);
  std::string hex;
  char b[3];
  for (unsigned i = 0; i < len; ++i) {
    std::snprintf(b, sizeof b, "%02x", md[i]);
    hex += b;
  }
  return hex;
}

CompareResult run_compare(const CompareOptions& opt, const std::string& dir, bool force) {
  CompareOptions o = opt;
  if (o.dem_runs.empty()) throw ConfigError("compare: give at least one DEM run (--dem RUN.h5)");
  if (!(o.profile_strain_max > o.profile_strain_min) || !(o.zone_strain_max > o.zone_strain_min) ||
      !(o.gamma_max > 0))
    throw ConfigError("compare: the strain windows must be LO:HI with HI > LO, and --gamma-max > 0");
  // Read and check every input before anything is written.
  ExperimentOptions e = load_experiment(o.experiment);
  if (!o.experiment_piv.empty()) e.piv = o.experiment_piv;
  if (!e.images.empty() && e.piv.empty() && !o.curves_only)
    throw ConfigError(
        "experiment.images is set but nothing measured them: run 'shearlab compare', which does, "
        "or shearlab piv on the folder and name its file in experiment.piv");
  std::vector<ShearCurve> logs;
  for (const auto& p : e.sensor_logs) logs.push_back(read_sensor_log(p, e));
  if (o.zone_time_min_s != 0 || o.zone_time_max_s != 0) {
    // Lab minutes into shear strain, through the first log's own clock.
    const ShearCurve& l = logs.front();
    const double g0 = interpolate(l.time_s, l.gamma, l.time_s.front() + o.zone_time_min_s);
    const double g1 = interpolate(l.time_s, l.gamma, l.time_s.front() + o.zone_time_max_s);
    if (!(o.zone_time_max_s > o.zone_time_min_s) || !std::isfinite(g0) || !std::isfinite(g1))
      throw ConfigError("compare: --zone-time-s " + num(o.zone_time_min_s) + ":" + num(o.zone_time_max_s) +
                        " must be LO:HI within the sensor log '" + l.source + "' (" +
                        num(l.time_s.back() - l.time_s.front()) + " s long)");
    o.zone_strain_min = g0;
    o.zone_strain_max = g1;
  }
  std::vector<ShearCurve> runs;
  for (const auto& p : o.dem_runs) runs.push_back(read_dem_curve(p));
  if (!e.piv.empty() && !o.curves_only)
    core::require_input_file(e.piv, "the experiment's PIV file (experiment.piv)");
  if (!o.curves_only)
    for (const auto& p : o.dem_runs)
      if (!core::H5File::open(p).exists("/wall"))
        throw InputError(
            "DEM run '" + p +
            "' has no wall view (/wall) for the velocity profiles and shear zones: run it again with "
            "output.wall_every_strain > 0, or pass --curves-only to compare its curves alone");

  CompareResult res;
  const std::string html = dir + "/index.html", mjson = dir + "/metrics.json", mcsv = dir + "/metrics.csv";
  core::check_outputs({{dir, core::OutputKind::Folder, "-o"}});
  const std::vector<std::string> figs = {dir + "/eta_strain.png", dir + "/eta_dilatancy.png",
                                         dir + "/velocity_profiles.png", dir + "/zone_widths.png"};
  // No output may be an input, even with --force.
  std::vector<std::string> inputs = {o.experiment};
  inputs.insert(inputs.end(), e.sensor_logs.begin(), e.sensor_logs.end());
  if (!e.piv.empty() && !o.curves_only) inputs.push_back(e.piv);
  inputs.insert(inputs.end(), o.dem_runs.begin(), o.dem_runs.end());
  for (const auto& p : {html, mjson, mcsv}) core::guard_not_input(p, inputs);
  for (const auto& p : figs) core::guard_not_input(p, inputs);
  for (const auto& p : {html, mjson, mcsv}) core::guard_output(p, force);
  for (const auto& p : figs) core::guard_output(p, force);
  core::ensure_dir(dir);

  const CurveBand eb = average_curves(logs, e.name);
  const CurveBand db = average_curves(runs, "DEM");

  // Kinematics: the experiment's PIV, then each DEM run's wall view.
  // (--curves-only: none; otherwise every run has a wall view, checked above.)
  std::vector<KinematicResult> kin;
  if (!e.piv.empty() && !o.curves_only)
    kin.push_back(
        analyse(experiment_kinematics(e, logs.front()), o, dir + "/zones_experiment", res.warnings));
  for (std::size_t i = 0; i < o.dem_runs.size() && !o.curves_only; ++i) {
    const Kinematics k = dem_kinematics(o.dem_runs[i], o);
    if (k.pairs.empty()) {
      res.warnings.push_back(k.label + ": no wall-view frames in the profile and zone windows");
      continue;
    }
    kin.push_back(analyse(k, o, dir + "/zones_dem_" + std::to_string(i + 1), res.warnings));
  }

  curve_figure(figs[0], eb, runs, db, false);
  curve_figure(figs[1], eb, runs, db, true);
  res.figures = {figs[0], figs[1]};
  std::vector<KinematicResult> with_profile;
  for (const auto& k : kin)
    if (!k.vx_norm.empty()) with_profile.push_back(k);
  if (!with_profile.empty()) {
    profile_figure(figs[2], with_profile);
    res.figures.push_back(figs[2]);
  }
  if (widths_figure(figs[3], kin)) res.figures.push_back(figs[3]);

  // Metrics: each DEM run, and their mean, against the experiment.
  const KinematicResult* ek = (!e.piv.empty() && !kin.empty()) ? &kin.front() : nullptr;
  struct Row {
    std::string label;
    CurveMetrics c;
    double profile_rmse = kNaN, sigmoid_width_diff_bd = kNaN, width_diff_bd[4] = {kNaN, kNaN, kNaN, kNaN};
  };
  std::vector<Row> rows;
  auto kin_of = [&](const std::string& label) -> const KinematicResult* {
    for (const auto& k : kin)
      if (k.label == label) return &k;
    return nullptr;
  };
  for (const auto& r : runs) {
    Row row;
    row.label = r.label;
    row.c = compare_curves(eb, average_curves({r}, r.label), o.gamma_max);
    const KinematicResult* dk = kin_of(r.label);
    if (ek && dk && !ek->vx_norm.empty() && !dk->vx_norm.empty()) {
      double s = 0;
      std::size_t n = 0;
      for (std::size_t i = 0; i < ek->height_bd.size(); ++i) {
        const double d = interpolate(dk->height_bd, dk->vx_norm, ek->height_bd[i]);
        if (std::isfinite(d) && std::isfinite(ek->vx_norm[i])) {
          s += (d - ek->vx_norm[i]) * (d - ek->vx_norm[i]);
          ++n;
        }
      }
      row.profile_rmse = n ? std::sqrt(s / n) : kNaN;
      if (ek->fit.ok && dk->fit.ok)
        row.sigmoid_width_diff_bd = sigmoid_width_10_90(dk->fit) - sigmoid_width_10_90(ek->fit);
    }
    if (ek && dk)
      for (int l = 0; l < 4; ++l) row.width_diff_bd[l] = dk->widths_bd[l] - ek->widths_bd[l];
    rows.push_back(row);
  }
  if (runs.size() > 1) {
    Row row;
    row.label = "DEM mean";
    row.c = compare_curves(eb, db, o.gamma_max);
    rows.push_back(row);
  }

  core::Json mj;
  mj["experiment"] = e.name;
  mj["gamma_max"] = o.gamma_max;
  mj["profile_strain"] = {o.profile_strain_min, o.profile_strain_max};
  mj["zone_strain"] = {o.zone_strain_min, o.zone_strain_max};
  auto jnum = [](double v) { return std::isfinite(v) ? core::Json(v) : core::Json(nullptr); };
  for (const auto& r : rows) {
    core::Json j;
    j["dem"] = r.label;
    j["rmse_stress_ratio"] = jnum(r.c.rmse_eta);
    j["rmse_dilatancy"] = jnum(r.c.rmse_dilatancy);
    j["peak_stress_ratio_experiment"] = jnum(r.c.peak_eta_exp);
    j["peak_stress_ratio_dem"] = jnum(r.c.peak_eta_dem);
    j["peak_stress_ratio_difference"] = jnum(r.c.peak_eta_dem - r.c.peak_eta_exp);
    j["gamma_at_peak_difference"] = jnum(r.c.gamma_at_peak_dem - r.c.gamma_at_peak_exp);
    j["profile_rmse"] = jnum(r.profile_rmse);
    j["sigmoid_width_difference_bd"] = jnum(r.sigmoid_width_diff_bd);
    for (int l = 0; l < 4; ++l)
      j["zone_width_difference_bd_p" + std::to_string(static_cast<int>(100 * kLevels[l]))] =
          jnum(r.width_diff_bd[l]);
    mj["pairs"].push_back(j);
  }
  for (const auto& k : kin) {
    core::Json j;
    j["source"] = k.label;
    j["profile_pairs"] = k.profile_pairs;
    j["zone_pairs"] = k.zone_pairs;
    j["sigmoid_width_10_90_bd"] = jnum(k.fit.ok ? sigmoid_width_10_90(k.fit) : kNaN);
    j["max_abs_dvxdy"] = jnum(k.max_dvxdy);
    for (int l = 0; l < 4; ++l)
      j["zone_width_bd_p" + std::to_string(static_cast<int>(100 * kLevels[l]))] = jnum(k.widths_bd[l]);
    if (k.beads_per_chain > 0) j["beads_per_chain"] = k.beads_per_chain;
    mj["kinematics"].push_back(j);
  }
  mj["warnings"] = res.warnings;
  core::write_text_atomic(mjson, mj.dump(2) + "\n");
  std::ostringstream csv;
  csv << "dem,rmse_stress_ratio,rmse_dilatancy,peak_stress_ratio_difference,gamma_at_peak_difference,profile_"
         "rmse,"
         "sigmoid_width_difference_bd,zone_width_difference_bd_p30,zone_width_difference_bd_p50,"
         "zone_width_difference_bd_p70,zone_width_difference_bd_p90\n";
  for (const auto& r : rows) {
    auto c = [](double v) { return std::isfinite(v) ? num(v, "%.6g") : std::string("nan"); };
    csv << r.label << "," << c(r.c.rmse_eta) << "," << c(r.c.rmse_dilatancy) << ","
        << c(r.c.peak_eta_dem - r.c.peak_eta_exp) << "," << c(r.c.gamma_at_peak_dem - r.c.gamma_at_peak_exp)
        << "," << c(r.profile_rmse) << "," << c(r.sigmoid_width_diff_bd);
    for (double w : r.width_diff_bd) csv << "," << c(w);
    csv << "\n";
  }
  core::write_text_atomic(mcsv, csv.str());

  // The page: self-contained (figures inline), no network, one script that
  // marks images that failed to decode (read by the test).
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>shearlab compare: "
    << esc(e.name)
    << "</title>\n<style>body{font-family:DejaVu Sans,sans-serif;max-width:1200px;margin:2em auto;color:#222}"
       "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:3px "
       "8px;text-align:right}"
       "th{background:#eee}td:first-child,th:first-child{text-align:left}figure{display:inline-block;margin:"
       "0.5em}"
       "img.fig{max-width:100%;border:1px solid "
       "#ddd}img.zone{max-width:560px}pre{background:#f6f6f6;padding:0.5em;overflow-x:auto;"
       "font-size:80%}.warn{color:#a40}</style></head>\n<body>\n";
  h << "<h1>" << esc(e.name) << " against DEM</h1>\n<section id=\"inputs\"><h2>Inputs</h2><ul>\n";
  for (const auto& l : logs)
    h << "<li>sensor log <code>" << esc(l.source) << "</code>: " << l.gamma.size() << " rows, gamma up to "
      << num(l.gamma.back(), "%.3f") << "</li>\n";
  if (!e.piv.empty()) h << "<li>experiment PIV <code>" << esc(e.piv) << "</code></li>\n";
  for (const auto& r : runs)
    h << "<li>DEM run <code>" << esc(r.source) << "</code>: gamma up to " << num(r.gamma.back(), "%.3f")
      << "</li>\n";
  h << "</ul>\n";
  for (const auto& w : res.warnings) h << "<p class=\"warn\">warning: " << esc(w) << "</p>\n";
  h << "</section>\n<section id=\"curves\"><h2>Stress ratio and dilatancy</h2>\n"
    << img(figs[0], "Stress ratio against shear strain: experiment (mean +- std over its repeats) and DEM")
    << img(figs[1], "Stress ratio against dilatancy") << "</section>\n";
  h << "<section id=\"kinematics\"><h2>Velocity profiles</h2>\n";
  if (!with_profile.empty())
    h << img(figs[2], "vx / v_shear over the height, middle third of the width, gamma " +
                          num(o.profile_strain_min) + " - " + num(o.profile_strain_max));
  h << "<table class=\"kinematics\"><tr><th>source</th><th>profile pairs</th><th>sigmoid 10-90 % width "
       "(b_d)</th>"
       "<th>zone pairs</th><th>max |dVx/dy|</th><th>30 %</th><th>50 %</th><th>70 %</th><th>90 % width "
       "(b_d)</th></tr>\n";
  for (const auto& k : kin) {
    h << "<tr><td>" << esc(k.label) << "</td><td>" << k.profile_pairs << "</td><td>"
      << num(k.fit.ok ? sigmoid_width_10_90(k.fit) : kNaN) << "</td><td>" << k.zone_pairs << "</td><td>"
      << num(k.max_dvxdy) << "</td>";
    for (double w : k.widths_bd) h << "<td>" << num(w) << "</td>";
    h << "</tr>\n";
  }
  h << "</table></section>\n<section id=\"zones\"><h2>Shear zones</h2>\n";
  for (const auto& k : kin)
    if (!k.zone_png.empty()) h << img(k.zone_png, "Shear zones and dominant ZELs: " + k.label, "fig zone");
  if (std::find(res.figures.begin(), res.figures.end(), figs[3]) != res.figures.end())
    h << img(figs[3], "Zone widths against N");
  h << "</section>\n<section id=\"metrics\"><h2>Metrics</h2>\n<table class=\"metrics\"><tr><th>DEM</th>"
       "<th>RMSE eta</th><th>RMSE dilatancy</th><th>peak eta DEM - exp</th><th>gamma at peak DEM - exp</th>"
       "<th>profile RMSE</th><th>sigmoid width diff (b_d)</th><th>30 %</th><th>50 %</th><th>70 %</th>"
       "<th>90 % width diff (b_d)</th></tr>\n";
  for (const auto& r : rows) {
    h << "<tr><td>" << esc(r.label) << "</td><td>" << num(r.c.rmse_eta) << "</td><td>"
      << num(r.c.rmse_dilatancy) << "</td><td>" << num(r.c.peak_eta_dem - r.c.peak_eta_exp) << "</td><td>"
      << num(r.c.gamma_at_peak_dem - r.c.gamma_at_peak_exp) << "</td><td>" << num(r.profile_rmse)
      << "</td><td>" << num(r.sigmoid_width_diff_bd) << "</td>";
    for (double w : r.width_diff_bd) h << "<td>" << num(w) << "</td>";
    h << "</tr>\n";
  }
  h << "</table><p>Curves over gamma 0 - " << num(o.gamma_max) << "; also in <code>metrics.json</code> and "
    << "<code>metrics.csv</code>.</p></section>\n";
  h << "<section id=\"provenance\"><h2>Provenance</h2>\n<p>shearlab " << esc(core::code_version())
    << "</p>\n";
  if (!o.command.empty()) h << "<p>command:</p><pre>" << esc(o.command) << "</pre>\n";
  h << "<table class=\"inputs\"><tr><th>input</th><th>SHA-256</th></tr>\n";
  for (const auto& p : inputs)
    h << "<tr><td>" << esc(p) << "</td><td><code>" << sha256_file(p) << "</code></td></tr>\n";
  h << "</table>\n<p>experiment configuration:</p><pre>" << esc(to_json(e).dump(2)) << "</pre>\n";
  for (const auto& p : o.dem_runs) {
    const core::H5File f = core::H5File::open(p);
    h << "<p>DEM configuration of <code>" << esc(core::file_name(p)) << "</code>:</p><pre>"
      << esc(f.has_attr("/", "config_json") ? core::Json::parse(f.attr_string("/", "config_json")).dump(2)
                                            : std::string("(none)"))
      << "</pre>\n";
  }
  // One script, no network: on load it marks images that failed to decode
  // and where each figure lies (read by the report's test in Chromium).
  h << "</section>\n<script>window.addEventListener('load',function(){var n=0;"
       "document.querySelectorAll('img').forEach(function(i){if(!i.complete||i.naturalWidth===0)n++;"
       "var r=i.getBoundingClientRect();i.setAttribute('data-rect',[Math.round(r.left+window.scrollX),"
       "Math.round(r.top+window.scrollY),Math.round(r.width),Math.round(r.height)].join(','));});"
       "document.body.setAttribute('data-broken-images',String(n));document.body.setAttribute('data-height',"
       "String(document.documentElement.scrollHeight));});</script>\n</body></html>\n";
  core::write_text_atomic(html, h.str());
  res.index_html = html;
  res.metrics_json = mjson;
  res.metrics_csv = mcsv;
  return res;
}

}  // namespace shearlab::compare
