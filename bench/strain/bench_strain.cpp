// bench_strain: the speed / noise / resolution trade of the gradient
// estimate, as tables a user picks a neighbourhood from.
//
//  1. Cost per field (ms) against grid size and neighbourhood (central
//     differences, plane fits of radius r = 1..8), single thread and all
//     threads, best of 5.
//  2. Noise: a zero-strain field plus Gaussian displacement noise (sigma px,
//     default 0.05 px, a typical PIV random error) on a grid of spacing h
//     (default 8 px: 16 px windows at 50 % overlap): the standard deviation
//     of exx and exy against the fit size, beside the least-squares
//     prediction sigma / (h sqrt(N S2)), S2 = sum of k^2 over the window.
//  3. Resolution: u = A sin(2 pi x / P) for periods P = 4..64 h: the gain
//     (measured amplitude of du/dx over the true one) per fit size.
//
//  4. --bands: the total error (bias + noise) of a shear band's gradient per
//     estimator, on analytic bands with noise and on bead images through PIV.
//
// Usage: bench_strain [--sigma PX] [--spacing PX] [--quick] | --bands
#include <malloc.h>
#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "shearlab/core/field.hpp"
#include "shearlab/strain/shear_zone.hpp"
#include "shearlab/strain/strain.hpp"
#ifdef SHEARLAB_HAVE_SYNTH
#include "shearlab/piv/piv.hpp"
#include "shearlab/synth/synth.hpp"
#endif

using namespace shearlab;

namespace {
constexpr double kPi = 3.14159265358979323846;

core::VectorField grid(std::size_t n, double h) {
  core::VectorField f;
  for (std::size_t j = 0; j < n; ++j) f.x.push_back(double(j) * h);
  for (std::size_t i = 0; i < n; ++i) f.y.push_back(double(i) * h);
  f.allocate();
  return f;
}

strain::StrainOptions fit(int r) {
  strain::StrainOptions o;
  if (r == 0)
    o.gradient.method = strain::GradientMethod::CentralDifference;
  else
    o.gradient.fit_radius_nodes = r;
  return o;
}
std::string name(int r) {
  return r == 0 ? "central diff" : std::to_string(2 * r + 1) + "x" + std::to_string(2 * r + 1) + " fit";
}

double best_ms(const core::VectorField& f, const strain::StrainOptions& o, int reps) {
  double best = 1e30;
  for (int k = 0; k < reps; ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    auto s = strain::compute(f, o, 0.0);
    const auto t1 = std::chrono::steady_clock::now();
    best = std::min(best, std::chrono::duration<double, std::milli>(t1 - t0).count());
    if (s.exx.empty()) std::puts("");  // keep the work observable
  }
  return best;
}

double stddev(const std::vector<double>& v) {
  double s = 0, s2 = 0, n = 0;
  for (double a : v)
    if (std::isfinite(a)) {
      s += a;
      s2 += a * a;
      n += 1;
    }
  return std::sqrt(std::max(0.0, s2 / n - (s / n) * (s / n)));
}
}  // namespace

// Total error of a band's gradient (smoothing bias + noise) per estimator:
// the peak of the row-averaged |du/dy| against U/(2w), the 30 % zone width
// (strain's per-column measure) against 2w acosh(1/sqrt(0.3)), and the rms
// of du/dy - truth over the nodes within 3w of the band, over the peak.
struct BandScore {
  double peak_pct, width_nodes, rms_pct;
};
BandScore score_band(const core::VectorField& f, double U, double w, double y0, int r, double h) {
  strain::StrainOptions o;
  if (r == 0)
    o.gradient.method = strain::GradientMethod::CentralDifference;
  else
    o.gradient.fit_radius_nodes = r;
  const auto s = strain::compute(f, o, 0.0);
  const auto z = strain::shear_zones(s.x, s.y, s.dudy, o.shear_zone);
  const std::size_t nx = s.x.size(), ny = s.y.size();
  const double peak = U / (2 * w);
  double best = 0, e2 = 0;
  long n = 0;
  for (std::size_t i = 0; i < ny; ++i) {
    double row = 0;
    long m = 0;
    for (std::size_t j = 2; j + 2 < nx; ++j) {
      const double g = s.dudy[i * nx + j];
      if (!std::isfinite(g)) continue;
      row += g;
      ++m;
      if (std::abs(s.y[i] - y0) < 3 * w) {
        const double t = peak / std::pow(std::cosh((s.y[i] - y0) / w), 2);
        e2 += (g - t) * (g - t);
        ++n;
      }
    }
    if (m) best = std::max(best, std::abs(row / m));
  }
  const double width = 2 * w * std::acosh(1 / std::sqrt(0.3));
  return {100 * (best / peak - 1), (z.levels[0].mean_width - width) / h,
          100 * std::sqrt(e2 / std::max(1L, n)) / peak};
}

