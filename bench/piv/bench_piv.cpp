// PIV benchmark (not a test): speed on the real OpenPIV pairs and a
// 1024x1024 synthetic pair beside OpenPIV's published figures, accuracy on
// the anchor set ../shared/data/piv_synthetic, and the speed-accuracy table.
// The OpenPIV pairs (GPL) and the anchor set live beside the repository, not
// in it: without ../shared those parts say so and are skipped; DIC Challenge
// Sample 14 is read from tests/data.
//
//   bench_piv                 everything
//   bench_piv speed           OpenPIV-settings speed + agreement with OpenPIV's fields
//   bench_piv accuracy [JSON] accuracy on every synthetic case (JSON: a patch over the
//                             OpenPIV-equivalent settings, e.g. '{"final_iterations":2}')
//   bench_piv table           speed-accuracy table of the main choices
//   bench_piv settings        accuracy and cost against density, diameter, noise, shear; peak locking
//   bench_piv void            sand below a void (synth), automatic mask on/off
//   bench_piv large           displacements beyond the one-quarter rule, auto first window on/off
//   bench_piv uncertainty [JSON]  coverage of the per-vector uncertainty on synth pairs
#include <omp.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include "shearlab/core/csv.hpp"
#include "shearlab/core/fs.hpp"
#include "shearlab/core/json_options.hpp"
#include "shearlab/piv/accuracy.hpp"
#include "shearlab/piv/piv.hpp"
#ifdef SHEARLAB_HAVE_SYNTH
#include "shearlab/synth/synth.hpp"
#endif

using namespace shearlab;

