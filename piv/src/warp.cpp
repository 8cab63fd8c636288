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

void prefilter(core::ImageF& img, const double* poles, int npoles, int threads) {
  const int w = img.width, h = img.height;
  float* data = img.data.data();
#pragma omp parallel num_threads(nthreads(threads))
  {
    std::vector<double> line(std::max(w, h));
#pragma omp for schedule(static)
    for (int r = 0; r < h; ++r) {
      float* row = data + static_cast<std::size_t>(r) * w;
      for (int c = 0; c < w; ++c) line[c] = row[c];
      prefilter_line(line.data(), w, poles, npoles);
      for (int c = 0; c < w; ++c) row[c] = static_cast<float>(line[c]);
    }
    // Vertical pass on blocks of whole row segments, so the recursion runs
    // along contiguous memory (a column at a time would miss the cache).
    constexpr int kBlock = 64;
    const int nblocks = (w + kBlock - 1) / kBlock;
#pragma omp for schedule(static)
    for (int bk = 0; bk < nblocks; ++bk) {
      const int j0 = bk * kBlock, j1 = std::min(w, j0 + kBlock), nb = j1 - j0;
      auto row = [&](int r) { return data + static_cast<std::size_t>(r) * w + j0; };
      bool small = false;
      for (int k = 0; k < npoles; ++k)
        if (static_cast<int>(std::ceil(std::log(1e-9) / std::log(std::abs(poles[k])))) >= h) small = true;
      if (small || h < 2) {
        for (int j = j0; j < j1; ++j) {
          for (int r = 0; r < h; ++r) line[r] = data[static_cast<std::size_t>(r) * w + j];
          prefilter_line(line.data(), h, poles, npoles);
          for (int r = 0; r < h; ++r) data[static_cast<std::size_t>(r) * w + j] = static_cast<float>(line[r]);
        }
        continue;
      }
      double lambda = 1.0;
      for (int k = 0; k < npoles; ++k) lambda *= (1.0 - poles[k]) * (1.0 - 1.0 / poles[k]);
      const float lam = static_cast<float>(lambda);
      for (int r = 0; r < h; ++r) {
        float* p = row(r);
        for (int j = 0; j < nb; ++j) p[j] *= lam;
      }
      float c0[kBlock];
      for (int k = 0; k < npoles; ++k) {
        const float z = static_cast<float>(poles[k]);
        const int horizon = static_cast<int>(std::ceil(std::log(1e-9) / std::log(std::abs(poles[k]))));
        for (int j = 0; j < nb; ++j) c0[j] = row(0)[j];
        float zn = z;
        for (int r = 1; r < horizon; ++r, zn *= z) {
          const float* p = row(r);
          for (int j = 0; j < nb; ++j) c0[j] += zn * p[j];
        }
        for (int j = 0; j < nb; ++j) row(0)[j] = c0[j];
        for (int r = 1; r < h; ++r) {
          float* p = row(r);
          const float* q = row(r - 1);
          for (int j = 0; j < nb; ++j) p[j] += z * q[j];
        }
        const float f = z / (z * z - 1.0f);
        {
          float* p = row(h - 1);
          const float* q = row(h - 2);
          for (int j = 0; j < nb; ++j) p[j] = f * (z * q[j] + p[j]);
        }
        for (int r = h - 2; r >= 0; --r) {
          float* p = row(r);
          const float* q = row(r + 1);
          for (int j = 0; j < nb; ++j) p[j] = z * (q[j] - p[j]);
        }
      }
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
// or on a vector of 4 (GCC/Clang vector extensions, any architecture).
typedef float v4f __attribute__((vector_size(16)));

struct Linear {
  static constexpr int K = 2;
  template <class T>
  static inline void weights(T t, T* w) {
    w[0] = 1.0f - t;
    w[1] = t;
  }
};
struct Keys {  // Keys (1981) cubic convolution, a = -0.5
  static constexpr int K = 4;
  template <class T>
  static inline void weights(T t, T* w) {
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
  static inline void weights(T t, T* w) {
    w[3] = (1.0f / 6.0f) * t * t * t;
    w[0] = (1.0f / 6.0f) + 0.5f * t * (t - 1.0f) - w[3];
    w[2] = t + w[0] - 2.0f * w[3];
    w[1] = 1.0f - w[0] - w[2] - w[3];
  }
};
struct Quintic {  // quintic B-spline (Thevenaz et al. 2000)
  static constexpr int K = 6;
  template <class T>
  static inline void weights(T w, T* x) {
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

inline v4f loadu4(const float* p) {
  v4f r;
  std::memcpy(&r, p, sizeof r);
  return r;
}

template <class Kernel>
inline float sample_scalar(const float* s, int w, int h, float x, float y) {
  constexpr int K = Kernel::K, off = K / 2 - 1;
  float wx[K], wy[K];
  int cols[K];
  const float fx = std::floor(x), fy = std::floor(y);
  const int ix = static_cast<int>(fx) - off, iy = static_cast<int>(fy) - off;
  Kernel::weights(x - fx, wx);
  Kernel::weights(y - fy, wy);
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

template <class Kernel>
void warp_row_impl(const core::ImageF& src, const float* du, const float* dv, float scale, float* o, int r) {
  constexpr int K = Kernel::K, off = K / 2 - 1;
  const int w = src.width, h = src.height;
  const float* s = src.data.data();
  int c = 0;
  // Four neighbouring pixels of a smooth field usually share the tap row
  // and have consecutive tap columns: then every tap is one unaligned
  // 4-float load and the 4 pixels are interpolated together.
  for (; c + 4 <= w; c += 4) {
    float xs[4], ys[4], tx[4], ty[4];
    int ix[4], iy[4];
    for (int k = 0; k < 4; ++k) {
      xs[k] = (c + k) + scale * du[c + k];
      ys[k] = r + scale * dv[c + k];
      const float fx = std::floor(xs[k]), fy = std::floor(ys[k]);
      ix[k] = static_cast<int>(fx) - off;
      iy[k] = static_cast<int>(fy) - off;
      tx[k] = xs[k] - fx;
      ty[k] = ys[k] - fy;
    }
    const bool packed = ix[1] == ix[0] + 1 && ix[2] == ix[0] + 2 && ix[3] == ix[0] + 3 && iy[1] == iy[0] &&
                        iy[2] == iy[0] && iy[3] == iy[0] && ix[0] >= 0 && iy[0] >= 0 && ix[0] + 3 + K <= w &&
                        iy[0] + K <= h;
    if (!packed) {
      for (int k = 0; k < 4; ++k) o[c + k] = sample_scalar<Kernel>(s, w, h, xs[k], ys[k]);
      continue;
    }
    v4f wx[K], wy[K];
    Kernel::weights(loadu4(tx), wx);
    Kernel::weights(loadu4(ty), wy);
    const float* p = s + static_cast<std::size_t>(iy[0]) * w + ix[0];
    v4f acc = {0.0f, 0.0f, 0.0f, 0.0f};
    for (int i = 0; i < K; ++i, p += w) {
      v4f rs = wx[0] * loadu4(p);
      for (int j = 1; j < K; ++j) rs += wx[j] * loadu4(p + j);
      acc += wy[i] * rs;
    }
    std::memcpy(o + c, &acc, sizeof acc);
  }
  for (; c < w; ++c) o[c] = sample_scalar<Kernel>(s, w, h, c + scale * du[c], r + scale * dv[c]);
}

}  // namespace

const core::ImageF& interpolation_source(const core::ImageF& image, Interpolation kind, core::ImageF& buffer,
                                         int threads) {
  if (kind == Interpolation::BSpline3) {
    core::ImageF& c = buffer;
    c.width = image.width;
    c.height = image.height;
    c.data.assign(image.data.begin(), image.data.end());
    const double poles[1] = {std::sqrt(3.0) - 2.0};
    prefilter(c, poles, 1, threads);
    return c;
  }
  if (kind == Interpolation::BSpline5) {
    core::ImageF& c = buffer;
    c.width = image.width;
    c.height = image.height;
    c.data.assign(image.data.begin(), image.data.end());
    const double poles[2] = {
        std::sqrt(135.0 / 2.0 - std::sqrt(17745.0 / 4.0)) + std::sqrt(105.0 / 4.0) - 13.0 / 2.0,
        std::sqrt(135.0 / 2.0 + std::sqrt(17745.0 / 4.0)) - std::sqrt(105.0 / 4.0) - 13.0 / 2.0};
    prefilter(c, poles, 2, threads);
    return c;
  }
  return image;
}

void warp_row(const core::ImageF& source, const float* du, const float* dv, float scale, Interpolation kind,
              float* out, int row) {
  switch (kind) {
    case Interpolation::Bilinear:
      warp_row_impl<Linear>(source, du, dv, scale, out, row);
      break;
    case Interpolation::Bicubic:
      warp_row_impl<Keys>(source, du, dv, scale, out, row);
      break;
    case Interpolation::BSpline3:
      warp_row_impl<Cubic>(source, du, dv, scale, out, row);
      break;
    case Interpolation::BSpline5:
      warp_row_impl<Quintic>(source, du, dv, scale, out, row);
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
