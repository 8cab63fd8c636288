#include "shearlab/dem/sweep.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <regex>
#include <set>

#include "shearlab/core/csv.hpp"
#include "shearlab/core/error.hpp"
#include "shearlab/core/fields.hpp"
#include "shearlab/core/fs.hpp"
#include "shearlab/core/hdf5.hpp"
#include "shearlab/core/plot.hpp"

namespace shearlab::dem {
namespace {

namespace fs = std::filesystem;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Panel size: the grid's cells are all alike, so one figure's panels compare.
constexpr int kPanelPlotWidthPx = 420;
constexpr int kPanelPlotHeightPx = 300;

template <class T>
std::vector<T> unique_in_order(const std::vector<T>& v) {
  std::vector<T> out;
  for (const T& x : v)
    if (std::find(out.begin(), out.end(), x) == out.end()) out.push_back(x);
  return out;
}

std::string format_double(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

// True if path starts with the HDF5 signature (so a stray file of that name
// is not handed to the HDF5 library).
bool is_hdf5(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char b[8] = {};
  return in.read(b, 8) && std::string(b, 8) == std::string("\x89HDF\r\n\x1a\n", 8);
}

// The series of one case as read from its CSV: only the columns used here;
// absent optional columns are all-NaN.
struct Series {
  std::vector<double> strain, eta, dilatancy, packing, inertial;
};

Series read_series(const SweepCase& c) {
  if (!core::file_exists(c.csv_path))
    throw InputError("'" + c.csv_path + "' is missing: rerun the sweep for N = " +
                     std::to_string(c.beads_per_chain) + ", " + format_kpa(c.normal_stress_kPa) + " kPa");
  const core::CsvTable t = core::read_csv(c.csv_path);
  if (t.rows() == 0)
    throw InputError("'" + c.csv_path + "' has no rows: delete it and its .h5, then rerun the sweep");
  Series s;
  s.strain = t.column("shear_strain", c.csv_path);
  s.eta = t.column("stress_ratio", c.csv_path);
  auto optional = [&](const char* name) {
    return t.find(name) >= 0 ? t.column(name, c.csv_path) : std::vector<double>(t.rows(), kNaN);
  };
  s.dilatancy = optional("dilatancy");
  s.packing = optional("packing_fraction");
  s.inertial = optional("inertial_number");
  return s;
}

// Linear interpolation of y at x = x0 along a series increasing in x,
// skipping non-finite points; NaN if the series does not reach x0. A point
// within 1e-4 x0 of x0 is x0: the last row of a run lies where its step
// count ends, a step's strain (~1e-6) short of the target.
double interpolate_at(const std::vector<double>& x, const std::vector<double>& y, double x0) {
  const double tol = 1e-4 * std::abs(x0);
  double xa = kNaN, ya = kNaN;
  for (std::size_t k = 0; k < x.size(); ++k) {
    if (!std::isfinite(x[k]) || !std::isfinite(y[k])) continue;
    if (std::abs(x[k] - x0) <= tol) return y[k];
    if (x[k] >= x0) {
      if (x[k] == x0 || !std::isfinite(xa)) return x[k] == x0 ? y[k] : kNaN;
      return ya + (y[k] - ya) * (x0 - xa) / (x[k] - xa);
    }
    xa = x[k];
    ya = y[k];
  }
  return kNaN;
}

SweepRow row_from_series(const SweepCase& c, const Series& s, double hardening_from_strain) {
  SweepRow r;
  r.beads_per_chain = c.beads_per_chain;
  r.normal_stress_kPa = c.normal_stress_kPa;
  r.seed = c.seed;
  r.beads = kNaN;
  r.wall_s = kNaN;
  r.packing_fraction = s.packing.empty() ? kNaN : s.packing.front();
  r.peak_stress_ratio = r.strain_at_peak = r.final_strain = r.final_stress_ratio = kNaN;
  for (std::size_t k = 0; k < s.eta.size(); ++k) {
    if (!std::isfinite(s.eta[k]) || !std::isfinite(s.strain[k])) continue;
    if (!(s.eta[k] <= r.peak_stress_ratio)) {  // also replaces the initial NaN
      r.peak_stress_ratio = s.eta[k];
      r.strain_at_peak = s.strain[k];
    }
    r.final_strain = s.strain[k];
    r.final_stress_ratio = s.eta[k];
  }
  r.hardening = r.final_stress_ratio - interpolate_at(s.strain, s.eta, hardening_from_strain);
  r.stress_ratio_at_0_2 = interpolate_at(s.strain, s.eta, 0.2);
  r.final_dilatancy = r.max_dilatancy = kNaN;
  for (double d : s.dilatancy)
    if (std::isfinite(d)) {
      r.final_dilatancy = d;
      if (!(d <= r.max_dilatancy)) r.max_dilatancy = d;
    }
  r.max_inertial_number = kNaN;
  for (double i : s.inertial)
    if (std::isfinite(i) && !(i <= r.max_inertial_number)) r.max_inertial_number = i;
  if (core::file_exists(c.summary_path)) {
    const core::Json j = core::load_json_file(c.summary_path);
    if (j.contains("beads") && j["beads"].is_number()) r.beads = j["beads"].get<double>();
    if (j.contains("wall_s") && j["wall_s"].is_number()) r.wall_s = j["wall_s"].get<double>();
  } else if (is_hdf5(c.h5_path)) {
    // A run made without the sweep (shearlab dem run): the same figures
    // from the attributes run_direct_shear() writes.
    const auto f = core::H5File::open(c.h5_path);
    if (f.has_attr("/info", "beads")) r.beads = f.attr_double("/info", "beads");
    if (f.has_attr("/direct_shear", "wall_s_this_invocation"))
      r.wall_s = f.attr_double("/direct_shear", "wall_s_this_invocation");
  }
  return r;
}

void write_case_summary(const SweepCase& c, const DirectShearSummary& s) {
  core::Json j;
  j["beads_per_chain"] = c.beads_per_chain;
  j["normal_stress_kPa"] = c.normal_stress_kPa;
  j["seed"] = c.seed;
  j["beads"] = s.beads;
  j["packing_fraction"] = s.packing_fraction;
  j["height_m"] = s.height_m;
  j["normal_stress_Pa"] = s.normal_stress_Pa;
  j["max_stress_error"] = s.max_stress_error;
  j["max_inertial_number"] = s.max_inertial_number;
  j["escaped"] = s.escaped;
  j["final_strain"] = s.final_strain;
  j["peak_stress_ratio"] = s.peak_stress_ratio;
  j["final_stress_ratio"] = s.final_stress_ratio;
  j["wall_s"] = s.run.wall_s;
  j["steps"] = s.run.steps;
  j["final_step"] = s.run.final_step;
  j["resumed"] = s.run.resumed;
  j["warnings"] = s.warnings;
  core::write_text_atomic(c.summary_path, j.dump(2) + "\n");
}

// Range of the finite values of all series, padded by pad (fraction of the
// span) on each side.
std::pair<double, double> padded_range(const std::vector<const std::vector<double>*>& series, double pad) {
  std::vector<double> all;
  for (const auto* s : series) all.insert(all.end(), s->begin(), s->end());
  auto [lo, hi] = core::auto_range(all);
  const double span = hi - lo;
  return {lo - pad * span, hi + pad * span};
}

// The order of cases everywhere: N, then sigma, then seed.
bool case_before(const SweepCase& a, const SweepCase& b) {
  if (a.beads_per_chain != b.beads_per_chain) return a.beads_per_chain < b.beads_per_chain;
  return a.normal_stress_kPa != b.normal_stress_kPa ? a.normal_stress_kPa < b.normal_stress_kPa
                                                    : a.seed < b.seed;
}

struct Panel {
  int beads_per_chain;
  /// Indices into the case list: one group per sigma (ascending), the
  /// seeds of that (N, sigma) in each.
  std::vector<std::vector<std::size_t>> groups;
};

/// The mean curve of a group's seeds and its std, row by row over the rows
/// all of them have (the rows sit at the same strains): x and eta means,
/// eta's sample std (NaN for one seed).
struct MeanCurve {
  std::vector<double> x, eta, eta_std;
};

MeanCurve mean_curve(const std::vector<Series>& series, const std::vector<std::size_t>& group,
                     std::vector<double> Series::*x_of) {
  std::size_t rows = std::numeric_limits<std::size_t>::max();
  for (std::size_t k : group) rows = std::min({rows, series[k].eta.size(), (series[k].*x_of).size()});
  MeanCurve m;
  for (std::size_t i = 0; i < rows; ++i) {
    std::vector<double> xs, es;
    for (std::size_t k : group) {
      xs.push_back((series[k].*x_of)[i]);
      es.push_back(series[k].eta[i]);
    }
    // A row is drawn only where every seed has it (no mean of a subset).
    const bool all = std::all_of(xs.begin(), xs.end(), [](double v) { return std::isfinite(v); }) &&
                     std::all_of(es.begin(), es.end(), [](double v) { return std::isfinite(v); });
    const auto ms = mean_and_std(es);
    m.x.push_back(all ? mean_and_std(xs).first : kNaN);
    m.eta.push_back(all ? ms.first : kNaN);
    m.eta_std.push_back(all ? ms.second : kNaN);
  }
  return m;
}

// Grid of panels: one row up to 3, 2 x 2 for 4 (as the paper's Figs. 2-3),
// else 3 per row.
int grid_columns(std::size_t panels) {
  if (panels <= 3) return static_cast<int>(panels);
  return panels == 4 ? 2 : 3;
}

// One figure: a panel per N (PLplot subpages), x from x_of, y = eta, a
// coloured line per sigma; with several seeds the line is their mean, with
// a +-1 std band of eta when band is set. The axis ranges are shared by
// all panels.
void draw_figure(const std::vector<SweepCase>& cases, const std::vector<Series>& series,
                 const std::vector<Panel>& panels, const std::vector<double>& stresses,
                 std::vector<double> Series::*x_of, bool band, std::pair<double, double> x_range,
                 std::pair<double, double> y_range, const std::string& xlabel, const std::string& output) {
  std::vector<core::Figure> figures;
  for (const Panel& p : panels) {
    core::Figure fig(x_range.first, x_range.second, y_range.first, y_range.second, kPanelPlotWidthPx, true,
                     kPanelPlotHeightPx);
    fig.title("N = " + std::to_string(p.beads_per_chain));
    fig.axes(xlabel, "stress ratio η = τ/σ#dn#u", 1.0, true);
    std::vector<core::Figure::LegendEntry> legend = {{{0, 0, 0}, "σ#dn#u", core::Figure::LegendKind::Text}};
    for (const auto& group : p.groups) {
      const SweepCase& c = cases[group.front()];
      const auto rank = static_cast<std::size_t>(
          std::find(stresses.begin(), stresses.end(), c.normal_stress_kPa) - stresses.begin());
      // a colour per stress by its rank, so a stress keeps it in every panel
      const core::Rgb colour = core::category_rgb(rank);
      std::string label = format_kpa(c.normal_stress_kPa) + " kPa";
      if (group.size() == 1) {
        fig.line(series[group.front()].*x_of, series[group.front()].eta, colour, 2.0);
      } else {
        const MeanCurve m = mean_curve(series, group, x_of);
        if (band) {
          std::vector<double> lo(m.eta.size()), hi(m.eta.size());
          for (std::size_t i = 0; i < m.eta.size(); ++i) {
            lo[i] = m.eta[i] - m.eta_std[i];
            hi[i] = m.eta[i] + m.eta_std[i];
          }
          fig.band(m.x, lo, hi, colour, 0.25);
        }
        fig.line(m.x, m.eta, colour, 2.0);
        label += ", mean of " + std::to_string(group.size()) + (band ? " ± 1 std" : "");
      }
      legend.push_back({colour, label, core::Figure::LegendKind::Line});
    }
    fig.legend(legend);
    figures.push_back(std::move(fig));
  }
  std::vector<const core::Figure*> pointers;
  for (const auto& f : figures) pointers.push_back(&f);
  core::save_panels(pointers, grid_columns(panels.size()), output);
}

// The runner's one-line error with the case it belongs to and, for a
// checkpoint that cannot be continued (another BASE, --set or --threads),
// how to start the case over.
DirectShearSummary run_case(const SweepRunner& runner, const core::Json& config, const SweepCase& c,
                            const RunOptions& ro) {
  auto context = [&](const Error& e) {
    std::string m = "sweep case " + c.stem + ": " + e.what();
    if (ro.resume)
      m += " (a sweep continues a checkpoint only with the same BASE, --set and --threads; delete '" +
           c.h5_path + ".ckpt' to start this case over)";
    return m;
  };
  try {
    return runner.run(config, c, ro);
  } catch (const ConfigError& e) {
    throw ConfigError(context(e));
  } catch (const InputError& e) {
    throw InputError(context(e));
  } catch (const OutputError& e) {
    throw OutputError(context(e));
  }
}

}  // namespace

const core::Fields<SweepOptions>& sweep_fields() {
  static const core::Fields<SweepOptions> table = [] {
    using O = SweepOptions;
    core::Fields<O> f;
    // Set by flags only: messages name the flag.
    f.add("beads_per_chain", &O::beads_per_chain, "beads", "Chain lengths N (as direct_shear.sample)")
        .range(core::closed(1, 100000))
        .label("--N");
    f.add("normal_stress_kPa", &O::normal_stress_kPa, "kPa",
          "Normal stresses (as direct_shear.shear, in kPa)")
        .range(core::open_closed(0, 1e6))
        .label("--sigma-kpa");
    f.add("seeds", &O::seeds, "", "Seeds per (N, sigma)").range(core::closed(1, 1000)).label("--seeds");
    f.add("output_dir", &O::output_dir, "", "Output folder");
    f.add("force", &O::force, "", "Rerun every case");
    f.add("progress", &O::progress, "", "Progress lines on stderr");
    f.add("hardening_from_strain", &O::hardening_from_strain, "",
          "Strain of the reference stress ratio of summary.csv's hardening")
        .range(core::open_closed(0, 1))
        .label("--hardening-from");
    f.cross_check([](const O& o, const std::string&, core::Violations& v) {
      if (o.beads_per_chain.empty() || o.normal_stress_kPa.empty())
        v.add(
            "the sweep matrix is empty: give at least one chain length (--N) and one normal stress "
            "(--sigma-kpa)");
      if (o.output_dir.empty()) v.add("the sweep needs an output folder: pass -o DIR");
    });
    return f;
  }();
  return table;
}

void SweepOptions::validate() const { sweep_fields().validate(*this, "the sweep"); }

std::string format_kpa(double kpa) {
  const double r = std::round(kpa);
  if (std::abs(kpa - r) <= 1e-9 * std::max(1.0, std::abs(kpa))) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%lld", static_cast<long long>(r));
    return buf;
  }
  return format_double(kpa);
}

std::string sweep_stem(int beads_per_chain, double normal_stress_kPa, int seed) {
  return "N" + std::to_string(beads_per_chain) + "_" + format_kpa(normal_stress_kPa) + "kPa" +
         (seed > 1 ? "_s" + std::to_string(seed) : "");
}

SweepCase sweep_case(const std::string& dir, int beads_per_chain, double normal_stress_kPa, int seed) {
  SweepCase c;
  c.beads_per_chain = beads_per_chain;
  c.normal_stress_kPa = normal_stress_kPa;
  c.seed = seed;
  c.stem = sweep_stem(beads_per_chain, normal_stress_kPa, seed);
  const std::string base = (fs::path(dir) / c.stem).string();
  c.h5_path = base + ".h5";
  c.csv_path = base + ".csv";
  c.summary_path = base + ".summary.json";
  return c;
}

std::vector<SweepCase> sweep_cases(const SweepOptions& o) {
  std::vector<SweepCase> out;
  for (int n : unique_in_order(o.beads_per_chain))
    for (double s : unique_in_order(o.normal_stress_kPa))
      for (int k = 1; k <= o.seeds; ++k) out.push_back(sweep_case(o.output_dir, n, s, k));
  return out;
}

SweepCaseState sweep_case_state(const SweepCase& c, bool force) {
  if (force) return SweepCaseState::Run;
  if (core::file_exists(c.h5_path)) return SweepCaseState::Done;
  if (core::file_exists(c.h5_path + ".ckpt")) return SweepCaseState::Resume;
  return SweepCaseState::Run;
}

std::vector<SweepCase> find_sweep_cases(const std::string& dir) {
  std::vector<SweepCase> out;
  if (!core::is_directory(dir)) return out;
  static const std::regex stem(R"(N([0-9]+)_([0-9]+(\.[0-9]+)?)kPa(_s([0-9]+))?\.csv)");
  for (const auto& e : fs::directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    const std::string name = e.path().filename().string();
    std::smatch m;
    if (!std::regex_match(name, m, stem)) continue;
    const long n = std::stol(m[1].str());
    const double s = std::stod(m[2].str());
    const long k = m[5].matched && m[5].length() < 6 ? std::stol(m[5].str()) : 1;
    if (n < 1 || n > std::numeric_limits<int>::max() || !(s > 0)) continue;
    SweepCase c = sweep_case(dir, static_cast<int>(n), s, static_cast<int>(k));
    // "N01_30.0kPa.csv" parses but is not the stem we would write: skip it
    // rather than read a file under another name.
    if (c.stem + ".csv" != name) continue;
    out.push_back(c);
  }
  std::sort(out.begin(), out.end(), case_before);
  return out;
}

core::Json sweep_case_config(const core::Json& base_config, const SweepCase& c) {
  core::Json j = base_config;
  if (!j.contains("sample") || !j["sample"].is_object()) j["sample"] = core::Json::object();
  if (!j.contains("shear") || !j["shear"].is_object()) j["shear"] = core::Json::object();
  j["sample"]["beads_per_chain"] = c.beads_per_chain;
  j["shear"]["normal_stress_Pa"] = std::round(c.normal_stress_kPa * 1e6) / 1e3;
  if (c.seed > 1) {
    const std::uint64_t base =
        j["sample"].contains("seed") && j["sample"]["seed"].is_number_integer() && j["sample"]["seed"] >= 0
            ? j["sample"]["seed"].get<std::uint64_t>()
            : DirectShearSample{}.seed;
    j["sample"]["seed"] = base + static_cast<std::uint64_t>(c.seed - 1);
  }
  return j;
}

SweepRunner direct_shear_runner() {
  SweepRunner r;
  r.check = [](const core::Json& config) { (void)direct_shear_from_json(config); };
  r.run = [](const core::Json& config, const SweepCase& c, const RunOptions& options) {
    return run_direct_shear(direct_shear_from_json(config), config, options, c.csv_path);
  };
  r.check_finished = [](const core::Json& config, const SweepCase& c) {
    check_finished_run(c.h5_path, config);
  };
  return r;
}

void check_finished_run(const std::string& h5_path, const core::Json& config) {
  const std::string fix = ": rerun it with --force, or sweep into another folder (-o)";
  core::Json written;
  {
    const auto f = core::H5File::open(h5_path);
    if (!f.has_attr("/", "config_json"))
      throw InputError("'" + h5_path + "' holds no config_json, so its settings are unknown" + fix);
    try {
      written = core::Json::parse(f.attr_string("/", "config_json"));
    } catch (const core::Json::exception&) {
      throw InputError("'" + h5_path + "' holds a config_json that is not JSON" + fix);
    }
  }
  // Both as this version reads them, every default filled in: a key added
  // since the file was written takes its default on both sides, while a
  // default that changed shows, since the file recorded the old value.
  core::Json now = to_json(direct_shear_from_json(config));
  try {
    written = to_json(direct_shear_from_json(written));
  } catch (const Error& e) {
    throw InputError("'" + h5_path + "' was written with settings this shearlab cannot read (" + e.what() +
                     ")" + fix);
  }
  written.erase("threads");
  now.erase("threads");
  const core::Json patch = core::Json::diff(written, now);
  if (patch.empty()) return;
  // The first difference, with both values where the key exists on both sides.
  const core::Json& op = patch.front();
  const std::string path = op.at("path").get<std::string>();
  const core::Json::json_pointer ptr(path);
  const std::string in_file = written.contains(ptr) ? written.at(ptr).dump() : "absent";
  const std::string here = now.contains(ptr) ? now.at(ptr).dump() : "absent";
  throw InputError("'" + h5_path + "' was written with other settings (" + path + ": " + in_file +
                   " in the file, " + here + " now" +
                   (patch.size() > 1 ? ", and " + std::to_string(patch.size() - 1) + " more" : "") + ")" +
                   fix);
}

const std::vector<std::string>& sweep_summary_columns() {
  static const std::vector<std::string> names = {"N",
                                                 "normal_stress_kPa",
                                                 "seed",
                                                 "beads",
                                                 "packing_fraction",
                                                 "peak_stress_ratio",
                                                 "strain_at_peak",
                                                 "final_strain",
                                                 "final_stress_ratio",
                                                 "hardening",
                                                 "final_dilatancy",
                                                 "max_inertial_number",
                                                 "wall_s",
                                                 "stress_ratio_at_0.2",
                                                 "max_dilatancy"};
  return names;
}

const std::vector<std::string>& sweep_ensemble_figures() {
  static const std::vector<std::string> names = [] {
    const auto& c = sweep_summary_columns();
    return std::vector<std::string>(c.begin() + 4, c.end());  // from packing_fraction on
  }();
  return names;
}

std::pair<double, double> mean_and_std(const std::vector<double>& v) {
  double sum = 0;
  std::size_t n = 0;
  for (double x : v)
    if (std::isfinite(x)) {
      sum += x;
      ++n;
    }
  if (n == 0) return {kNaN, kNaN};
  const double mean = sum / static_cast<double>(n);
  if (n < 2) return {mean, kNaN};
  double ss = 0;
  for (double x : v)
    if (std::isfinite(x)) ss += (x - mean) * (x - mean);
  return {mean, std::sqrt(ss / static_cast<double>(n - 1))};
}

SweepRow summarize_case(const SweepCase& c, double hardening_from_strain) {
  return row_from_series(c, read_series(c), hardening_from_strain);
}

SweepOutputs write_sweep_outputs(const std::vector<SweepCase>& cases, const std::string& dir,
                                 double hardening_from_strain) {
  if (cases.empty()) throw InputError("no N*_*kPa.csv in '" + dir + "': run the sweep first");
  core::ensure_dir(dir);
  std::vector<Series> series;
  SweepOutputs out;
  for (const auto& c : cases) {
    series.push_back(read_series(c));
    out.rows.push_back(row_from_series(c, series.back(), hardening_from_strain));
  }

  // Panels by N, curves by sigma, both ascending; colours by sigma's rank.
  std::vector<std::size_t> order(cases.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return case_before(cases[a], cases[b]); });
  std::vector<Panel> panels;
  std::set<double> stress_set;
  for (std::size_t k : order) {
    if (panels.empty() || panels.back().beads_per_chain != cases[k].beads_per_chain)
      panels.push_back({cases[k].beads_per_chain, {}});
    auto& groups = panels.back().groups;
    if (groups.empty() || cases[groups.back().front()].normal_stress_kPa != cases[k].normal_stress_kPa)
      groups.emplace_back();
    groups.back().push_back(k);
    stress_set.insert(cases[k].normal_stress_kPa);
  }
  const std::vector<double> stresses(stress_set.begin(), stress_set.end());

