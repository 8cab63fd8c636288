#include "correlate.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <mutex>
#include <new>
#include <utility>

namespace shearlab::piv::detail {

namespace {

// Plans per window size, for the life of the process (a handful of sizes),
// made under a lock (FFTW's planner is not thread-safe). The cache owns them:
// at exit it destroys every plan and FFTW's planner state, so LeakSanitizer
// finds nothing left (the plans are used only while a run is going on).
class PlanCache {
 public:
  PlanCache() = default;
  PlanCache(const PlanCache&) = delete;
  PlanCache& operator=(const PlanCache&) = delete;
  ~PlanCache() {
    for (auto& [n, p] : plans_) {
      fftwf_destroy_plan(p.first);
      fftwf_destroy_plan(p.second);
    }
    fftwf_cleanup();
  }
  std::pair<fftwf_plan, fftwf_plan> get(int n) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = plans_.find(n);
    if (it != plans_.end()) return it->second;
    const int nc = n * (n / 2 + 1);
    float* r = fftwf_alloc_real(static_cast<std::size_t>(n) * n);
    fftwf_complex* c = fftwf_alloc_complex(nc);
    // ESTIMATE: on 16-64 px windows its plans run as fast as MEASURE's
    // (bench_fft) without MEASURE's first-call planning time per size.
    fftwf_plan f = fftwf_plan_dft_r2c_2d(n, n, r, c, FFTW_ESTIMATE);
    fftwf_plan i = fftwf_plan_dft_c2r_2d(n, n, c, r, FFTW_ESTIMATE);
    fftwf_free(r);
    fftwf_free(c);
    plans_[n] = {f, i};
    return {f, i};
  }

 private:
  std::mutex mutex_;
  std::map<int, std::pair<fftwf_plan, fftwf_plan>> plans_;
};

std::pair<fftwf_plan, fftwf_plan> plans_for(int n) {
  static PlanCache cache;
  return cache.get(n);
}

// Removes the mean; returns the energy sum (x - mean)^2. The simd
// reductions let the compiler vectorise (float sums are not reassociated
// otherwise).
float center(float* w, int count) {
  float s = 0.0f;
#pragma omp simd reduction(+ : s)
  for (int k = 0; k < count; ++k) s += w[k];
  const float mean = s / count;
  float e = 0.0f;
#pragma omp simd reduction(+ : e)
  for (int k = 0; k < count; ++k) {
    w[k] -= mean;
    e += w[k] * w[k];
  }
  return e;
}

// Two 4-lane maxima when count is a multiple of 8 (every window size but
// the odd ones): GCC does not vectorise a float max reduction by itself, and
// the peak search reads the whole plane twice per correlation.
float max_of(const float* p, int count) {
  float m = p[0];
  int k = 0;
  if (count >= 8) {
    typedef float v4f __attribute__((vector_size(16)));
    v4f m0, m1, x;
    std::memcpy(&m0, p, sizeof m0);
    std::memcpy(&m1, p + 4, sizeof m1);
    for (k = 8; k + 8 <= count; k += 8) {
      std::memcpy(&x, p + k, sizeof x);
      m0 = m0 < x ? x : m0;
      std::memcpy(&x, p + k + 4, sizeof x);
      m1 = m1 < x ? x : m1;
    }
    m0 = m0 < m1 ? m1 : m0;
    m = std::max(std::max(m0[0], m0[1]), std::max(m0[2], m0[3]));
  }
  for (; k < count; ++k) m = std::max(m, p[k]);
  return m;
}
}  // namespace

Correlator::Correlator(int n) : n_(n) {
  const std::size_t nr = static_cast<std::size_t>(n) * n, nc = static_cast<std::size_t>(n) * (n / 2 + 1);
  a_ = fftwf_alloc_real(nr);
  b_ = fftwf_alloc_real(nr);
  corr_ = fftwf_alloc_real(nr);
  fa_ = fftwf_alloc_complex(nc);
  fb_ = fftwf_alloc_complex(nc);
  if (!a_ || !b_ || !corr_ || !fa_ || !fb_) throw std::bad_alloc();
  auto p = plans_for(n);
  forward_ = p.first;
  inverse_ = p.second;
}

Correlator::~Correlator() {
  fftwf_free(a_);
  fftwf_free(b_);
  fftwf_free(corr_);
  fftwf_free(fa_);
  fftwf_free(fb_);
}

