// `shearlab dem sweep --analyze`: dem analyze on every finished case of a
// sweep folder, then the paper's micromechanics across runs (link tension
// against N normalised by N = 12, the shear-zone width against N, the
// tension's heterogeneity along the region, the Z_nc relation and the
// rotation symmetry per N, the REV split per N) in micromechanics.csv and
// figures (docs/dem.md, "Micromechanics across a sweep").
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "analyze_figures.hpp"
#include "shearlab/core/csv.hpp"
#include "shearlab/core/error.hpp"
#include "shearlab/core/fs.hpp"
#include "shearlab/core/plot.hpp"
#include "shearlab/dem/analyze.hpp"

namespace shearlab::dem {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int kW = 420, kH = 300;

/// Rows of a table whose column `key` equals value.
std::vector<std::size_t> rows_where(const core::CsvTable& t, const std::string& key, double value,
                                    const std::string& where) {
  std::vector<std::size_t> r;
  const auto& c = t.column(key, where);
  for (std::size_t i = 0; i < c.size(); ++i)
    if (c[i] == value) r.push_back(i);
  return r;
}

/// Mean tension of the tensile links over the profile bins with along in
/// [lo, hi] (weighted by their tensile links).
double tension_over(const core::CsvTable& p, const std::vector<std::size_t>& rows, double lo, double hi,
                    const std::string& where) {
  const auto &a0 = p.column("along_lo", where), &a1 = p.column("along_hi", where),
             &n = p.column("links", where), &fr = p.column("tensile_fraction", where),
             &t = p.column("link_mean_tension_N", where);
  double s = 0, w = 0;
  for (auto r : rows) {
    const double mid = 0.5 * (a0[r] + a1[r]);
    if (mid < lo || mid > hi) continue;
    const double k = n[r] * fr[r];
    if (!(k > 0) || !std::isfinite(t[r])) continue;
    s += k * t[r];
    w += k;
  }
  return w > 0 ? s / w : kNaN;
}

struct CaseResult {
  SweepCase c;
  double g0 = kNaN, g1 = kNaN;  // initial and terminal strain
  std::map<std::string, double> v;
  std::vector<double> rev_along, rev_frictional_kPa, rev_link_kPa;
  std::vector<double> znc, znc_force_N;  // terminal: mean adjacent link force per Z_nc
};

CaseResult collect(const SweepCase& c, const std::string& adir) {
  CaseResult r;
  r.c = c;
  const std::string w = c.stem + " analysis";
  const auto sum = core::read_csv(adir + "/summary.csv");
  if (sum.rows() == 0)
    throw InputError("'" + adir + "/summary.csv' is empty: analyze " + c.stem + " again (--force)");
  const std::size_t i0 = 0, i1 = sum.rows() - 1;
  const auto& g = sum.column("shear_strain", w);
  r.g0 = g[i0];
  r.g1 = g[i1];
  for (const char* k : {"region_link_mean_force_N", "region_link_mean_tension_N", "region_tensile_fraction",
                        "region_z_nc", "region_packing_fraction", "persistence_length_d"}) {
    r.v[std::string(k) + "@initial"] = sum.column(k, w)[i0];
    r.v[std::string(k) + "@terminal"] = sum.column(k, w)[i1];
  }
  for (const char* k :
       {"rotation_asymmetry", "rotation_centroid", "rotation_mean_rad", "total_zz_over_platen",
        "zone_width_30_d", "zone_width_50_d", "zone_width_70_d", "zone_width_90_d"})
    if (sum.find(k) >= 0) r.v[std::string(k) + "@terminal"] = sum.column(k, w)[i1];
  const auto prof = core::read_csv(adir + "/profiles.csv");
  for (const auto& [name, gg] : {std::pair<const char*, double>{"initial", r.g0}, {"terminal", r.g1}}) {
    const auto rows = rows_where(prof, "shear_strain", gg, w);
    const double a = tension_over(prof, rows, 0.0, 0.2, w), b = tension_over(prof, rows, 0.8, 1.0, w);
    r.v[std::string("tension_start_N@") + name] = a;
    r.v[std::string("tension_end_N@") + name] = b;
    r.v[std::string("tension_start_over_end@") + name] = a / b;
  }
  // Z_nc relation: the beads-weighted slope of the adjacent link force
  const auto znc = core::read_csv(adir + "/znc.csv");
  {
    const auto rows = rows_where(znc, "shear_strain", r.g1, w);
    const auto &z = znc.column("z_nc", w), &n = znc.column("beads", w),
               &f = znc.column("mean_adjacent_link_force_N", w);
    double sw = 0, sz = 0, sf = 0;
    for (auto k : rows) {
      sw += n[k];
      sz += n[k] * z[k];
      sf += n[k] * f[k];
    }
    double szz = 0, szf = 0;
    for (auto k : rows) {
      szz += n[k] * (z[k] - sz / sw) * (z[k] - sz / sw);
      szf += n[k] * (z[k] - sz / sw) * (f[k] - sf / sw);
    }
    r.v["znc_slope_N@terminal"] = sw > 0 && szz > 0 ? szf / szz : kNaN;
    for (auto k : rows)
      if (n[k] >= 10) {  // a mean over fewer beads is noise
        r.znc.push_back(z[k]);
        r.znc_force_N.push_back(f[k]);
      }
  }
  const auto rev = core::read_csv(adir + "/rev.csv");
  {
    const auto rows = rows_where(rev, "shear_strain", r.g1, w);
    const auto &a = rev.column("along", w), &fr = rev.column("frictional_zz_Pa", w),
               &lk = rev.column("link_zz_Pa", w);
    for (auto k : rows) {
      r.rev_along.push_back(a[k]);
      r.rev_frictional_kPa.push_back(fr[k] * 1e-3);
      r.rev_link_kPa.push_back(lk[k] * 1e-3);
    }
    if (!rows.empty()) {
      r.v["frictional_zz_start_Pa@terminal"] = fr[rows.front()];
      r.v["frictional_zz_end_Pa@terminal"] = fr[rows.back()];
      r.v["link_zz_start_Pa@terminal"] = lk[rows.front()];
      r.v["link_zz_end_Pa@terminal"] = lk[rows.back()];
    }
  }
  return r;
}

std::pair<double, double> finite_range(const std::vector<std::vector<double>>& vs, bool zero) {
  std::vector<const std::vector<double>*> p;
  for (const auto& v : vs) p.push_back(&v);
  return core::padded_range(p, zero, 0.08);
}

}  // namespace