namespace {

const std::string kShared = SHEARLAB_SHARED_DIR;
const std::string kTestData = SHEARLAB_TEST_DATA_DIR;

/// False, with a line saying what is skipped, when the anchors' folder is absent.
bool have_anchor_data(const std::string& dir, const char* part) {
  if (core::is_directory(dir)) return true;
  std::printf("\n== %s: skipped, '%s' not found (the anchors' data beside the repository) ==\n", part,
              dir.c_str());
  return false;
}

// ---- The anchor's published figures (../shared/anchors/piv.md, OpenPIV-python
// 0.25.4 windef 32->16 px, 50 % overlap, 2 passes, measured on a 2-core Debian
// 12 machine by the anchor's authors; NOT measured by this benchmark).
struct AnchorSpeed {
  const char* pair;
  int vectors;
  double seconds;
};
const AnchorSpeed kAnchorSpeed[] = {{"exp1_001 (511x369)", 2790, 0.37}, {"2image (1008x1012)", 15625, 1.93}};
struct AnchorAcc {
  const char* name;
  double rms_u, rms_v;
};
const AnchorAcc kAnchorAcc[] = {{"uniform_s0.1", 0.0047, 0.0048}, {"uniform_s0.5", 0.0165, 0.0140},
                                {"uniform_s1.0", 0.0179, 0.0169}, {"uniform_s2.5", 0.0214, 0.0210},
                                {"uniform_s5.3", 0.0249, 0.0236}, {"uniform_s2.5_n5", 0.0275, 0.0276},
                                {"shearband", 0.0545, 0.0110},    {"linshear", 0.0269, 0.0113}};
const AnchorAcc* anchor_acc(const std::string& name) {
  for (const auto& a : kAnchorAcc)
    if (name == a.name) return &a;
  return nullptr;
}

std::string fmt_g(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

/// OpenPIV windef's settings in shearlab terms.
piv::PivOptions openpiv_settings() {
  piv::PivOptions o;
  o.windows_px = {32, 16};
  o.overlap = 0.5;
  o.final_iterations = 0;
  o.interpolation = piv::Interpolation::BSpline3;
  o.subpixel = piv::SubPixel::Gauss3;
  o.predictor_smoothing = 0.0;
  // OpenPIV's passes and outputs only: no probe that may add a larger first
  // pass (2image's 8.9 px would add a 64 px one), no uncertainty.
  o.auto_first_window = false;
  o.uncertainty = false;
  return o;
}

struct Case {
  std::string name, kind;
  double S = 0, U = 0, y0 = 0, w = 0, g = 0;
  std::string file_a, file_b;
};

std::vector<Case> synthetic_cases() {
  const std::string dir = kShared + "/data/piv_synthetic/";
  core::Json truth = core::load_json_file(dir + "truth.json");
  std::vector<Case> cases;
  for (const auto& c : truth["cases"]) {
    Case k;
    k.name = c["name"];
    k.kind = c["kind"];
    if (c.contains("S")) k.S = c["S"];
    if (c.contains("U")) k.U = c["U"];
    if (c.contains("y0")) k.y0 = c["y0"];
    if (c.contains("w")) k.w = c["w"];
    if (c.contains("g")) k.g = c["g"];
    k.file_a = dir + c["files"][0].get<std::string>();
    k.file_b = dir + c["files"][1].get<std::string>();
    cases.push_back(k);
  }
  return cases;
}

void truth_at(const Case& c, double x, double y, double& u, double& v) {
  (void)x;
  if (c.kind == "uniform") {
    u = c.S;
    v = -c.S / 2;
  } else if (c.kind == "shearband") {
    u = c.U / 2 * (1 + std::erf((y - c.y0) / c.w));
    v = 0;
  } else {
    u = c.g * (y - c.y0);
    v = 0;
  }
}

using Errors = piv::FieldErrors;

/// The anchor's error measure (piv/accuracy.hpp) against a case's truth.
Errors errors(const Case& c, const core::VectorField& f) {
  return piv::field_errors(f, [&](double x, double y, double& u, double& v) { truth_at(c, x, y, u, v); });
}

struct Loaded {
  Case c;
  core::ImageF a, b;
};
std::vector<Loaded> load_cases() {
  std::vector<Loaded> out;
  for (const auto& c : synthetic_cases())
    out.push_back({c, piv::load_image(c.file_a), piv::load_image(c.file_b)});
  return out;
}

/// Median wall time of `reps` analyses (s).
double time_pair(const piv::Analyzer& an, const core::ImageF& a, const core::ImageF& b, int reps,
                 piv::PivResult* keep = nullptr) {
  std::vector<double> t;
  for (int r = 0; r < reps; ++r) {
    const double t0 = now();
    auto res = an.analyze(a, b);
    t.push_back(now() - t0);
    if (keep && r == 0) *keep = std::move(res);
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

void accuracy(const piv::PivOptions& o, const std::vector<Loaded>& cases, bool print_anchor) {
  std::printf("%-16s %8s %8s %9s %9s %6s %8s   %s\n", "case", "rms_u", "rms_v", "bias_u", "bias_v", "outl",
              "ms/pair", print_anchor ? "OpenPIV rms u/v (anchor)" : "");
  double worst_sub = 0, worst_all = 0;
  for (const auto& L : cases) {
    piv::Analyzer an(o, L.a.width, L.a.height);
    piv::PivResult r;
    const double t = time_pair(an, L.a, L.b, 3, &r);
    const Errors e = errors(L.c, r.field);
    const auto* an_acc = anchor_acc(L.c.name);
    char anchor[64] = "";
    if (print_anchor && an_acc)
      std::snprintf(anchor, sizeof anchor, "%.4f / %.4f", an_acc->rms_u, an_acc->rms_v);
    std::printf("%-16s %8.4f %8.4f %+9.4f %+9.4f %6d %8.1f   %s\n", L.c.name.c_str(), e.rms_u, e.rms_v,
                e.bias_u, e.bias_v, e.outliers, t * 1e3, anchor);
    const double m = std::max(e.rms_u, e.rms_v);
    if (L.c.kind == "uniform" && L.c.S <= 1.0) worst_sub = std::max(worst_sub, m);
    worst_all = std::max(worst_all, m);
  }
  std::printf("worst rms over the 0-1 px shifts: %.4f px; worst over all cases: %.4f px\n", worst_sub,
              worst_all);
}

core::VectorField openpiv_reference(const std::string& csv) {
  core::CsvTable t = core::read_csv(csv);
  // x_px,y_px,u_px,v_px,flag: rectilinear grid, OpenPIV positions ws/2 + k*step.
  core::VectorField f;
  const auto& x = t.column("x_px", csv);
  const auto& y = t.column("y_px", csv);
  std::vector<double> xs(x), ys(y);
  std::sort(xs.begin(), xs.end());
  xs.erase(std::unique(xs.begin(), xs.end()), xs.end());
  std::sort(ys.begin(), ys.end());
  ys.erase(std::unique(ys.begin(), ys.end()), ys.end());
  f.x = xs;
  f.y = ys;
  f.allocate();
  const auto& u = t.column("u_px", csv);
  const auto& v = t.column("v_px", csv);
  for (std::size_t r = 0; r < t.rows(); ++r) {
    const std::size_t j = std::lower_bound(xs.begin(), xs.end(), x[r]) - xs.begin();
    const std::size_t i = std::lower_bound(ys.begin(), ys.end(), y[r]) - ys.begin();
    f.u[f.index(i, j)] = u[r];
    f.v[f.index(i, j)] = v[r];
  }
  return f;
}

double thread_cpu_s() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

/// Median CPU time (s) of one analysis on the calling thread alone: what an
/// idle core would take, whatever else runs on a shared machine.
double cpu_time_pair(const piv::PivOptions& o, const core::ImageF& a, const core::ImageF& b, int reps) {
  piv::PivOptions one = o;
  one.threads = 1;
  piv::Analyzer an(one, a.width, a.height);
  an.analyze(a, b);
  std::vector<double> t;
  for (int r = 0; r < reps; ++r) {
    const double t0 = thread_cpu_s();
    an.analyze(a, b);
    t.push_back(thread_cpu_s() - t0);
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

/// shearlab configurations timed beside OpenPIV.
struct Config {
  const char* label;
  piv::PivOptions options;
};
std::vector<Config> speed_configs() {
  piv::PivOptions accurate = openpiv_settings();
  accurate.uncertainty = true;  // shearlab's outputs, OpenPIV's windows
  accurate.final_iterations = 1;
  accurate.predictor_smoothing = 1.0;
  accurate.interpolation = piv::Interpolation::BSpline5;
  // The least iterations that keep every anchor case at <= 0.75x OpenPIV's
  // rms error (docs/piv.md, "Speed").
  piv::PivOptions three = accurate;
  three.final_iterations = 3;
  three.uncertainty = false;  // compared with OpenPIV, which computes none
  three.uncertainty = false;  // compared with OpenPIV, which computes none
  return {{"OpenPIV settings: 32>16, 2 passes, bspline3", openpiv_settings()},
          {"32>16 +1 iter, smoothing 1, bspline5", accurate},
          {"32>16 +3 iter, bspline5, no uncertainty", three},
          {"shearlab defaults: 64>32>16 +2, bspline5", piv::PivOptions{}}};
}

void speed() {
  const int threads = omp_get_max_threads();
  std::printf(
      "\n== Speed beside OpenPIV windef (its figures: ../shared/anchors/piv.md, published, not rerun) ==\n");
  std::printf(
      "wall: median of 5 on %d OpenMP threads (machine load shown below); cpu1: median CPU time of the same\n"
      "analysis on 1 thread (= wall time on an idle core); image decoding not included (+load: both "
      "images)\n",
      threads);
  std::printf("%-44s %-19s %7s %8s %8s %8s %10s | %8s %9s %9s\n", "configuration", "pair", "vectors",
              "wall ms", "cpu1 ms", "+load ms", "vectors/s", "OpenPIV s", "x (wall)", "x (cpu1)");
  struct Real {
    const char* label;
    std::string a, b, ref;
    int anchor;
  };
  const std::string d = kShared + "/data/openpiv/";
  if (!have_anchor_data(d, "Speed beside OpenPIV windef")) return;
  const Real reals[] = {{"exp1_001 511x369", d + "exp1_001_a.bmp", d + "exp1_001_b.bmp",
                         d + "test1_exp1_001_openpiv_windef_32-16_std.csv", 0},
                        {"2image 1008x1012", d + "2image_00.tif", d + "2image_01.tif",
                         d + "test2_2image_00_openpiv_windef_32-16_std.csv", 1}};
  std::vector<std::string> agreement;
  for (const auto& C : speed_configs()) {
    for (const auto& R : reals) {
      const double tl0 = now();
      auto a = piv::load_image(R.a);
      auto b = piv::load_image(R.b);
      const double tload = now() - tl0;
      piv::Analyzer an(C.options, a.width, a.height);
      piv::PivResult res;
      an.analyze(a, b);  // warm-up: FFTW plans, buffers
      const double t = time_pair(an, a, b, 5, &res);
      const double tc = cpu_time_pair(C.options, a, b, 3);
      const auto& A = kAnchorSpeed[R.anchor];
      std::printf("%-44s %-19s %7d %8.1f %8.1f %8.1f %10.0f | %8.2f %8.1fx %8.1fx\n", C.label, R.label,
                  res.summary.vectors, t * 1e3, tc * 1e3, (t + tload) * 1e3, res.summary.vectors / t,
                  A.seconds, A.seconds / t, A.seconds / tc);
      // Agreement with OpenPIV's own field (same nodes: theirs are +0.5 px).
      core::VectorField ref = openpiv_reference(R.ref);
      if (ref.nx() != res.field.nx() || ref.ny() != res.field.ny()) continue;
      double s2u = 0, s2v = 0, mu = 0, mv = 0;
      int n = 0, nbig = 0;
      for (std::size_t k = 0; k < ref.size(); ++k) {
        const double du = res.field.u[k] - ref.u[k], dv = res.field.v[k] - ref.v[k];
        if (!std::isfinite(du) || !std::isfinite(dv)) continue;
        if (std::abs(du) > 1 || std::abs(dv) > 1) {
          ++nbig;
          continue;
        }
        s2u += du * du;
        s2v += dv * dv;
        mu += du;
        mv += dv;
        ++n;
      }
      char buf[320];
      std::snprintf(
          buf, sizeof buf,
          "%-44s %-17s rms diff u %.4f v %.4f px, mean diff u %+.4f v %+.4f px (%d nodes), %d nodes "
          "differ > 1 px; we replaced %d",
          C.label, R.label, std::sqrt(s2u / n), std::sqrt(s2v / n), mu / n, mv / n, n, nbig,
          res.summary.replaced);
      agreement.push_back(buf);
    }
  }
#ifdef SHEARLAB_HAVE_SYNTH
  {
    synth::SynthOptions so;
    so.width_px = so.height_px = 1024;
    so.seed = 7;
    synth::FieldSpec fs;
    fs.kind = synth::FieldKind::Uniform;
    fs.u0_px = 3.3;
    fs.v0_px = -1.7;
    auto seq = synth::make_sequence(so, fs, 2);
    for (const auto& C : speed_configs()) {
      piv::Analyzer an(C.options, 1024, 1024);
      piv::PivResult res;
      an.analyze(seq.frames[0], seq.frames[1]);
      const double t = time_pair(an, seq.frames[0], seq.frames[1], 5, &res);
      const double tc = cpu_time_pair(C.options, seq.frames[0], seq.frames[1], 3);
      double s2 = 0;
      int n = 0;
      for (std::size_t k = 0; k < res.field.size(); ++k)
        if (res.field.valid[k]) {
          s2 += std::pow(res.field.u[k] - 3.3, 2) + std::pow(res.field.v[k] + 1.7, 2);
          ++n;
        }
      std::printf("%-44s %-19s %7d %8.1f %8.1f %8s %10.0f |  (rms |error| %.4f px, %d/%d valid)\n", C.label,
                  "synthetic 1024x1024", res.summary.vectors, t * 1e3, tc * 1e3, "-", res.summary.vectors / t,
                  std::sqrt(s2 / std::max(n, 1)), n, res.summary.vectors);
    }
  }
#endif
  double load[3] = {0, 0, 0};
  if (getloadavg(load, 3) > 0) std::printf("machine load average during the run: %.1f (1 min)\n", load[0]);
  std::printf("\n== Agreement with OpenPIV's reference fields (*_openpiv_windef_32-16_std.csv) ==\n");
  for (const auto& s : agreement) std::printf("%s\n", s.c_str());
}

void table(const std::vector<Loaded>& cases) {
  std::printf("\n== Speed-accuracy table on ../shared/data/piv_synthetic (512x512, %d threads) ==\n",
              omp_get_max_threads());
  std::printf(
      "rms = max(rms_u, rms_v) px over the interior inliers; 'sub' = worst over the 11 shifts 0-1 px,\n"
      "'band' = erf shear band, 'lin' = linear shear, 'n5' = 2.5 px + noise; ms = median per pair\n");
  std::printf("%-50s %8s %8s %8s %8s %8s\n", "configuration", "sub", "band", "lin", "n5", "ms/pair");
  struct Row {
    std::string label;
    core::Json patch;
  };
  std::vector<Row> rows = {
      {"32>16, 2 passes, bspline3, gauss3 (OpenPIV)", core::Json::object()},
      {"32>16, bilinear", {{"interpolation", "bilinear"}}},
      {"32>16, bicubic", {{"interpolation", "bicubic"}}},
      {"32>16, bspline5", {{"interpolation", "bspline5"}}},
      {"32>16, parabolic", {{"subpixel", "parabolic"}}},
      {"32>16, gauss2d", {{"subpixel", "gauss2d"}}},
      {"32>16, predictor smoothing 1", {{"predictor_smoothing", 1.0}}},
      {"32>16, bspline5, pred. smoothing 1", {{"predictor_smoothing", 1.0}, {"interpolation", "bspline5"}}},
      {"32>16 +1 iter (no smoothing)", {{"final_iterations", 1}}},
      {"32>16 +1 iter, smooth 1", {{"final_iterations", 1}, {"predictor_smoothing", 1.0}}},
      {"32>16 +1 iter, smooth 1, bspline5 (fast+accurate)",
       {{"final_iterations", 1}, {"predictor_smoothing", 1.0}, {"interpolation", "bspline5"}}},
      {"32>16 +2 iter, smooth 1, bspline5",
       {{"final_iterations", 2}, {"predictor_smoothing", 1.0}, {"interpolation", "bspline5"}}},
      {"64>32>16 +2 iter, smooth 1, bspline5 (default)",
       {{"windows_px", {64, 32, 16}},
        {"final_iterations", 2},
        {"predictor_smoothing", 1.0},
        {"interpolation", "bspline5"}}},
      {"32 single pass (no deformation)", {{"windows_px", {32}}}},
      {"32>32 +2 iter, smooth 1, bspline5",
       {{"windows_px", {32, 32}},
        {"final_iterations", 2},
        {"predictor_smoothing", 1.0},
        {"interpolation", "bspline5"}}},
      {"32>16, 75 % overlap", {{"overlap", 0.75}}},
      {"32>16, unbiased_correlation off (as OpenPIV)", {{"unbiased_correlation", "off"}}},
      {"32>16, unbiased_correlation all_passes", {{"unbiased_correlation", "all_passes"}}},
      {"defaults, unbiased_correlation off",
       {{"windows_px", {64, 32, 16}},
        {"final_iterations", 2},
        {"predictor_smoothing", 1.0},
        {"interpolation", "bspline5"},
        {"unbiased_correlation", "off"}}},
      {"defaults, unbiased_correlation all_passes",
       {{"windows_px", {64, 32, 16}},
        {"final_iterations", 2},
        {"predictor_smoothing", 1.0},
        {"interpolation", "bspline5"},
        {"unbiased_correlation", "all_passes"}}},
  };
  for (const auto& row : rows) {
    core::Json j = piv::to_json(openpiv_settings());
    j.merge_patch(row.patch);
    const piv::PivOptions o = piv::options_from_json(j);
    double sub = 0, band = 0, lin = 0, n5 = 0;
    std::vector<double> ts;
    for (const auto& L : cases) {
      piv::Analyzer an(o, L.a.width, L.a.height);
      piv::PivResult r;
      ts.push_back(time_pair(an, L.a, L.b, 1, &r));
      const Errors e = errors(L.c, r.field);
      const double m = std::max(e.rms_u, e.rms_v);
      if (L.c.kind == "uniform" && L.c.S <= 1.0) sub = std::max(sub, m);
      if (L.c.name == "shearband") band = m;
      if (L.c.name == "linshear") lin = m;
      if (L.c.name == "uniform_s2.5_n5") n5 = m;
    }
    std::sort(ts.begin(), ts.end());
    std::printf("%-50s %8.4f %8.4f %8.4f %8.4f %8.1f\n", row.label.c_str(), sub, band, lin, n5,
                ts[ts.size() / 2] * 1e3);
  }
  std::printf(
      "OpenPIV windef (anchor, published): sub 0.0179, band 0.0545, lin 0.0269, n5 0.0276; 2.5 s-class per "
      "512x512 pair not published (0.37 s for 511x369)\n");
}

/// DIC Challenge Sample 14: measured amplitude (gain) against the local
/// period, the spatial resolution of a configuration.
void sample14(const piv::PivOptions& o) {
  const std::string d = kTestData + "/dice_challenge14/";
  const auto ref = piv::load_image(d + "Sample14 Reference.tif");
  const double k1 = 3.3115e-6;
  std::printf(
      "\n== DIC Challenge Sample 14 (u = 0.1 sin(n k1 (x-100)^2) px): gain of column-mean u per 128 px band "
      "of x, final window %d px ==\n",
      o.windows_px.back());
  for (int n : {1, 3, 5}) {
    const auto def = piv::load_image(d + "Sample14 L" + std::to_string(n) + " Amp0.1b.tif");
    const double t0 = now();
    const auto r = piv::analyze(ref, def, o);
    const double t = now() - t0;
    const auto& f = r.field;
    std::vector<double> col(f.nx(), 0.0);
    double s2 = 0;
    int ns = 0;
    for (std::size_t j = 0; j < f.nx(); ++j) {
      double s = 0;
      int c = 0;
      for (std::size_t i = 2; i + 2 < f.ny(); ++i) {
        const double u = f.u[f.index(i, j)];
        if (!std::isfinite(u)) continue;
        s += u;
        ++c;
        const double x = f.x[j];
        const double tr = x > 100 ? 0.1 * std::sin(n * k1 * (x - 100) * (x - 100)) : 0.0;
        s2 += (u - tr) * (u - tr);
        ++ns;
      }
      col[j] = c ? s / c : NAN;
    }
    std::printf("L%d (%.0f ms, rms error %.4f px):", n, t * 1e3, std::sqrt(s2 / std::max(ns, 1)));
    for (double x0 = 100.0; x0 < f.x.back(); x0 += 128.0) {
      double mt = 0, tt = 0;
      for (std::size_t j = 0; j < f.nx(); ++j) {
        const double x = f.x[j];
        if (x < x0 || x >= x0 + 128 || !std::isfinite(col[j])) continue;
        const double tr = 0.1 * std::sin(n * k1 * (x - 100) * (x - 100));
        mt += col[j] * tr;
        tt += tr * tr;
      }
      if (tt < 0.04) continue;
      const double xm = x0 + 64 - 100;
      std::printf(" P%.0f:%.3f", 2 * M_PI / (2 * n * k1 * xm), mt / tt);
    }
    std::printf("\n");
  }
}

#ifdef SHEARLAB_HAVE_SYNTH
/// Bead images (shearlab::synth, 14 px beads, noise 2 grey levels): the
/// beads preset against other choices, uniform shift and a tanh band.
void beads(const core::Json& extra) {
  std::printf(
      "\n== Bead images (synth: 384x384, 14 px beads, packing 0.8, noise 2): rms error vs exact field ==\n");
  std::printf("%-40s %10s %10s %10s %8s\n", "configuration", "uniform", "band w40", "band w20", "ms");
  struct Row {
    std::string label;
    core::Json patch;
  };
  core::Json preset = piv::preset_json("beads");
  std::vector<Row> rows = {
      {"defaults (64>32>16)", core::Json::object()},
      {"beads preset", preset},
      {"preset, no CLAHE", preset},
      {"64>48>32 +3, 50 % overlap", {{"windows_px", {64, 48, 32}}, {"final_iterations", 3}}},
      {"64>32>24 +2", {{"windows_px", {64, 32, 24}}}},
      {"64>32 +2", {{"windows_px", {64, 32}}}},
      {"96>64>48 +2", {{"windows_px", {96, 64, 48}}}}};
  rows[2].patch["preprocess"]["clahe"] = false;
  if (!extra.empty()) rows.push_back({"custom", extra});
  for (const auto& row : rows) {
    core::Json j = piv::to_json(piv::PivOptions{});
    j.merge_patch(row.patch);
    const piv::PivOptions o = piv::options_from_json(j);
    double res[3];
    double ms = 0;
    for (int c = 0; c < 3; ++c) {
      synth::SynthOptions so;
      so.kind = synth::ImageKind::Beads;
      so.width_px = so.height_px = 384;
      so.bead_diameter_px = 14.0;
      so.noise_sigma = 2.0;
      so.seed = 11 + c;
      synth::FieldSpec fs;
      if (c == 0) {
        fs.kind = synth::FieldKind::Uniform;
        fs.u0_px = 0.35;
        fs.v0_px = -0.2;
      } else {
        fs.kind = synth::FieldKind::TanhBand;
        fs.U_px = 3.0;
        fs.w_px = c == 1 ? 40.0 : 20.0;
        fs.y0_px = 191.5;
      }
      const auto seq = synth::make_sequence(so, fs, 2);
      const double t0 = now();
      const auto r = piv::analyze(seq.frames[0], seq.frames[1], o);
      ms += (now() - t0) * 1e3 / 3;
      double s2 = 0;
      int n = 0;
      const auto& f = r.field;
      for (std::size_t i = 2; i + 2 < f.ny(); ++i)
        for (std::size_t jx = 2; jx + 2 < f.nx(); ++jx) {
          const auto d = synth::displacement(fs, f.x[jx], f.y[i]);
          const std::size_t k = f.index(i, jx);
          const double e2 = std::pow(f.u[k] - d.first, 2) + std::pow(f.v[k] - d.second, 2);
          if (std::isfinite(e2)) {
            s2 += e2;
            ++n;
          }
        }
      res[c] = std::sqrt(s2 / std::max(n, 1));
    }
    std::printf("%-40s %10.4f %10.4f %10.4f %8.1f\n", row.label.c_str(), res[0], res[1], res[2], ms);
  }
  std::printf("(rms of |error vector| over interior nodes, px; band: tanh, U = 3 px, half-width w)\n");
}
#endif

#ifdef SHEARLAB_HAVE_SYNTH
// Does the per-vector uncertainty describe the actual error? For each case
// (particle images from synth, 384 x 384, defaults unless the case changes
// them, three seeds each), over the valid nodes two windows from the border: the coverage, the
// share of components whose actual error lies within +-1 sigma (68 % for a
// Gaussian error that sigma describes), and the rms error beside the rms
// sigma. Cost: the analysis time with and without the uncertainty (best of
// three alternating runs of each).
void uncertainty(const core::Json& extra) {
  std::printf("\n== Per-vector uncertainty (correlation statistics) against the actual error ==\n");
  std::printf("%-34s %8s %9s %9s %7s %8s %8s\n", "case (synth particles, 384^2)", "vectors", "rms err",
              "rms sigma", "ratio", "coverage", "cost");
  struct Case {
    std::string label;
    double noise = 0, ppp = 0.02, dp = 3, shear = 0, loss = 0;
    bool beads = false;  ///< 14 px bead images analysed with the beads preset
  };
  std::vector<Case> cases = {{"reference: d 3, ppp 0.02, clean"},
                             {"noise 2 % (5.1 grey)", 5.1},
                             {"noise 5 % (12.8 grey)", 12.8},
                             {"noise 10 % (25.5 grey)", 25.5},
                             {"ppp 0.005", 0, 0.005},
                             {"ppp 0.05", 0, 0.05},
                             {"ppp 0.1", 0, 0.1},
                             {"d 1.5 px", 0, 0.02, 1.5},
                             {"d 5 px", 0, 0.02, 5},
                             {"shear 0.05", 0, 0.02, 3, 0.05},
                             {"shear 0.1", 0, 0.02, 3, 0.1},
                             {"noise 5 %, shear 0.05", 12.8, 0.02, 3, 0.05},
                             {"out-of-plane loss 20 %", 0, 0.02, 3, 0, 0.2},
                             {"noise 5 %, shear 0.1, loss 10 %", 12.8, 0.02, 3, 0.1, 0.1},
                             {"beads 14 px, noise 2 (beads preset)", 2, 0, 14, 0, 0, true},
                             {"beads, noise 2, shear 0.02", 2, 0, 14, 0.02, 0, true}};
  long all_in = 0, all_n = 0;
  for (const auto& c : cases) {
    core::Json j = piv::to_json(piv::PivOptions{});
    if (c.beads) j.merge_patch(piv::preset_json("beads"));
    if (!extra.empty()) j.merge_patch(extra);
    piv::PivOptions on = piv::options_from_json(j), off = on;
    off.uncertainty = false;
    long inside = 0, count = 0;
    double e2 = 0, s2 = 0, t_on = 0, t_off = 0;
    for (int seed = 1; seed <= 3; ++seed) {
      synth::SynthOptions so;
      so.width_px = so.height_px = 384;
      if (c.beads) {
        so.kind = synth::ImageKind::Beads;
        so.bead_diameter_px = c.dp;
      }
      so.particle_diameter_px = c.dp;
      so.density_ppp = c.ppp;
      so.noise_sigma = c.noise;
      so.out_of_plane_loss = c.loss;
      so.seed = 100 + seed;
      synth::FieldSpec fs;
      fs.x0_px = fs.y0_px = 191.5;
      fs.u0_px = 0.31 + 0.13 * seed;
      fs.v0_px = -0.27 + 0.07 * seed;
      if (c.shear > 0) {
        fs.kind = synth::FieldKind::LinearShear;
        fs.shear_rate = c.shear;
      }
      const auto seq = synth::make_sequence(so, fs, 2);
      // Best of 3 alternating runs each: robust to what else the machine runs.
      const piv::Analyzer an_on(on, seq.frames[0].width, seq.frames[0].height);
      const piv::Analyzer an_off(off, seq.frames[0].width, seq.frames[0].height);
      piv::PivResult r;
      double best_on = 1e30, best_off = 1e30;
      for (int rep = 0; rep < 3; ++rep) {
        double t0 = now();
        r = an_on.analyze(seq.frames[0], seq.frames[1]);
        best_on = std::min(best_on, now() - t0);
        t0 = now();
        an_off.analyze(seq.frames[0], seq.frames[1]);
        best_off = std::min(best_off, now() - t0);
      }
      t_on += best_on;
      t_off += best_off;
      const auto& f = r.field;
      const auto& su = f.extra.at("uncertainty_u_px");
      const auto& sv = f.extra.at("uncertainty_v_px");
      for (std::size_t i = 2; i + 2 < f.ny(); ++i)
        for (std::size_t jx = 2; jx + 2 < f.nx(); ++jx) {
          const std::size_t k = f.index(i, jx);
          if (!f.valid[k] || !std::isfinite(su[k])) continue;
          const auto d = synth::displacement(fs, f.x[jx], f.y[i]);
          const double eu = f.u[k] - d.first, ev = f.v[k] - d.second;
          inside += (std::abs(eu) <= su[k]) + (std::abs(ev) <= sv[k]);
          count += 2;
          e2 += eu * eu + ev * ev;
          s2 += su[k] * su[k] + sv[k] * sv[k];
        }
    }
    all_in += inside;
    all_n += count;
    const double rms_e = std::sqrt(e2 / std::max(1L, count)), rms_s = std::sqrt(s2 / std::max(1L, count));
    std::printf("%-34s %8ld %9.4f %9.4f %7.2f %7.1f%% %+7.0f%%\n", c.label.c_str(), count / 2, rms_e, rms_s,
                rms_s / rms_e, 100.0 * inside / std::max(1L, count), 100.0 * (t_on / t_off - 1.0));
  }
  std::printf(
      "all cases: coverage %.1f %% (68.3 %% expected); ratio = rms sigma / rms error; cost = time with "
      "the uncertainty / without - 1\n",
      100.0 * all_in / std::max(1L, all_n));
}

// The best wall time (s) of 3 analyses of a sequence's first pair; r gets
// the result.
double best_of_3(const piv::Analyzer& an, const synth::Sequence& seq, piv::PivResult& r) {
  double best = 1e30;
  for (int rep = 0; rep < 3; ++rep) {
    const double t0 = now();
    r = an.analyze(seq.frames[0], seq.frames[1]);
    best = std::min(best, now() - t0);
  }
  return best;
}

// rms |error| (px) of the valid vectors two nodes from the border against
// synth's exact field, and their share of those nodes (%).
struct InteriorError {
  double rms_px = 0, valid_pct = 0;
};
InteriorError interior_error(const core::VectorField& f, const synth::FieldSpec& fs) {
  double e2 = 0;
  int n = 0, all = 0;
  for (std::size_t i = 2; i + 2 < f.ny(); ++i)
    for (std::size_t j = 2; j + 2 < f.nx(); ++j) {
      const std::size_t k = f.index(i, j);
      ++all;
      if (!f.valid[k]) continue;
      const auto d = synth::displacement(fs, f.x[j], f.y[i]);
      e2 += std::pow(f.u[k] - d.first, 2) + std::pow(f.v[k] - d.second, 2);
      ++n;
    }
  return {std::sqrt(e2 / std::max(n, 1)), 100.0 * n / std::max(all, 1)};
}

// Accuracy and cost against the image: particle density, diameter, noise and
// shear, one at a time from a reference (synth particles, 512 x 512, d_p 3
// px, 0.02 ppp, no noise, a uniform sub-pixel shift), for the defaults and the
// beads preset: rms error of the valid interior vectors, their share, and the
// time per pair (best of 3). Then peak locking for small particle images: u
// runs linearly from 0 to 2 px down the image, and the error's amplitude at
// the pixel period, |sum e exp(2 pi i u)| * 2 / n, is the locking bias.
void settings_table() {
  std::printf("\n== Accuracy against the images (synth particles, 512 x 512): defaults | beads preset ==\n");
  std::printf("%-26s | %9s %7s %7s | %9s %7s %7s\n", "images", "rms (px)", "valid", "ms", "rms (px)", "valid",
              "ms");
  struct Case {
    std::string label;
    double ppp = 0.02, dp = 3, noise = 0, shear = 0;
  };
  std::vector<Case> cases;
  cases.push_back({"reference (3 px, 0.02 ppp)"});
  for (double p : {0.005, 0.01, 0.05, 0.1}) cases.push_back({"density " + fmt_g(p) + " ppp", p});
  for (double d : {1.0, 1.5, 2.0, 4.0, 6.0}) cases.push_back({"diameter " + fmt_g(d) + " px", 0.02, d});
  for (double n : {2.0, 5.0, 10.0}) cases.push_back({"noise " + fmt_g(n) + " % of 255", 0.02, 3, n * 2.55});
  for (double g : {0.02, 0.05, 0.1, 0.2}) cases.push_back({"shear " + fmt_g(g), 0.02, 3, 0, g});
  core::Json beads = piv::to_json(piv::PivOptions{});
  beads.merge_patch(piv::preset_json("beads"));
  const piv::PivOptions presets[2] = {piv::PivOptions{}, piv::options_from_json(beads)};
  for (const auto& c : cases) {
    synth::SynthOptions so;
    so.density_ppp = c.ppp;
    so.particle_diameter_px = c.dp;
    so.noise_sigma = c.noise;
    so.seed = 21;
    synth::FieldSpec fs;
    fs.x0_px = fs.y0_px = 255.5;
    fs.u0_px = 0.37;
    fs.v0_px = -0.21;
    if (c.shear > 0) {
      fs.kind = synth::FieldKind::LinearShear;
      fs.shear_rate = c.shear;
    }
    const auto seq = synth::make_sequence(so, fs, 2);
    std::printf("%-26s", c.label.c_str());
    for (const auto& o : presets) {
      piv::PivResult r;
      const double best = best_of_3(piv::Analyzer(o, so.width_px, so.height_px), seq, r);
      const InteriorError e = interior_error(r.field, fs);
      std::printf(" | %9.4f %6.1f%% %7.1f", e.rms_px, e.valid_pct, best * 1e3);
    }
    std::printf("\n");
  }
  std::printf(
      "(rms of |error| over valid vectors two windows from the border; beads preset = 64>48>32 at 75 %%, "
      "CLAHE)\n");
  std::printf(
      "\n== Peak locking: u = 2 y / 511 px (0 to 2 px), v = 0; error amplitude at the pixel period ==\n");
  std::printf("%-14s %12s %12s %12s\n", "diameter (px)", "defaults", "gauss2d", "no deform");
  for (double d : {1.0, 1.5, 2.0, 3.0}) {
    synth::SynthOptions so;
    so.particle_diameter_px = d;
    so.seed = 5;
    // u sweeps 0 to 2 px down the image (a linear shear from the top row).
    synth::FieldSpec ramp;
    ramp.kind = synth::FieldKind::LinearShear;
    ramp.shear_rate = 2.0 / 511.0;
    ramp.y0_px = 0.0;
    const auto seq = synth::make_sequence(so, ramp, 2);
    std::printf("%-14s", fmt_g(d).c_str());
    for (int variant = 0; variant < 3; ++variant) {
      piv::PivOptions o;
      if (variant == 1) o.subpixel = piv::SubPixel::Gauss2D;
      if (variant == 2) o.deform = false;
      const auto r = piv::analyze(seq.frames[0], seq.frames[1], o);
      const auto& f = r.field;
      double re = 0, im = 0;
      int n = 0;
      for (std::size_t i = 2; i + 2 < f.ny(); ++i)
        for (std::size_t j = 2; j + 2 < f.nx(); ++j) {
          const std::size_t k = f.index(i, j);
          if (!f.valid[k]) continue;
          const double u = synth::displacement(ramp, f.x[j], f.y[i]).first;
          const double e = f.u[k] - u;
          re += e * std::cos(2 * M_PI * u);
          im += e * std::sin(2 * M_PI * u);
          ++n;
        }
      std::printf(" %9.4f px", 2.0 * std::hypot(re, im) / std::max(n, 1));
    }
    std::printf("\n");
  }
  std::printf(
      "(the amplitude of the error's component periodic in u with period 1 px: the bias towards whole "
      "pixels)\n");
}

// Displacements beyond the one-quarter rule: rms error and valid share with
// and without the automatic first window (defaults 64 > 32 > 16), and the
// time. synth particles, 512 x 512, interior nodes.
void large_displacements() {
  std::printf("\n== Large displacements: defaults (64>32>16) with auto_first_window on / off ==\n");
  std::printf("%-22s %6s | %9s %7s %8s | %9s %7s %8s\n", "field", "first", "rms on", "valid", "ms", "rms off",
              "valid", "ms");
  struct Case {
    std::string label;
    double u, shear;
  };
  const std::vector<Case> cases = {
      {"uniform 2 px", 2, 0},   {"uniform 12 px", 12, 0}, {"uniform 24 px", 24, 0}, {"uniform 40 px", 40, 0},
      {"uniform 60 px", 60, 0}, {"shear 0.05", 0, 0.05},  {"shear 0.1", 0, 0.1},    {"shear 0.2", 0, 0.2}};
  for (const auto& c : cases) {
    synth::SynthOptions so;
    so.seed = 7;
    synth::FieldSpec fs;
    fs.x0_px = fs.y0_px = 255.5;
    fs.u0_px = c.u;
    fs.v0_px = 0.3;
    if (c.shear > 0) {
      fs.kind = synth::FieldKind::LinearShear;
      fs.shear_rate = c.shear;
    }
    const auto seq = synth::make_sequence(so, fs, 2);
    double rms[2], valid[2], ms[2];
    int first = 0;
    for (int on = 1; on >= 0; --on) {
      piv::PivOptions o;
      o.auto_first_window = on == 1;
      piv::PivResult r;
      ms[on] = 1e3 * best_of_3(piv::Analyzer(o, so.width_px, so.height_px), seq, r);
      if (on) first = r.summary.passes.front().window_px;
      const InteriorError e = interior_error(r.field, fs);
      rms[on] = e.rms_px;
      valid[on] = e.valid_pct;
    }
    std::printf("%-22s %6d | %9.4f %6.1f%% %8.1f | %9.4f %6.1f%% %8.1f\n", c.label.c_str(), first, rms[1],
                valid[1], ms[1], rms[0], valid[0], ms[0]);
  }
  std::printf(
      "(first: the first pass's window with auto on; rms of |error| over valid interior vectors, px;"
      " best of 3 runs)\n");
}

// Sand below a black void (synth: a granular surface that moves with the
// material, 5 frames): the share of valid vectors in the void (windows
// wholly above the surface), in the sand (windows wholly below it) and the
// void's replaced vectors, with and without the automatic mask.
void sand_below_void() {
  std::printf("\n== Sand below a void (synth, 512 x 384, void 130 px deep, 4 pairs) ==\n");
  std::printf("%-40s %-5s %11s %11s %12s %9s %8s\n", "images, PIV settings", "auto", "void valid",
              "sand valid", "void replaced", "sand rms", "ms/pair");
  struct Case {
    std::string label;
    bool beads;
    double noise, slope;
  };
  const std::vector<Case> cases = {{"beads 14 px, noise 2, level; beads preset", true, 2, 0},
                                   {"beads, noise 6, surface 15 deg; beads preset", true, 6, 15},
                                   {"particles, noise 2, level; defaults", false, 2, 0},
                                   {"particles, noise 8, surface 15 deg; defaults", false, 8, 15}};
  for (const auto& c : cases)
    for (int on = 0; on <= 1; ++on) {
      synth::SynthOptions so;
      so.width_px = 512;
      so.height_px = 384;
      so.noise_sigma = c.noise;
      so.void_depth_px = 130;
      so.void_slope_deg = c.slope;
      so.seed = 3;
      if (c.beads) {
        so.kind = synth::ImageKind::Beads;
        so.bead_diameter_px = 14;
      }
      synth::FieldSpec fs;  // a shear band with dilation below the surface: the surface rises
      fs.kind = synth::FieldKind::TanhBand;
      fs.U_px = 3.0;
      fs.w_px = 20;
      fs.y0_px = 260;
      fs.dilation_px = 0.6;
      const int frames = 5;
      const auto seq = synth::make_sequence(so, fs, frames);
      core::Json j = piv::to_json(piv::PivOptions{});
      if (c.beads) j.merge_patch(piv::preset_json("beads"));
      j["mask"]["auto_mask"] = on == 1;
      const piv::PivOptions o = piv::options_from_json(j);
      const piv::Analyzer an(o, so.width_px, so.height_px);
      long vv = 0, vn = 0, sv = 0, sn = 0, vr = 0;
      double e2 = 0, ms = 0;
      for (int k = 0; k + 1 < frames; ++k) {
        const double t0 = now();
        const auto r = an.analyze(seq.frames[k], seq.frames[k + 1]);
        ms += (now() - t0) * 1e3;
        const auto& f = r.field;
        const auto& rep = f.extra.at("replaced");
        const double half = (o.windows_px.back() - 1) / 2.0;
        const auto& surf = seq.scenes[k].surface_y;
        for (std::size_t i = 0; i < f.ny(); ++i)
          for (std::size_t jx = 0; jx < f.nx(); ++jx) {
            const std::size_t n = f.index(i, jx);
            // Surface over the window's columns: its highest and lowest row.
            double top = 1e30, bottom = -1e30;
            for (int cc = int(f.x[jx] - half); cc <= int(f.x[jx] + half); ++cc) {
              top = std::min(top, surf[std::size_t(cc)]);
              bottom = std::max(bottom, surf[std::size_t(cc)]);
            }
            if (f.y[i] + half < top) {
              ++vn;
              vv += f.valid[n];
              vr += rep[n] > 0;
            } else if (f.y[i] - half > bottom + 2) {
              ++sn;
              sv += f.valid[n];
              if (f.valid[n]) {
                const auto d = synth::displacement(fs, f.x[jx], f.y[i]);
                e2 += std::pow(f.u[n] - d.first, 2) + std::pow(f.v[n] - d.second, 2);
              }
            }
          }
      }
      std::printf("%-40s %-5s %10.1f%% %10.1f%% %12ld %9.4f %8.1f\n", c.label.c_str(), on ? "on" : "off",
                  100.0 * vv / std::max(1L, vn), 100.0 * sv / std::max(1L, sn), vr,
                  std::sqrt(e2 / std::max(1L, sv)), ms / (frames - 1));
    }
  std::printf(
      "(void: windows wholly above the surface; sand: wholly below it; sand rms: valid vectors' |error|, "
      "px)\n");
}
#endif

}  // namespace

int main(int argc, char** argv) {
  try {
    const std::string mode = argc > 1 ? argv[1] : "all";
    if (mode == "speed" || mode == "all") speed();
#ifdef SHEARLAB_HAVE_SYNTH
    if (mode == "beads" || mode == "all") beads(argc > 2 ? core::Json::parse(argv[2]) : core::Json::object());
    if (mode == "large" || mode == "all") large_displacements();
    if (mode == "settings" || mode == "all") settings_table();
    if (mode == "void" || mode == "all") sand_below_void();
    if (mode == "uncertainty" || mode == "all")
      uncertainty(argc > 2 ? core::Json::parse(argv[2]) : core::Json::object());
#endif
    if (mode == "sample14" || mode == "all") {
      core::Json j = piv::to_json(piv::PivOptions{});
      if (argc > 2) j.merge_patch(core::Json::parse(argv[2]));
      sample14(piv::options_from_json(j));
    }
    if ((mode == "accuracy" || mode == "all" || mode == "table") &&
        have_anchor_data(kShared + "/data/piv_synthetic", "Accuracy and speed-accuracy table")) {
      auto cases = load_cases();
      if (mode != "table") {
        core::Json j = piv::to_json(openpiv_settings());
        if (argc > 2) j.merge_patch(core::Json::parse(argv[2]));
        const piv::PivOptions o = piv::options_from_json(j);
        std::printf("\n== Accuracy on ../shared/data/piv_synthetic, settings: %s ==\n",
                    piv::to_json(o).dump().c_str());
        accuracy(o, cases, true);
      }
      if (mode == "table" || mode == "all") table(cases);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_piv: %s\n", e.what());
    return 1;
  }
  return 0;
}