float subpixel_1d(float cm, float c0, float cp, SubPixel kind) {
  if (kind != SubPixel::Parabolic && cm > 0.0f && c0 > 0.0f && cp > 0.0f) {
    // Three-point Gaussian (Willert & Gharib 1991, eq. 9).
    const float lm = std::log(cm), l0 = std::log(c0), lp = std::log(cp);
    const float den = 2.0f * (lm - 2.0f * l0 + lp);
    if (den < 0.0f) return std::clamp((lm - lp) / den, -0.5f, 0.5f);
  }
  // Parabola through the three samples (fallback for non-positive values).
  const float den = 2.0f * (cm - 2.0f * c0 + cp);
  if (den < 0.0f) return std::clamp((cm - cp) / den, -0.5f, 0.5f);
  return 0.0f;
}

Peak Correlator::run(SubPixel subpixel, float min_std, bool unbias) {
  unbias_ = unbias;
  const int n = n_, count = n * n;
  Peak pk;
  const float ea = center(a_, count), eb = center(b_, count);
  const float lim = min_std * min_std * count;
  if (!(ea > lim) || !(eb > lim) || ea <= 0.0f || eb <= 0.0f) return pk;
  fftwf_execute_dft_r2c(forward_, a_, fa_);
  fftwf_execute_dft_r2c(forward_, b_, fb_);
  // Cross-spectrum conj(A) * B: its inverse is c(s) = sum a(x) b(x + s).
  const int nc = n * (n / 2 + 1);
  for (int k = 0; k < nc; ++k) {
    const float ar = fa_[k][0], ai = fa_[k][1], br = fb_[k][0], bi = fb_[k][1];
    fa_[k][0] = ar * br + ai * bi;
    fa_[k][1] = ar * bi - ai * br;
  }
  fftwf_execute_dft_c2r(inverse_, fa_, corr_);
  const float norm = 1.0f / (static_cast<float>(count) * std::sqrt(ea * eb));

  const float cmax = max_of(corr_, count);
  if (!std::isfinite(cmax)) return pk;
  int best = 0;
  while (best + 1 < count && corr_[best] != cmax) ++best;
  const int r0 = best / n, c0 = best % n;
  // Second peak: the highest value outside the 5x5 (circular) neighbourhood.
  float second = -1e30f;
  for (int r = 0; r < n; ++r) {
    int dr = std::abs(r - r0);
    dr = std::min(dr, n - dr);
    const float* row = corr_ + r * n;
    if (dr <= 2) {
      for (int c = 0; c < n; ++c) {
        int dc = std::abs(c - c0);
        dc = std::min(dc, n - dc);
        if (dc > 2) second = std::max(second, row[c]);
      }
    } else {
      second = std::max(second, max_of(row, n));
    }
  }
  pk.correlation = cmax * norm;
  pk.peak_ratio = second > 0.0f ? std::min(100.0f, cmax / second) : 100.0f;

  // Signed shift of a correlation index: 0..n/2-1 positive, n/2..n-1 negative.
  auto shift_of = [n](int i) { return i < n / 2 ? i : i - n; };
  // At integer shift (sx, sy) only (n - |sx|)(n - |sy|) of the n^2 products
  // pair the same content; the wrapped-around rest is uncorrelated. Dividing
  // by that fraction (the unbiased correlation estimator, e.g. Raffel et al.,
  // PIV, 2018, sec. 5.4) removes the resulting narrowing of the peak, which
  // otherwise pulls the 3-point fits towards the integer (a gain of ~0.7 on
  // 0.1 px with 16 px windows of DIC speckle).
  auto at = [&](int r, int c) {
    r = (r + n) % n;
    c = (c + n) % n;
    const float v = corr_[r * n + c];
    if (!unbias_) return v;
    const float fy = 1.0f - std::abs(shift_of(r)) / float(n), fx = 1.0f - std::abs(shift_of(c)) / float(n);
    return v / (fx * fy);
  };
  const float cc = at(r0, c0);
  pk.c0 = cc;
  pk.kind = subpixel;
  pk.cxm = at(r0, c0 - 1);
  pk.cxp = at(r0, c0 + 1);
  pk.cym = at(r0 - 1, c0);
  pk.cyp = at(r0 + 1, c0);
  // at() = (FFTW's unnormalised inverse: count x the sum) / overlap fraction.
  pk.gain = static_cast<float>(count);
  if (unbias_)
    pk.gain /= (1.0f - std::abs(shift_of(r0)) / float(n)) * (1.0f - std::abs(shift_of(c0)) / float(n));
  float sx = 0.0f, sy = 0.0f;
  bool fitted = false;
  if (subpixel == SubPixel::Gauss2D) {
    // 9-point least-squares fit of ln c = a + b x + c y + d x^2 + e xy + f y^2
    // on the 3x3 neighbourhood (Nobach & Honkanen 2005, Exp. Fluids 38:511).
    float L[3][3];
    bool positive = true;
    for (int i = -1; i <= 1; ++i)
      for (int j = -1; j <= 1; ++j) {
        const float v = at(r0 + i, c0 + j);
        positive = positive && v > 0.0f;
        L[i + 1][j + 1] = positive ? std::log(v) : 0.0f;
      }
    if (positive) {
      float s0 = 0, sx1 = 0, sy1 = 0, sxx = 0, syy = 0, sxy = 0;
      for (int i = -1; i <= 1; ++i)
        for (int j = -1; j <= 1; ++j) {
          const float l = L[i + 1][j + 1];
          s0 += l;
          sx1 += j * l;
          sy1 += i * l;
          sxx += j * j * l;
          syy += i * i * l;
          sxy += i * j * l;
        }
      const float b = sx1 / 6.0f, c = sy1 / 6.0f, e = sxy / 4.0f;
      const float d = sxx / 2.0f - s0 / 3.0f, f = syy / 2.0f - s0 / 3.0f;
      const float det = 4.0f * d * f - e * e;
      if (d < 0.0f && f < 0.0f && det > 0.0f) {
        const float x = (e * c - 2.0f * f * b) / det, y = (e * b - 2.0f * d * c) / det;
        if (std::abs(x) <= 1.0f && std::abs(y) <= 1.0f) {
          sx = x;
          sy = y;
          fitted = true;
        }
      }
    }
  }
  if (!fitted) {
    sx = subpixel_1d(at(r0, c0 - 1), cc, at(r0, c0 + 1), subpixel);
    sy = subpixel_1d(at(r0 - 1, c0), cc, at(r0 + 1, c0), subpixel);
  }
  // Index -> signed shift: 0..n/2-1 positive, n/2..n-1 negative.
  const int ix = shift_of(c0), iy = shift_of(r0);
  pk.ix = ix;
  pk.iy = iy;
  pk.dx = ix + sx;
  pk.dy = iy + sy;
  pk.ok = std::isfinite(pk.dx) && std::isfinite(pk.dy);
  return pk;
}