void band_errors() {
  const int radii[] = {0, 1, 2, 3};
  const char* names[] = {"central diff", "3x3 fit", "5x5 fit", "7x7 fit"};
  std::printf("\n== Total error of a shear band's gradient by estimator (bias + noise) ==\n");
  std::printf(
      "peak: row-averaged max |du/dy| vs U/(2w), %%; width: 30 %% zone width - truth, nodes; rms: "
      "du/dy - truth within 3w, %% of the peak\n");
  std::printf("%-44s", "case");
  for (const char* n : names) std::printf(" | %-22s", n);
  std::printf("\n%-44s", "");
  for (int k = 0; k < 4; ++k) std::printf(" | %6s %7s %7s", "peak", "width", "rms");
  std::printf("\n");
  auto print = [&](const std::string& label, const std::function<BandScore(int)>& run) {
    std::printf("%-44s", label.c_str());
    for (int r : radii) {
      const BandScore b = run(r);
      std::printf(" | %+5.1f%% %+7.2f %6.1f%%", b.peak_pct, b.width_nodes, b.rms_pct);
    }
    std::printf("\n");
  };
  // Analytic bands sampled on an 8 px grid (16 px windows at 50 %), with
  // Gaussian displacement noise of a PIV's random error.
  const double h = 8.0, U = 2.0;
  for (double wn : {1.5, 3.0, 6.0, 12.0})
    for (double sigma : {0.0, 0.02, 0.05}) {
      const double w = wn * h, y0 = 48.3 * h;
      auto f = grid(96, h);
      std::mt19937 rng(5);
      std::normal_distribution<double> noise(0.0, 1.0);
      for (std::size_t i = 0; i < f.ny(); ++i)
        for (std::size_t j = 0; j < f.nx(); ++j) {
          const std::size_t k = f.index(i, j);
          f.u[k] = 0.5 * U * (1 + std::tanh((f.y[i] - y0) / w)) + (sigma > 0 ? sigma * noise(rng) : 0.0);
          f.v[k] = sigma > 0 ? sigma * noise(rng) : 0.0;
        }
      char label[96];
      std::snprintf(label, sizeof label, "analytic, w = %.1f nodes, noise %.2f px", wn, sigma);
      print(label, [&](int r) { return score_band(f, U, w, y0, r, h); });
    }
#ifdef SHEARLAB_HAVE_SYNTH
  // Bead images (synth, 14 px beads, noise 2) through PIV with the beads
  // preset (32 px windows, 8 px grid): the field strain gets in practice.
  for (double w : {12.0, 24.0, 48.0}) {
    synth::SynthOptions so;
    so.kind = synth::ImageKind::Beads;
    so.width_px = 512;
    so.height_px = 512;
    so.noise_sigma = 2;
    so.seed = 4;
    synth::FieldSpec fs;
    fs.kind = synth::FieldKind::TanhBand;
    fs.U_px = 3.0;
    fs.w_px = w;
    fs.y0_px = 255.5;
    const auto seq = synth::make_sequence(so, fs, 2);
    core::Json j = piv::to_json(piv::PivOptions{});
    j.merge_patch(piv::preset_json("beads"));
    const auto r = piv::analyze(seq.frames[0], seq.frames[1], piv::options_from_json(j));
    // synth's band: u = U s(y) with s = (1 - tanh((y - y0)/w)) / 2, i.e. -du/dy
    // has the tanh band's shape; flip u so the peak is positive.
    core::VectorField f = r.field;
    for (auto& u : f.u) u = -u;
    const double hh = f.y[1] - f.y[0];
    char label[96];
    std::snprintf(label, sizeof label, "beads 14 px via PIV (beads preset), w = %.0f px", w);
    print(label, [&](int rr) { return score_band(f, fs.U_px, w, fs.y0_px, rr, hh); });
  }
#endif
}

