// Which FFT is faster for PIV windows: FFTW (float, r2c/c2r, plan reused via
// new-array execute) or OpenCV's cv::dft (CCS packed real spectra,
// mulSpectrums)? Times one full window-pair cross-correlation (2 forward,
// spectrum product, 1 inverse), single thread, for 16-64 px windows.
#include <fftw3.h>

#include <chrono>
#include <cstdio>
#include <opencv2/core.hpp>
#include <random>
#include <vector>

namespace {
double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double time_fftw(int n, int reps, float& sink, unsigned flags, double* plan_s = nullptr) {
  const int nc = n * (n / 2 + 1);
  float *a = fftwf_alloc_real(n * n), *b = fftwf_alloc_real(n * n), *c = fftwf_alloc_real(n * n);
  fftwf_complex *fa = fftwf_alloc_complex(nc), *fb = fftwf_alloc_complex(nc);
  const double tp = now();
  fftwf_plan f = fftwf_plan_dft_r2c_2d(n, n, a, fa, flags);
  fftwf_plan i = fftwf_plan_dft_c2r_2d(n, n, fa, c, flags);
  if (plan_s) *plan_s = now() - tp;
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> d(0, 1);
  std::vector<float> wa(n * n), wb(n * n);
  for (auto& x : wa) x = d(rng);
  for (auto& x : wb) x = d(rng);
  const double t0 = now();
  for (int r = 0; r < reps; ++r) {
    std::copy(wa.begin(), wa.end(), a);
    std::copy(wb.begin(), wb.end(), b);
    fftwf_execute_dft_r2c(f, a, fa);
    fftwf_execute_dft_r2c(f, b, fb);
    for (int k = 0; k < nc; ++k) {
      const float ar = fa[k][0], ai = fa[k][1], br = fb[k][0], bi = fb[k][1];
      fa[k][0] = ar * br + ai * bi;
      fa[k][1] = ar * bi - ai * br;
    }
    fftwf_execute_dft_c2r(i, fa, c);
    sink += c[r % (n * n)];
  }
  const double t = (now() - t0) / reps;
  fftwf_destroy_plan(f);
  fftwf_destroy_plan(i);
  fftwf_free(a);
  fftwf_free(b);
  fftwf_free(c);
  fftwf_free(fa);
  fftwf_free(fb);
  return t;
}

double time_opencv(int n, int reps, float& sink) {
  cv::Mat wa(n, n, CV_32F), wb(n, n, CV_32F), fa, fb, prod, c;
  cv::randu(wa, 0, 1);
  cv::randu(wb, 0, 1);
  const double t0 = now();
  for (int r = 0; r < reps; ++r) {
    cv::dft(wa, fa, 0);
    cv::dft(wb, fb, 0);
    cv::mulSpectrums(fa, fb, prod, 0, true);
    cv::dft(prod, c, cv::DFT_INVERSE | cv::DFT_REAL_OUTPUT);
    sink += c.at<float>(r % n, 0);
  }
  return (now() - t0) / reps;
}
}  // namespace

int main() {
  cv::setNumThreads(1);
  float sink = 0;
  std::printf("FFT backend for one window-pair cross-correlation (single thread, us per pair)\n");
  std::printf("%8s %12s %12s %12s %8s %14s\n", "window", "FFTW measure", "FFTW estim.", "OpenCV dft", "ratio",
              "plan ms (M/E)");
  for (int n : {16, 24, 32, 48, 64}) {
    const int reps = 2000000 / (n * n) + 1000;
    double best_f = 1e9, best_e = 1e9, best_o = 1e9, plan_m = 0, plan_e = 0;
    for (int k = 0; k < 3; ++k) {
      best_f = std::min(best_f, time_fftw(n, reps, sink, FFTW_MEASURE, &plan_m));
      best_e = std::min(best_e, time_fftw(n, reps, sink, FFTW_ESTIMATE, &plan_e));
      best_o = std::min(best_o, time_opencv(n, reps, sink));
    }
    std::printf("%8d %12.2f %12.2f %12.2f %8.2f %7.1f/%5.2f\n", n, best_f * 1e6, best_e * 1e6, best_o * 1e6,
                best_o / std::min(best_f, best_e), plan_m * 1e3, plan_e * 1e3);
  }
  std::printf(
      "(us per window pair; ratio = OpenCV / best FFTW, > 1: FFTW faster; shearlab uses FFTW, plans\n"
      " cached per size for the process; plan ms = one-off planning cost, MEASURE / ESTIMATE)  [%g]\n",
      sink * 0);
  return 0;
}