namespace {
// The displacement that moving the two side samples of a peak apart by
// delta (cm + delta/2, cp - delta/2 about their mean) gives the 3-point fit:
// the propagation of a sample error through the estimator, unclamped.
float fit_sensitivity(float cm, float c0, float cp, float delta, SubPixel kind) {
  const float mean = 0.5f * (cm + cp), c1 = mean - 0.5f * delta, c2 = mean + 0.5f * delta;
  if (kind != SubPixel::Parabolic && c1 > 0.0f && c0 > 0.0f) {
    const float den = 2.0f * (2.0f * std::log(c0) - std::log(c1) - std::log(c2));
    if (den > 0.0f) return (std::log(c2) - std::log(c1)) / den;
  }
  const float den = 2.0f * (2.0f * c0 - c1 - c2);
  return den > 0.0f ? (c2 - c1) / den : std::numeric_limits<float>::quiet_NaN();
}
}  // namespace

Uncertainty Correlator::uncertainty(const Peak& pk) {
  const int n = n_, count = n * n;
  center(a_, count);
  center(b_, count);
  // Particle image radius from the peak's width: a Gaussian peak of sigma s
  // has c(+-1)/c(0) = exp(-1/(2 s^2)), and s = sqrt(2) sigma_particle, so the
  // radius d/2 = 2 sigma_particle = sqrt(2) s. The shares dC of pixels
  // closer than that come from the same particle images and are correlated.
  const float ratio = 0.25f * (pk.cxm + pk.cxp + pk.cym + pk.cyp) / pk.c0;
  float s = 1.0f;
  if (ratio > 0.0f && ratio < 1.0f) s = std::sqrt(-0.5f / std::log(ratio));
  const int L = std::clamp(static_cast<int>(std::lround(std::sqrt(2.0f) * s)), 1, std::max(1, n / 4));
  dc_.resize(static_cast<std::size_t>(count));
  prefix_.resize(static_cast<std::size_t>(n + 1) * (n + 1));
  idx_.resize(static_cast<std::size_t>(4 * n));
  auto sigma_along = [&](int ex, int ey) {
    // dC(x) = a(x) b(x + s0 + e) - a(x + e) b(x + s0), circular as the FFT
    // correlation is: the shares sum exactly to C(s0 + e) - C(s0 - e).
    float* dc = dc_.data();
    if (pk.ix == 0 && pk.iy == 0) {
      // The output pass's peak is at 0 nearly always: contiguous rows, only
      // the last column (or row) wraps around.
      for (int r = 0; r < n; ++r) {
        const float* ar = a_ + r * n;
        const float* br = b_ + r * n;
        float* d = dc + r * n;
        if (ex) {
          for (int c = 0; c + 1 < n; ++c) d[c] = ar[c] * br[c + 1] - ar[c + 1] * br[c];
          d[n - 1] = ar[n - 1] * br[0] - ar[0] * br[n - 1];
        } else {
          const float* ar1 = a_ + ((r + 1) % n) * n;
          const float* br1 = b_ + ((r + 1) % n) * n;
          for (int c = 0; c < n; ++c) d[c] = ar[c] * br1[c] - ar1[c] * br[c];
        }
      }
    } else {
      // Wrapped column indices once per direction (no modulo in the loop).
      int* cb = idx_.data();
      int* cbe = cb + n;
      int* cae = cbe + n;
      for (int c = 0; c < n; ++c) {
        cb[c] = (c + pk.ix + 2 * n) % n;
        cbe[c] = (c + pk.ix + ex + 2 * n) % n;
        cae[c] = (c + ex) % n;
      }
      for (int r = 0; r < n; ++r) {
        const float* ar = a_ + r * n;
        const float* are = a_ + ((r + ey) % n) * n;
        const float* br = b_ + ((r + pk.iy + 2 * n) % n) * n;
        const float* bre = b_ + ((r + pk.iy + ey + 2 * n) % n) * n;
        float* d = dc + r * n;
        for (int c = 0; c < n; ++c) d[c] = ar[c] * bre[cbe[c]] - are[cae[c]] * br[cb[c]];
      }
    }
    const float self = center(dc, count);  // deviations from the mean share, and their energy
    // Summed-area table of the deviations, for the box sums of the covariance.
    const int w = n + 1;
    float* P = prefix_.data();
    for (int c = 0; c <= n; ++c) P[c] = 0.0f;
    for (int r = 0; r < n; ++r) {
      float* pr = P + (r + 1) * w;
      const float* pp = P + r * w;
      const float* d = dc + r * n;
      pr[0] = 0.0f;
      float row = 0.0f;
      for (int c = 0; c < n; ++c) {
        row += d[c];
        pr[c + 1] = pp[c + 1] + row;
      }
    }
    double cov = 0.0;
    for (int r = 0; r < n; ++r) {
      const float* p1 = P + std::min(n, r + L + 1) * w;
      const float* p0 = P + std::max(0, r - L) * w;
      const float* d = dc + r * n;
      float rc = 0.0f;
      auto edge = [&](int c) {
        const int c0 = std::max(0, c - L), c1 = std::min(n, c + L + 1);
        rc += d[c] * (p1[c1] - p0[c1] - p1[c0] + p0[c0]);
      };
      const int lo = std::min(L, n), hi = std::max(lo, n - L - 1);
      for (int c = 0; c < lo; ++c) edge(c);
      // Interior columns: no clamping, so the loop vectorises.
      float inner = 0.0f;
#pragma omp simd reduction(+ : inner)
      for (int c = lo; c < hi; ++c) inner += d[c] * (p1[c + L + 1] - p0[c + L + 1] - p1[c - L] + p0[c - L]);
      rc += inner;
      for (int c = hi; c < n; ++c) edge(c);
      cov += rc;
    }
    return static_cast<float>(std::sqrt(cov > 0.0 ? cov : double(self)));
  };
  // Parabolic keeps its own propagation; the Gaussian fits (3-point or the
  // 2-D one, whose axes agree with it near a round peak) the Gaussian one.
  const SubPixel kind = pk.kind == SubPixel::Parabolic ? SubPixel::Parabolic : SubPixel::Gauss3;
  Uncertainty u;
  u.u = std::abs(fit_sensitivity(pk.cxm, pk.c0, pk.cxp, sigma_along(1, 0) * pk.gain, kind));
  u.v = std::abs(fit_sensitivity(pk.cym, pk.c0, pk.cyp, sigma_along(0, 1) * pk.gain, kind));
  return u;
}

}  // namespace shearlab::piv::detail