  std::vector<const std::vector<double>*> etas, strains, dilatancies;
  for (const auto& s : series) {
    etas.push_back(&s.eta);
    strains.push_back(&s.strain);
    dilatancies.push_back(&s.dilatancy);
  }
  // eta from 0 (or below, if negative); the legends sit outside the panels.
  auto eta_range = padded_range(etas, 0.0);
  const double eta_span = eta_range.second - std::min(0.0, eta_range.first);
  eta_range.first = eta_range.first < 0 ? eta_range.first - 0.05 * eta_span : 0.0;
  eta_range.second += 0.05 * eta_span;
  auto strain_range = padded_range(strains, 0.0);
  strain_range.first = std::min(0.0, strain_range.first);
  // A little room past the last point, so a round final strain gets its tick.
  strain_range.second += 0.02 * (strain_range.second - strain_range.first);
  const auto dilatancy_range = padded_range(dilatancies, 0.05);

  out.strain_png = (fs::path(dir) / "stress_ratio_strain.png").string();
  out.dilatancy_png = (fs::path(dir) / "stress_ratio_dilatancy.png").string();
  out.summary_csv = (fs::path(dir) / "summary.csv").string();
  out.ensemble_csv = (fs::path(dir) / "ensemble.csv").string();
  draw_figure(cases, series, panels, stresses, &Series::strain, true, strain_range, eta_range,
              "shear strain γ = δ/L", out.strain_png);
  draw_figure(cases, series, panels, stresses, &Series::dilatancy, false, dilatancy_range, eta_range,
              "dilatancy dh/dδ", out.dilatancy_png);

