// FFT cross-correlation of one window pair and the sub-pixel peak (private).
#pragma once

#include <fftw3.h>

#include "shearlab/piv/options.hpp"

namespace shearlab::piv::detail {

/// Result of correlating one window pair. dx, dy: position of the
/// correlation peak = displacement of B's content relative to A's (px).
struct Peak {
  float dx = 0.0f, dy = 0.0f;
  float correlation = 0.0f;  ///< zero-normalised coefficient at the integer peak, [-1, 1]
  float peak_ratio = 0.0f;   ///< highest / highest outside its 5x5 neighbourhood (capped at 100)
  bool ok = false;           ///< false: blank window (std below the limit) or no fit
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

 private:
  int n_;
  bool unbias_ = true;
  float *a_, *b_, *corr_;
  fftwf_complex *fa_, *fb_;
  fftwf_plan forward_, inverse_;
};

/// Sub-pixel offset of a peak from three samples (left, centre, right).
float subpixel_1d(float cm, float c0, float cp, SubPixel kind);

}  // namespace shearlab::piv::detail