#ifdef SHEARLAB_HAVE_SYNTH
// DIC Challenge Sample 14 through PIV (defaults) and strain: the gain of
// exx (the column mean over the truth, by least squares in 128 px bands of
// x) against the local period of the chirp u = 0.1 sin(n k1 (x - 100)^2),
// exx = du/dx = 0.2 n k1 (x - 100) cos(...), per estimator.
void sample14() {
  const std::string d = std::string(SHEARLAB_TEST_DATA_DIR) + "/dice_challenge14/";
  const auto ref = piv::load_image(d + "Sample14 Reference.tif");
  const double k1 = 3.3115e-6;
  const int radii[] = {0, 1, 2, 3};
  std::printf(
      "\n== DIC Challenge Sample 14 through PIV (defaults, 16 px windows, 8 px grid): gain of exx ==\n");
  for (int n : {3, 5}) {
    const auto def = piv::load_image(d + "Sample14 L" + std::to_string(n) + " Amp0.1b.tif");
    const auto r = piv::analyze(ref, def, piv::PivOptions{});
    std::printf("L%d: local period (px) | central diff | 3x3 fit | 5x5 fit | 7x7 fit\n", n);
    std::vector<strain::StrainField> fields;
    for (int rr : radii) {
      strain::StrainOptions o;
      if (rr == 0)
        o.gradient.method = strain::GradientMethod::CentralDifference;
      else
        o.gradient.fit_radius_nodes = rr;
      fields.push_back(strain::compute(r.field, o, 0.0));
    }
    const auto& f = r.field;
    for (double x0 = 228.0; x0 + 128 < f.x.back(); x0 += 128.0) {
      const double xm = x0 + 64 - 100;
      std::printf("  %8.0f      ", 2 * kPi / (2 * n * k1 * xm));
      for (const auto& sf : fields) {
        double mt = 0, tt = 0;
        for (std::size_t j = 0; j < f.nx(); ++j) {
          const double x = f.x[j];
          if (x < x0 || x >= x0 + 128) continue;
          double sum = 0;
          int c = 0;
          for (std::size_t i = 4; i + 4 < f.ny(); ++i) {
            const double e = sf.exx[f.index(i, j)];
            if (std::isfinite(e)) {
              sum += e;
              ++c;
            }
          }
          if (!c) continue;
          const double tr = 0.2 * n * k1 * (x - 100) * std::cos(n * k1 * (x - 100) * (x - 100));
          mt += sum / c * tr;
          tt += tr * tr;
        }
        std::printf(" | %8.3f", tt > 0 ? mt / tt : NAN);
      }
      std::printf("\n");
    }
  }
  std::printf("(gain 1 = the commanded strain's amplitude; the final PIV window is 16 px)\n");
}
#endif