  core::CsvTable t;
  t.header = sweep_summary_columns();
  t.columns.assign(t.header.size(), {});
  for (const auto& r : out.rows) {
    const double v[] = {static_cast<double>(r.beads_per_chain),
                        r.normal_stress_kPa,
                        static_cast<double>(r.seed),
                        r.beads,
                        r.packing_fraction,
                        r.peak_stress_ratio,
                        r.strain_at_peak,
                        r.final_strain,
                        r.final_stress_ratio,
                        r.hardening,
                        r.final_dilatancy,
                        r.max_inertial_number,
                        r.wall_s,
                        r.stress_ratio_at_0_2,
                        r.max_dilatancy};
    for (std::size_t k = 0; k < t.header.size(); ++k) t.columns[k].push_back(v[k]);
  }
  core::write_csv(out.summary_csv, t);

  // ensemble.csv: summary.csv's figures averaged over the seeds of each
  // (N, sigma), by column name.
  core::CsvTable e;
  e.header = {"N", "normal_stress_kPa", "seeds"};
  const auto& figs = sweep_ensemble_figures();
  for (const auto& f : figs) {
    e.header.push_back(f + "_mean");
    e.header.push_back(f + "_std");
  }
  e.columns.assign(e.header.size(), {});
  const std::size_t first_fig = t.header.size() - figs.size();
  for (const Panel& p : panels)
    for (const auto& group : p.groups) {
      e.columns[0].push_back(p.beads_per_chain);
      e.columns[1].push_back(cases[group.front()].normal_stress_kPa);
      e.columns[2].push_back(static_cast<double>(group.size()));
      for (std::size_t f = 0; f < figs.size(); ++f) {
        std::vector<double> vals;
        for (std::size_t k : group) vals.push_back(t.columns[first_fig + f][k]);
        const auto ms = mean_and_std(vals);
        e.columns[3 + 2 * f].push_back(ms.first);
        e.columns[4 + 2 * f].push_back(ms.second);
      }
    }
  core::write_csv(out.ensemble_csv, e);
  return out;
}