SweepAnalysisOutputs analyze_sweep(const std::vector<SweepCase>& cases, const std::string& dir,
                                   const AnalyzeOptions& o) {
  o.validate();
  if (cases.empty()) throw InputError("no finished runs in '" + dir + "' to analyze");
  SweepAnalysisOutputs out;
  std::vector<CaseResult> res;
  for (const auto& c : cases) {
    if (!core::file_exists(c.h5_path)) continue;  // unfinished
    const std::string adir = dir + "/analysis/" + c.stem;
    if (o.force || !core::file_exists(adir + "/summary.csv")) {
      if (!o.quiet) std::fprintf(stderr, "[sweep] analyze %s\n", c.stem.c_str());
      AnalyzeOptions oc = o;
      oc.force = true;  // a folder without its summary is an interrupted analysis
      analyze_run(c.h5_path, adir, oc);
      ++out.analyzed;
    }
    res.push_back(collect(c, adir));
  }
  if (res.empty()) throw InputError("no finished runs in '" + dir + "' to analyze (no <stem>.h5)");
  // normalise the mean link force by the N = 12 terminal mean at the same sigma
  std::map<double, std::pair<double, int>> n12;
  for (const auto& r : res)
    if (r.c.beads_per_chain == 12) {
      auto& e = n12[r.c.normal_stress_kPa];
      e.first += r.v.at("region_link_mean_force_N@terminal");
      ++e.second;
    }
  const std::vector<std::string> figures = {"region_link_mean_force_N@initial",
                                            "region_link_mean_force_N@terminal",
                                            "link_force_normalised@initial",
                                            "link_force_normalised@terminal",
                                            "region_link_mean_tension_N@initial",
                                            "region_link_mean_tension_N@terminal",
                                            "region_tensile_fraction@terminal",
                                            "tension_start_N@initial",
                                            "tension_end_N@initial",
                                            "tension_start_over_end@initial",
                                            "tension_start_N@terminal",
                                            "tension_end_N@terminal",
                                            "tension_start_over_end@terminal",
                                            "znc_slope_N@terminal",
                                            "region_z_nc@terminal",
                                            "rotation_mean_rad@terminal",
                                            "rotation_centroid@terminal",
                                            "rotation_asymmetry@terminal",
                                            "zone_width_30_d@terminal",
                                            "zone_width_50_d@terminal",
                                            "zone_width_70_d@terminal",
                                            "zone_width_90_d@terminal",
                                            "frictional_zz_start_Pa@terminal",
                                            "frictional_zz_end_Pa@terminal",
                                            "link_zz_start_Pa@terminal",
                                            "link_zz_end_Pa@terminal",
                                            "total_zz_over_platen@terminal",
                                            "persistence_length_d@terminal",
                                            "region_packing_fraction@terminal"};
  for (auto& r : res) {
    const auto it = n12.find(r.c.normal_stress_kPa);
    const double ref = it == n12.end() ? kNaN : it->second.first / it->second.second;
    r.v["link_force_normalised@initial"] = r.v.at("region_link_mean_force_N@initial") / std::abs(ref);
    r.v["link_force_normalised@terminal"] = r.v.at("region_link_mean_force_N@terminal") / std::abs(ref);
  }
  core::CsvTable t;
  t.header = {"N", "normal_stress_kPa", "seed", "strain_initial", "strain_terminal"};
  for (const auto& f : figures) {
    std::string h = f;
    std::replace(h.begin(), h.end(), '@', '_');
    t.header.push_back(h);
  }
  t.columns.assign(t.header.size(), {});
  for (const auto& r : res) {
    std::vector<double> row = {static_cast<double>(r.c.beads_per_chain), r.c.normal_stress_kPa,
                               static_cast<double>(r.c.seed), r.g0, r.g1};
    for (const auto& f : figures) {
      const auto it = r.v.find(f);
      row.push_back(it == r.v.end() ? kNaN : it->second);
    }
    for (std::size_t k = 0; k < row.size(); ++k) t.columns[k].push_back(row[k]);
  }
  out.csv = dir + "/micromechanics.csv";
  core::write_csv(out.csv, t);

  // Figures against N, one line per sigma (seed 1: the first of each case)
  std::vector<double> stresses;
  for (const auto& r : res)
    if (std::find(stresses.begin(), stresses.end(), r.c.normal_stress_kPa) == stresses.end())
      stresses.push_back(r.c.normal_stress_kPa);
  std::sort(stresses.begin(), stresses.end());
  auto series = [&](double sigma, const std::string& fig) {
    std::vector<double> x, y;
    for (const auto& r : res)
      if (r.c.normal_stress_kPa == sigma && r.c.seed == 1) {
        x.push_back(r.c.beads_per_chain);
        y.push_back(r.v.count(fig) ? r.v.at(fig) : kNaN);
      }
    return std::pair{x, y};
  };
  double nmax = 1;
  for (const auto& r : res) nmax = std::max(nmax, static_cast<double>(r.c.beads_per_chain));
  auto panel = [&](const std::vector<std::string>& figs, const std::vector<std::string>& labels,
                   const std::string& title, const std::string& ylabel, bool zero) {
    std::vector<std::vector<double>> ys;
    for (double s : stresses)
      for (const auto& f : figs) ys.push_back(series(s, f).second);
    const auto yr = finite_range(ys, zero);
    core::Figure fig(0, nmax * 1.05, yr.first, yr.second, kW, true, kH);
    fig.title(title);
    fig.axes("N (beads per chain)", ylabel, 1.0, true);
    std::vector<core::Figure::LegendEntry> legend;
    std::size_t k = 0;
    for (double s : stresses)
      for (std::size_t q = 0; q < figs.size(); ++q, ++k) {
        const auto [x, y] = series(s, figs[q]);
        const core::Rgb c = core::category_rgb(k);
        fig.line(x, y, c, 2.0);
        legend.push_back({c, format_kpa(s) + " kPa" + (labels[q].empty() ? "" : ", " + labels[q]),
                          core::Figure::LegendKind::Line});
      }
    fig.legend(legend);
    return fig;
  };
  const auto a =
      panel({"link_force_normalised@initial", "link_force_normalised@terminal"}, {"initial", "terminal"},
            "(a) mean link force / |N = 12 terminal|", "normalised (> 0 compressive)", false);
  const auto b = panel({"zone_width_30_d@terminal", "zone_width_50_d@terminal"}, {"30 %", "50 %"},
                       "(f) shear-zone width", "width (bead diameters)", true);
  const auto c = panel({"tension_start_over_end@terminal"}, {""}, "(h) tension near L/L#d0#u = 0 / near 1",
                       "ratio (terminal)", true);
  const auto d = panel({"rotation_asymmetry@terminal"}, {""}, "(j) rotation asymmetry (0 symmetric)",
                       "(R#d1#u - R#d2#u) / (R#d1#u + R#d2#u)", false);
  const auto e = panel({"znc_slope_N@terminal"}, {""}, "(i) d(adjacent link force)/dZ#dnc#u",
                       "N per contact (< 0: more tensile)", false);
  const auto f = panel({"link_zz_start_Pa@terminal", "link_zz_end_Pa@terminal"}, {"start", "end"},
                       "(k) link σ#dzz#u at the region's ends", "Pa", false);
  out.pngs.push_back(dir + "/micromechanics.png");
  core::save_panels({&a, &b, &c, &d, &e, &f}, 3, out.pngs.back());

  // (k) the REV split along the region per N, at the highest sigma
  const double sig = stresses.back();
  std::vector<std::vector<double>> fr, lk;
  for (const auto& r : res)
    if (r.c.normal_stress_kPa == sig && r.c.seed == 1) {
      fr.push_back(r.rev_frictional_kPa);
      lk.push_back(r.rev_link_kPa);
    }
  const auto fr_r = finite_range(fr, true), lk_r = finite_range(lk, false);
  core::Figure pf(0, 1, fr_r.first, fr_r.second, kW, true, kH),
      pl(0, 1, lk_r.first, lk_r.second, kW, true, kH);
  pf.title("frictional σ#dzz#u along the region, " + format_kpa(sig) + " kPa");
  pf.axes("L/L#d0#u", "kPa (compression > 0)", 1.0, true);
  pl.title("link σ#dzz#u along the region");
  pl.axes("L/L#d0#u", "kPa (< 0 tensile)", 1.0, true);
  std::vector<core::Figure::LegendEntry> legend;
  std::size_t k = 0;
  for (const auto& r : res)
    if (r.c.normal_stress_kPa == sig && r.c.seed == 1) {
      const core::Rgb col = core::category_rgb(k++);
      pf.line(r.rev_along, r.rev_frictional_kPa, col, 2.0);
      pl.line(r.rev_along, r.rev_link_kPa, col, 2.0);
      legend.push_back({col, "N = " + std::to_string(r.c.beads_per_chain), core::Figure::LegendKind::Line});
    }
  pl.legend(legend);
  out.pngs.push_back(dir + "/rev_split.png");
  core::save_panels({&pf, &pl}, 2, out.pngs.back());

  // (i) the adjacent link force against Z_nc per N, at the highest sigma
  std::vector<std::vector<double>> zx, zy;
  for (const auto& r : res)
    if (r.c.normal_stress_kPa == sig && r.c.seed == 1 && !r.znc.empty()) {
      zx.push_back(r.znc);
      zy.push_back(r.znc_force_N);
    }
  if (!zx.empty()) {
    const auto xr = finite_range(zx, true), yr = finite_range(zy, false);
    core::Figure pz(0, xr.second, std::min(yr.first, 0.0), std::max(yr.second, 0.0), kW, true, kH);
    pz.title("adjacent link force against Z#dnc#u, " + format_kpa(sig) + " kPa, terminal");
    pz.axes("Z#dnc#u (frictional contacts)", "mean adjacent link force (N; < 0 tensile)", 1.0, true);
    pz.line({0, xr.second}, {0, 0}, {120, 120, 120}, 1.0);
    std::vector<core::Figure::LegendEntry> zl;
    std::size_t q = 0;
    for (const auto& r : res)
      if (r.c.normal_stress_kPa == sig && r.c.seed == 1 && !r.znc.empty()) {
        const core::Rgb col = core::category_rgb(q++ + 1);
        pz.line(r.znc, r.znc_force_N, col, 2.0);
        zl.push_back({col, "N = " + std::to_string(r.c.beads_per_chain), core::Figure::LegendKind::Line});
      }
    pz.legend(zl);
    out.pngs.push_back(dir + "/znc_by_N.png");
    pz.save(out.pngs.back());
  }
  out.cases = res.size();
  return out;
}

}  // namespace shearlab::dem