int main(int argc, char** argv) {
  double sigma = 0.05, h = 8.0;
  bool quick = false;
  for (int a = 1; a < argc; ++a) {
    if (!std::strcmp(argv[a], "--sigma") && a + 1 < argc)
      sigma = std::atof(argv[++a]);
    else if (!std::strcmp(argv[a], "--spacing") && a + 1 < argc)
      h = std::atof(argv[++a]);
    else if (!std::strcmp(argv[a], "--quick"))
      quick = true;
    else if (!std::strcmp(argv[a], "--bands")) {
      band_errors();
      return 0;
    }
#ifdef SHEARLAB_HAVE_SYNTH
    else if (!std::strcmp(argv[a], "--sample14")) {
      sample14();
      return 0;
    }
#endif
    else {
      std::fprintf(stderr,
                   "usage: bench_strain [--sigma PX] [--spacing PX] [--quick] | --bands | --sample14\n");
      return 2;
    }
  }
  // As `shearlab strain` does (app/cmd_strain.cpp): reuse freed memory
  // instead of page-faulting fresh maps for every field.
  mallopt(M_MMAP_THRESHOLD, 256 << 20);
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
  const std::vector<int> radii = {0, 1, 2, 3, 5, 8};
  const int threads = omp_get_max_threads();

  std::printf("## 1. Cost per field, ms (best of 5; 1 thread / %d threads)\n\n", threads);
  std::printf("| grid | %s |\n|---|", [&] {
    static std::string s;
    for (int r : radii) s += (s.empty() ? "" : " | ") + name(r);
    return s.c_str();
  }());
  for (std::size_t k = 0; k < radii.size(); ++k) std::printf("---|");
  std::printf("\n");
  std::vector<std::size_t> sizes = {64, 128, 256, 512};
  if (quick) sizes = {64, 128};
  for (std::size_t n : sizes) {
    auto f = grid(n, h);
    std::mt19937 rng(1);
    std::normal_distribution<double> g(0, 1);
    for (std::size_t k = 0; k < f.size(); ++k) {
      f.u[k] = g(rng);
      f.v[k] = g(rng);
    }
    std::printf("| %zu x %zu |", n, n);
    for (int r : radii) {
      omp_set_num_threads(1);
      const double t1 = best_ms(f, fit(r), 5);
      omp_set_num_threads(threads);
      const double tn = best_ms(f, fit(r), 5);
      std::printf(" %.2f / %.2f |", t1, tn);
    }
    std::printf("\n");
  }

  std::printf("\n## 2. Strain noise on a zero-strain field, sigma = %.3g px, spacing h = %.3g px\n\n", sigma,
              h);
  std::printf(
      "| gradient | window (px) | std exx | std exy | LSQ prediction for exx |\n|---|---|---|---|---|\n");
  {
    auto f = grid(quick ? 96 : 192, h);
    std::mt19937 rng(7);
    std::normal_distribution<double> g(0, sigma);
    for (std::size_t k = 0; k < f.size(); ++k) {
      f.u[k] = g(rng);
      f.v[k] = g(rng);
    }
    for (int r : radii) {
      const auto s = strain::compute(f, fit(r), 0.0);
      // Interior only: edge windows are one-sided and noisier.
      std::vector<double> exx, exy;
      const std::size_t m = std::size_t(std::max(1, r));
      for (std::size_t i = m; i + m < f.ny(); ++i)
        for (std::size_t j = m; j + m < f.nx(); ++j) {
          exx.push_back(s.exx[f.index(i, j)]);
          exy.push_back(s.exy[f.index(i, j)]);
        }
      double pred;
      if (r == 0) {
        pred = sigma / (h * std::sqrt(2.0));
      } else {
        const double s2 = double(r) * (r + 1) * (2 * r + 1) / 3.0;  // sum k^2, k = -r..r
        pred = sigma / (h * std::sqrt(double(2 * r + 1) * s2));
      }
      std::printf("| %s | %.0f | %.2e | %.2e | %.2e |\n", name(r).c_str(), (r == 0 ? 3.0 : 2.0 * r + 1) * h,
                  stddev(exx), stddev(exy), pred);
    }
  }

  std::printf(
      "\n## 3. Gain on a sinusoidal strain u = A sin(2 pi x / P) (measured / true amplitude of du/dx)\n\n");
  const std::vector<double> periods = {4, 6, 8, 12, 16, 24, 32, 64};
  std::printf("| gradient |");
  for (double p : periods) std::printf(" P = %g h |", p);
  std::printf("\n|---|");
  for (std::size_t k = 0; k < periods.size(); ++k) std::printf("---|");
  std::printf("\n");
  for (int r : radii) {
    std::printf("| %s |", name(r).c_str());
    for (double P : periods) {
      auto f = grid(160, h);
      const double A = 0.1, k = 2 * kPi / (P * h);
      for (std::size_t i = 0; i < f.ny(); ++i)
        for (std::size_t j = 0; j < f.nx(); ++j) f.u[f.index(i, j)] = A * std::sin(k * f.x[j]);
      const auto s = strain::compute(f, fit(r), 0.0);
      // Amplitude by projection on cos(k x) over the interior row 80.
      double num = 0, den = 0;
      const std::size_t m = std::size_t(std::max(1, r));
      for (std::size_t j = m; j + m < f.nx(); ++j) {
        const double c = std::cos(k * f.x[j]);
        num += s.dudx[f.index(80, j)] * c;
        den += c * c;
      }
      std::printf(" %.3f |", num / den / (A * k));
    }
    std::printf("\n");
  }
  std::printf(
      "\nRule of thumb: a plane fit of side W = (2r+1) h keeps > 94 %% of a strain whose period exceeds 4 W\n"
      "(continuous limit 3 (sin a - a cos a) / a^3, a = pi W / P) and divides the noise of central\n"
      "differences by sqrt((2r+1) S2 / 2).\n");
  return 0;
}