SweepSummary run_sweep(const core::Json& base_config, const SweepOptions& o, const SweepRunner& runner) {
  o.validate();
  if (!runner.run) throw Error("internal: run_sweep without a runner");
  core::ensure_dir(o.output_dir);
  const std::vector<SweepCase> cases = sweep_cases(o);
  std::vector<core::Json> configs;
  for (const auto& c : cases) {
    configs.push_back(sweep_case_config(base_config, c));
    if (runner.check) runner.check(configs.back());
  }

  // Every finished case is held to its settings before anything runs: a
  // mismatch found after hours of other cases would leave the folder with
  // results of two settings.
  std::vector<SweepCaseState> states;
  for (std::size_t k = 0; k < cases.size(); ++k) {
    states.push_back(sweep_case_state(cases[k], o.force));
    if (states.back() != SweepCaseState::Done || !runner.check_finished) continue;
    try {
      runner.check_finished(configs[k], cases[k]);
    } catch (const InputError& e) {
      throw InputError("sweep case " + cases[k].stem + ": " + e.what());
    }
  }

  SweepSummary sum;
  sum.cases = cases.size();
  for (std::size_t k = 0; k < cases.size(); ++k) {
    const SweepCase& c = cases[k];
    const SweepCaseState state = states[k];
    if (o.progress)
      std::fprintf(stderr, "[sweep] run %zu/%zu N=%d sigma=%s kPa%s%s\n", k + 1, cases.size(),
                   c.beads_per_chain, format_kpa(c.normal_stress_kPa).c_str(),
                   o.seeds > 1 ? (" seed " + std::to_string(c.seed)).c_str() : "",
                   state == SweepCaseState::Done     ? ": done"
                   : state == SweepCaseState::Resume ? ": resuming from the checkpoint"
                                                     : "");
    if (state == SweepCaseState::Done) {
      ++sum.skipped;
      if (!core::file_exists(c.csv_path))
        sum.warnings.push_back(c.stem + ": '" + c.h5_path + "' exists but '" + c.csv_path +
                               "' does not: it is left out of the plots (rerun it with --force)");
      continue;
    }
    RunOptions ro;
    ro.output_path = c.h5_path;
    // Without a finished .h5 (or with --force) the CSV and summary of the
    // case are stale: they must not survive the run nor block it.
    ro.force = state == SweepCaseState::Run;
    ro.resume = state == SweepCaseState::Resume;
    ro.progress = o.progress;
    std::error_code ec;
    fs::remove(c.csv_path, ec);
    fs::remove(c.summary_path, ec);
    const DirectShearSummary s = run_case(runner, configs[k], c, ro);
    if (s.run.stopped_early)
      throw Error("internal: run " + c.stem + " stopped early; rerun the sweep to continue it");
    write_case_summary(c, s);
    if (o.progress)
      std::fprintf(
          stderr, "[sweep] %s finished: %zu beads, peak eta %.4f, final eta %.4f at gamma %.4g, %.1f s\n",
          c.stem.c_str(), s.beads, s.peak_stress_ratio, s.final_stress_ratio, s.final_strain, s.run.wall_s);
    ++(ro.resume ? sum.resumed : sum.ran);
    for (const auto& w : s.warnings) sum.warnings.push_back(c.stem + ": " + w);
  }

  const std::vector<SweepCase> present = find_sweep_cases(o.output_dir);
  if (present.empty())
    throw InputError("no N*_*kPa.csv in '" + o.output_dir +
                     "' after the sweep: the runs wrote no CSV (rerun with --force)");
  sum.outputs = write_sweep_outputs(present, o.output_dir, o.hardening_from_strain);
  return sum;
}

SweepOutputs plot_sweep(const std::string& dir, double hardening_from_strain) {
  const std::vector<SweepCase> cases = find_sweep_cases(dir);
  if (cases.empty()) throw InputError("no N*_*kPa.csv in '" + dir + "': run the sweep first");
  return write_sweep_outputs(cases, dir, hardening_from_strain);
}

}  // namespace shearlab::dem
