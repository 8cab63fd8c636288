// FFT cross-correlation of one window pair and the sub-pixel peak (private).
#pragma once

#include <fftw3.h>

#include <vector>

#include "shearlab/piv/options.hpp"

namespace shearlab::piv::detail {

/// Result of correlating one window pair. dx, dy: position of the
/// correlation peak = displacement of B's content relative to A's (px).
struct Peak {
  float dx = 0.0f, dy = 0.0f;
  float correlation = 0.0f;  ///< zero-normalised coefficient at the integer peak, [-1, 1]
  float peak_ratio = 0.0f;   ///< highest / highest outside its 5x5 neighbourhood (capped at 100)
  bool ok = false;           ///< false: blank window (std below the limit) or no fit
  int ix = 0, iy = 0;        ///< integer peak (signed shift)
  /// The samples the sub-pixel fit used (FFTW's unnormalised correlation,
  /// divided by the overlap fraction where unbiased): the peak and its +-1
  /// neighbours along x, y. The fits are scale-free, so no normalisation.
  float c0 = 0.0f, cxm = 0.0f, cxp = 0.0f, cym = 0.0f, cyp = 0.0f;
  /// From a direct sum of products to those samples: count / overlap
  /// fraction at the peak (the +-1 samples' own fractions differ by ~1/n).
  float gain = 1.0f;
  SubPixel kind = SubPixel::Gauss3;  ///< the estimator run() used (uncertainty() propagates through it)
};

/// Standard uncertainty of a vector's two components (px), from correlation
/// statistics; NaN where it cannot be estimated.
struct Uncertainty {
  float u = 0.0f, v = 0.0f;
};

/// Circular cross-correlation of n x n windows by FFTW (single precision).
/// One per thread and window size: it owns aligned buffers; the FFTW plans
/// are created once per size for the process (under a lock, FFTW_ESTIMATE)
/// and shared, since executing a plan on other arrays is thread-safe.
class Correlator {
 public:
  explicit Correlator(int n);
  ~Correlator();
  Correlator(const Correlator&) = delete;
  Correlator& operator=(const Correlator&) = delete;

  int n() const { return n_; }
  /// Row-major n x n inputs the caller fills with window A and window B.
  float* a() { return a_; }
  float* b() { return b_; }
  /// Correlates a() with b() (both are overwritten).
  /// c(s) = sum_x a'(x) b'(x + s) / sqrt(sum a'^2 sum b'^2), a' = a - mean(a).
  /// unbias: divide the samples around the peak by the fraction of
  /// overlapping pixels before the sub-pixel fit.
  Peak run(SubPixel subpixel, float min_std, bool unbias);
  /// Correlation-statistics uncertainty (Wieneke 2015, Meas. Sci. Technol.
  /// 26:074002) of the peak pk that run() found on the windows the caller
  /// has filled into a() and b() again (both are overwritten). Each pixel
  /// pair's share of the peak's asymmetry, dC(x) = a(x) b(x+s+e) -
  /// a(x+e) b(x+s), is summed into its variance with the covariance of
  /// neighbours within a particle image radius (from the peak's width); a
  /// change of +-sigma/2 in the two side samples moves the sub-pixel fit by
  /// the standard uncertainty.
  Uncertainty uncertainty(const Peak& pk);

 private:
  int n_;
  bool unbias_ = true;
  float *a_, *b_, *corr_;
  std::vector<float> dc_;      ///< uncertainty(): per-pixel asymmetry
  std::vector<float> prefix_;  ///< uncertainty(): its summed-area table
  std::vector<int> idx_;       ///< uncertainty(): wrapped column indices
  fftwf_complex *fa_, *fb_;
  fftwf_plan forward_, inverse_;
};

/// Sub-pixel offset of a peak from three samples (left, centre, right).
float subpixel_1d(float cm, float c0, float cp, SubPixel kind);

}  // namespace shearlab::piv::detail
