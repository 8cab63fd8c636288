#include "warp.hpp"

#include <omp.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "shearlab/piv/piv.hpp"

namespace shearlab::piv::detail {

namespace {

inline int nthreads(int t) { return t > 0 ? t : omp_get_max_threads(); }

// B-spline prefilter (Unser, Aldroubi & Eden 1993; Thevenaz, Blu & Unser,
// "Interpolation revisited", IEEE TMI 19:739, 2000): turns samples into
// coefficients c so that sum_k c_k beta(x - k) passes through the samples,
// with mirror-symmetric boundaries. Causal + anti-causal recursion per pole.
void prefilter_line(double* c, int n, const double* poles, int npoles) {
  if (n < 2) return;
  double lambda = 1.0;
  for (int k = 0; k < npoles; ++k) lambda *= (1.0 - poles[k]) * (1.0 - 1.0 / poles[k]);
  for (int i = 0; i < n; ++i) c[i] *= lambda;
  for (int k = 0; k < npoles; ++k) {
    const double z = poles[k];
    // Initial causal coefficient: truncated geometric sum (tolerance 1e-9).
    int horizon = static_cast<int>(std::ceil(std::log(1e-9) / std::log(std::abs(z))));
    double sum = c[0];
    if (horizon < n) {
      double zn = z;
      for (int i = 1; i < horizon; ++i) {
        sum += zn * c[i];
        zn *= z;
      }
    } else {
      double zn = z, iz = 1.0 / z, z2n = std::pow(z, n - 1);
      sum = c[0] + z2n * c[n - 1];
      z2n *= z2n * iz;
      for (int i = 1; i <= n - 2; ++i) {
        sum += (zn + z2n) * c[i];
        zn *= z;
        z2n *= iz;
      }
      sum /= (1.0 - zn * zn);
    }
    c[0] = sum;
    for (int i = 1; i < n; ++i) c[i] += z * c[i - 1];
    c[n - 1] = (z / (z * z - 1.0)) * (z * c[n - 2] + c[n - 1]);
    for (int i = n - 2; i >= 0; --i) c[i] = z * (c[i + 1] - c[i]);
  }
}

// The recursion of prefilter_line in float on nb lines at once: element
// (i, j) of line j is base[i * stride + j], so the inner loops run over
// contiguous lanes and vectorise. Needs n longer than every pole's horizon.
void prefilter_lanes(float* base, std::size_t stride, int n, int nb, const double* poles, int npoles) {
  auto line = [&](int i) { return base + static_cast<std::size_t>(i) * stride; };
  double lambda = 1.0;
  for (int k = 0; k < npoles; ++k) lambda *= (1.0 - poles[k]) * (1.0 - 1.0 / poles[k]);
  const float lam = static_cast<float>(lambda);
  for (int i = 0; i < n; ++i) {
    float* p = line(i);
    for (int j = 0; j < nb; ++j) p[j] *= lam;
  }
  constexpr int kMaxLanes = 64;
  float c0[kMaxLanes];
  for (int k = 0; k < npoles; ++k) {
    const float z = static_cast<float>(poles[k]);
    const int horizon = static_cast<int>(std::ceil(std::log(1e-9) / std::log(std::abs(poles[k]))));
    for (int j = 0; j < nb; ++j) c0[j] = line(0)[j];
    float zn = z;
    for (int i = 1; i < horizon; ++i, zn *= z) {
      const float* p = line(i);
      for (int j = 0; j < nb; ++j) c0[j] += zn * p[j];
    }
    for (int j = 0; j < nb; ++j) line(0)[j] = c0[j];
    for (int i = 1; i < n; ++i) {
      float* p = line(i);
      const float* q = line(i - 1);
      for (int j = 0; j < nb; ++j) p[j] += z * q[j];
    }
    const float f = z / (z * z - 1.0f);
    {
      float* p = line(n - 1);
      const float* q = line(n - 2);
      for (int j = 0; j < nb; ++j) p[j] = f * (z * q[j] + p[j]);
    }
    for (int i = n - 2; i >= 0; --i) {
      float* p = line(i);
      const float* q = line(i + 1);
      for (int j = 0; j < nb; ++j) p[j] = z * (q[j] - p[j]);
    }
  }
}

bool shorter_than_horizon(int n, const double* poles, int npoles) {
  for (int k = 0; k < npoles; ++k)
    if (static_cast<int>(std::ceil(std::log(1e-9) / std::log(std::abs(poles[k])))) >= n) return true;
  return n < 2;
}

void prefilter(core::ImageF& img, const double* poles, int npoles, int threads) {
  const int w = img.width, h = img.height;
  float* data = img.data.data();
  const bool short_rows = shorter_than_horizon(w, poles, npoles),
             short_cols = shorter_than_horizon(h, poles, npoles);
#pragma omp parallel num_threads(nthreads(threads))
  {
    std::vector<double> line(std::max(w, h));
    // Horizontal pass on 8 rows at a time, interleaved into a buffer so the
    // recursion runs over 8 contiguous lanes (one row at a time it is a
    // serial chain of dependent multiply-adds).
    constexpr int kRows = 8;
    std::vector<float> lanes(static_cast<std::size_t>(w) * kRows);
    const int nrb = (h + kRows - 1) / kRows;
#pragma omp for schedule(static)
    for (int rb = 0; rb < nrb; ++rb) {
      const int r0 = rb * kRows, nb = std::min(kRows, h - r0);
      if (short_rows) {
        for (int r = r0; r < r0 + nb; ++r) {
          float* row = data + static_cast<std::size_t>(r) * w;
          for (int c = 0; c < w; ++c) line[c] = row[c];
          prefilter_line(line.data(), w, poles, npoles);
          for (int c = 0; c < w; ++c) row[c] = static_cast<float>(line[c]);
        }
        continue;
      }
      for (int k = 0; k < nb; ++k) {
        const float* row = data + static_cast<std::size_t>(r0 + k) * w;
        for (int c = 0; c < w; ++c) lanes[static_cast<std::size_t>(c) * kRows + k] = row[c];
      }
      prefilter_lanes(lanes.data(), kRows, w, nb, poles, npoles);
      for (int k = 0; k < nb; ++k) {
        float* row = data + static_cast<std::size_t>(r0 + k) * w;
        for (int c = 0; c < w; ++c) row[c] = lanes[static_cast<std::size_t>(c) * kRows + k];
      }
    }
    // Vertical pass on blocks of whole row segments, so the recursion runs
    // along contiguous memory (a column at a time would miss the cache).
    constexpr int kBlock = 64;
    const int nblocks = (w + kBlock - 1) / kBlock;
#pragma omp for schedule(static)
    for (int bk = 0; bk < nblocks; ++bk) {
      const int j0 = bk * kBlock, j1 = std::min(w, j0 + kBlock);
      if (short_cols) {
        for (int j = j0; j < j1; ++j) {
          for (int r = 0; r < h; ++r) line[r] = data[static_cast<std::size_t>(r) * w + j];
          prefilter_line(line.data(), h, poles, npoles);
          for (int r = 0; r < h; ++r) data[static_cast<std::size_t>(r) * w + j] = static_cast<float>(line[r]);
        }
        continue;
      }
      prefilter_lanes(data + j0, static_cast<std::size_t>(w), h, j1 - j0, poles, npoles);
    }
  }
}

inline int mirror(int i, int n) {
  if (n == 1) return 0;
  const int period = 2 * n - 2;
  i = i % period;
  if (i < 0) i += period;
  return i < n ? i : period - i;
}

// Kernel weights for fraction t in [0, 1); taps start at floor(x) - (K/2 - 1).
// Templates over the value type, so the same expressions run on one float
// or on a vector of lanes (GCC/Clang vector extensions, any architecture).
struct Linear {
  static constexpr int K = 2;
  template <class T>
  static inline void weights(const T& t, T* w) {
    w[0] = 1.0f - t;
    w[1] = t;
  }
};
struct Keys {  // Keys (1981) cubic convolution, a = -0.5
  static constexpr int K = 4;
  template <class T>
  static inline void weights(const T& t, T* w) {
    const T t2 = t * t, t3 = t2 * t;
    w[0] = -0.5f * t3 + t2 - 0.5f * t;
    w[1] = 1.5f * t3 - 2.5f * t2 + 1.0f;
    w[2] = -1.5f * t3 + 2.0f * t2 + 0.5f * t;
    w[3] = 0.5f * t3 - 0.5f * t2;
  }
};
struct Cubic {  // cubic B-spline (Thevenaz et al. 2000)
  static constexpr int K = 4;
  template <class T>
  static inline void weights(const T& t, T* w) {
    w[3] = (1.0f / 6.0f) * t * t * t;
    w[0] = (1.0f / 6.0f) + 0.5f * t * (t - 1.0f) - w[3];
    w[2] = t + w[0] - 2.0f * w[3];
    w[1] = 1.0f - w[0] - w[2] - w[3];
  }
};
struct Quintic {  // quintic B-spline (Thevenaz et al. 2000)
  static constexpr int K = 6;
  template <class T>
  static inline void weights(const T& t_in, T* x) {
    T w = t_in;
    T w2 = w * w;
    x[5] = (1.0f / 120.0f) * w * w2 * w2;
    w2 -= w;
    const T w4 = w2 * w2;
    w -= 0.5f;
    const T t = w2 * (w2 - 3.0f);
    x[0] = (1.0f / 24.0f) * (1.0f / 5.0f + w2 + w4) - x[5];
    T t0 = (1.0f / 24.0f) * (w2 * (w2 - 5.0f) + 46.0f / 5.0f);
    T t1 = (-1.0f / 12.0f) * w * (t + 4.0f);
    x[2] = t0 + t1;
    x[3] = t0 - t1;
    t0 = (1.0f / 16.0f) * (9.0f / 5.0f - t);
    t1 = (1.0f / 24.0f) * w * (w4 - w2 - 5.0f);
    x[1] = t0 + t1;
    x[4] = t0 - t1;
  }
};

// A shift d as whole pixels i and a fraction t in [0, 1). Within 1e-6 px
// of a whole pixel it is that pixel: the kernel weights at t and at 1 - t
// are not mirror images in float, so the FFT's round-off on a pair without
// motion (a predictor of 1e-7 px) became a bias of 1e-6 px; and a tiny
// negative d has d - floor(d) == 1.0f.
inline void split_shift(float d, int& i, float& t) {
  const float f = std::floor(d), r = d - f;
  const bool up = r > 1.0f - 1e-6f;
  i = static_cast<int>(f) + up;
  t = (r < 1e-6f || up) ? 0.0f : r;
}

// Float and int vectors of L lanes (GCC/Clang vector extensions).
template <int L>
struct Lanes;
template <>
struct Lanes<4> {
  typedef float F __attribute__((vector_size(16)));
  typedef int I __attribute__((vector_size(16)));
};
template <>
struct Lanes<8> {
  typedef float F __attribute__((vector_size(32)));
  typedef int I __attribute__((vector_size(32)));
};
template <>
struct Lanes<16> {
  typedef float F __attribute__((vector_size(64)));
  typedef int I __attribute__((vector_size(64)));
};

// split_shift on every lane, without a branch or a libm call (the portable
// build has no vector floor): truncation, then one down for negative
// fractions. Same results as split_shift for |d| < 2^31.
template <class V, class VI>
inline void split_shift_lanes(const V& d, VI& i, V& t) {
  i = __builtin_convertvector(d, VI);  // towards zero
  V f = __builtin_convertvector(i, V);
  i += f > d;  // a comparison is -1 where true: one down where d < 0
  f = __builtin_convertvector(i, V);
  const V r = d - f;
  const VI up = r > 1.0f - 1e-6f;
  i -= up;
  t = ((r < 1e-6f) | up) ? V{} : r;
}

template <class Kernel>
inline float sample_scalar(const float* s, int w, int h, int c, float dx, int r, float dy) {
  constexpr int K = Kernel::K, off = K / 2 - 1;
  float wx[K], wy[K];
  int cols[K];
  // The pixel (c, r) and the shift (dx, dy) apart: c + dx in float would
  // round the fraction to the ulp of c (2.4e-4 px beyond 4096).
  int ix, iy;
  float tx, ty;
  split_shift(dx, ix, tx);
  split_shift(dy, iy, ty);
  ix += c - off;
  iy += r - off;
  Kernel::weights(tx, wx);
  Kernel::weights(ty, wy);
  float acc = 0.0f;
  if (ix >= 0 && iy >= 0 && ix + K <= w && iy + K <= h) {
    const float* p = s + static_cast<std::size_t>(iy) * w + ix;
    for (int i = 0; i < K; ++i, p += w) {
      float rs = 0.0f;
      for (int j = 0; j < K; ++j) rs += wx[j] * p[j];
      acc += wy[i] * rs;
    }
    return acc;
  }
  for (int j = 0; j < K; ++j) cols[j] = mirror(ix + j, w);
  for (int i = 0; i < K; ++i) {
    const float* p = s + static_cast<std::size_t>(mirror(iy + i, h)) * w;
    float rs = 0.0f;
    for (int j = 0; j < K; ++j) rs += wx[j] * p[cols[j]];
    acc += wy[i] * rs;
  }
  return acc;
}

// L neighbouring pixels of a smooth field usually share the tap row and
// have consecutive tap columns: then every tap is one unaligned L-float load
// and the L pixels are interpolated together. Returns false (nothing
// written) when they do not.
template <class Kernel, int L>
inline bool warp_lanes(const float* s, int w, int h, const float* du, const float* dv, float scale, float* o,
                       int c, int r) {
  using V = typename Lanes<L>::F;
  using VI = typename Lanes<L>::I;
  constexpr int K = Kernel::K, off = K / 2 - 1;
  V ddx, ddy;
  std::memcpy(&ddx, du + c, sizeof ddx);
  std::memcpy(&ddy, dv + c, sizeof ddy);
  VI ix, iy;
  V vx, vy;
  split_shift_lanes<V, VI>(scale * ddx, ix, vx);
  split_shift_lanes<V, VI>(scale * ddy, iy, vy);
  // Packed: every lane the same whole shift, so the taps are consecutive.
  bool packed = true;
  for (int k = 1; k < L; ++k) packed = packed && ix[k] == ix[0] && iy[k] == iy[0];
  const int col0 = c + ix[0] - off, row0 = r + iy[0] - off;
  packed = packed && col0 >= 0 && row0 >= 0 && col0 + (L - 1) + K <= w && row0 + K <= h;
  if (!packed) return false;
  V wx[K], wy[K], acc = {}, t;
  Kernel::weights(vx, wx);
  Kernel::weights(vy, wy);
  const float* p = s + static_cast<std::size_t>(row0) * w + col0;
  for (int i = 0; i < K; ++i, p += w) {
    std::memcpy(&t, p, sizeof t);
    V rs = wx[0] * t;
    for (int j = 1; j < K; ++j) {
      std::memcpy(&t, p + j, sizeof t);
      rs += wx[j] * t;
    }
    acc += wy[i] * rs;
  }
  std::memcpy(o + c, &acc, sizeof acc);
  return true;
}

// L pixels from column c on, on L lanes where they are packed, else on two
// halves (down to scalar). Every lane computes what the scalar path
// computes, in the same order (no fused multiply-add), so 4, 8 and 16 lanes
// give the same bits.
template <class Kernel, int L>
inline void warp_block(const float* s, int w, int h, const float* du, const float* dv, float scale, float* o,
                       int c, int r) {
  if (warp_lanes<Kernel, L>(s, w, h, du, dv, scale, o, c, r)) return;
  if constexpr (L > 4) {
    warp_block<Kernel, L / 2>(s, w, h, du, dv, scale, o, c, r);
    warp_block<Kernel, L / 2>(s, w, h, du, dv, scale, o, c + L / 2, r);
  } else {
    for (int k = c; k < c + L; ++k) o[k] = sample_scalar<Kernel>(s, w, h, k, scale * du[k], r, scale * dv[k]);
  }
}

template <class Kernel, int L>
inline void warp_row_impl(const core::ImageF& src, const float* du, const float* dv, float scale, float* o,
                          int r) {
  const int w = src.width, h = src.height;
  const float* s = src.data.data();
  int c = 0;
  for (; c + L <= w; c += L) warp_block<Kernel, L>(s, w, h, du, dv, scale, o, c, r);
  for (; c + 4 <= w; c += 4) warp_block<Kernel, 4>(s, w, h, du, dv, scale, o, c, r);
  for (; c < w; ++c) o[c] = sample_scalar<Kernel>(s, w, h, c, scale * du[c], r, scale * dv[c]);
}

#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
// The same row on 8 (AVX2) or 16 (AVX-512) lanes where the CPU has them; the
// portable build targets SSE2, 4 lanes. The warp is the largest single cost
// of an iteration.
template <class Kernel>
__attribute__((target("avx2"), flatten)) void warp_row_avx2(const core::ImageF& src, const float* du,
                                                            const float* dv, float scale, float* o, int r) {
  warp_row_impl<Kernel, 8>(src, du, dv, scale, o, r);
}
template <class Kernel>
__attribute__((target("avx512f"), flatten)) void warp_row_avx512(const core::ImageF& src, const float* du,
                                                                 const float* dv, float scale, float* o,
                                                                 int r) {
  warp_row_impl<Kernel, 16>(src, du, dv, scale, o, r);
}
int simd_level() {
  static const int level = __builtin_cpu_supports("avx512f") ? 2 : __builtin_cpu_supports("avx2") ? 1 : 0;
  return level;
}
template <class Kernel>
void warp_row_best(const core::ImageF& src, const float* du, const float* dv, float scale, float* o, int r) {
  switch (simd_level()) {
    case 2:
      warp_row_avx512<Kernel>(src, du, dv, scale, o, r);
      break;
    case 1:
      warp_row_avx2<Kernel>(src, du, dv, scale, o, r);
      break;
    default:
      warp_row_impl<Kernel, 4>(src, du, dv, scale, o, r);
  }
}
#else
template <class Kernel>
void warp_row_best(const core::ImageF& src, const float* du, const float* dv, float scale, float* o, int r) {
  warp_row_impl<Kernel, 4>(src, du, dv, scale, o, r);
}
#endif

}  // namespace

const core::ImageF& interpolation_rows(const core::ImageF& image, int row0, int row1, Interpolation kind,
                                       core::ImageF& buffer, int threads) {
  core::ImageF& c = buffer;
  c.width = image.width;
  c.height = row1 - row0;
  const std::size_t w = static_cast<std::size_t>(image.width);
  c.data.assign(image.data.begin() + row0 * w, image.data.begin() + row1 * w);
  if (kind == Interpolation::BSpline3) {
    const double poles[1] = {std::sqrt(3.0) - 2.0};
    prefilter(c, poles, 1, threads);
  } else if (kind == Interpolation::BSpline5) {
    const double poles[2] = {
        std::sqrt(135.0 / 2.0 - std::sqrt(17745.0 / 4.0)) + std::sqrt(105.0 / 4.0) - 13.0 / 2.0,
        std::sqrt(135.0 / 2.0 + std::sqrt(17745.0 / 4.0)) - std::sqrt(105.0 / 4.0) - 13.0 / 2.0};
    prefilter(c, poles, 2, threads);
  }
  return c;
}

const core::ImageF& interpolation_source(const core::ImageF& image, Interpolation kind, core::ImageF& buffer,
                                         int threads) {
  if (kind != Interpolation::BSpline3 && kind != Interpolation::BSpline5) return image;
  return interpolation_rows(image, 0, image.height, kind, buffer, threads);
}

void warp_row(const core::ImageF& source, const float* du, const float* dv, float scale, Interpolation kind,
              float* out, int row) {
  switch (kind) {
    case Interpolation::Bilinear:
      warp_row_best<Linear>(source, du, dv, scale, out, row);
      break;
    case Interpolation::Bicubic:
      warp_row_best<Keys>(source, du, dv, scale, out, row);
      break;
    case Interpolation::BSpline3:
      warp_row_best<Cubic>(source, du, dv, scale, out, row);
      break;
    case Interpolation::BSpline5:
      warp_row_best<Quintic>(source, du, dv, scale, out, row);
      break;
  }
}

void warp_rows(const core::ImageF& source, const float* du, const float* dv, float scale, Interpolation kind,
               core::ImageF& out, int row0, int row1, int threads) {
  const std::size_t w = static_cast<std::size_t>(source.width);
#pragma omp parallel for schedule(static) num_threads(nthreads(threads))
  for (int r = row0; r < row1; ++r)
    warp_row(source, du + r * w, dv + r * w, scale, kind, out.data.data() + r * w, r);
}

core::ImageF warp(const core::ImageF& image, const std::vector<float>& du, const std::vector<float>& dv,
                  float scale, Interpolation interpolation) {
  core::ImageF buffer;
  const core::ImageF& src = interpolation_source(image, interpolation, buffer, 0);
  core::ImageF out(image.width, image.height);
  warp_rows(src, du.data(), dv.data(), scale, interpolation, out, 0, image.height, 0);
  return out;
}

}  // namespace shearlab::piv::detail
