// The multi-pass window-deformation PIV engine (see piv.hpp for the method).
#include <omp.h>

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include "correlate.hpp"
#include "shearlab/core/error.hpp"
#include "shearlab/piv/piv.hpp"
#include "warp.hpp"

namespace shearlab::piv {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
/// tile_rows_px = 0: images up to this many pixels are deformed whole, larger
/// ones in strips of about kStripPx pixels (PivOptions::tile_rows_px).
constexpr std::size_t kWholeImageMaxPx = 16'000'000;
constexpr double kStripPx = 4.0e6;

enum Status : std::uint8_t { kValid = 0, kRejected = 1, kNoPeak = 2, kMasked = 3 };

/// A field on one pass grid; u, v NaN where nothing is known.
struct GridField {
  Grid grid;
  std::vector<double> u, v;
  std::vector<std::uint8_t> status;
  std::vector<float> peak_ratio, correlation;
  std::vector<std::uint8_t> replaced;
  std::vector<detail::Peak> peaks;  ///< kept only when the uncertainty is wanted
  std::vector<float> unc_u, unc_v;  ///< standard uncertainty (px), NaN where none
};

/// Bilinear interpolation of a completely filled grid field, extrapolated
/// linearly for up to one grid step beyond the outer nodes (the outer
/// windows reach (ws - 1) / 2 beyond them; a constant there would deform
/// the border windows of a gradient wrongly), constant further out.
struct Interpolator {
  const Grid* g;
  const std::vector<double>*u, *v;
  inline void index(double pos, double first, int n, int& i0, double& t) const {
    const double f = (pos - first) / g->step;
    if (n == 1) {
      i0 = 0;
      t = 0.0;
      return;
    }
    if (f <= 0.0) {
      i0 = 0;
      t = std::max(f, -1.0);
      return;
    }
    if (f >= n - 1) {
      i0 = n - 2;
      t = std::min(f - (n - 2), 2.0);
      return;
    }
    i0 = static_cast<int>(f);
    t = f - i0;
  }
  void at(double x, double y, double& ou, double& ov) const {
    int j0, i0;
    double tx, ty;
    index(x, g->cx(0), g->nx, j0, tx);
    index(y, g->cy(0), g->ny, i0, ty);
    const int j1 = std::min(j0 + 1, g->nx - 1), i1 = std::min(i0 + 1, g->ny - 1);
    const std::size_t a = std::size_t(i0) * g->nx + j0, b = std::size_t(i0) * g->nx + j1,
                      c = std::size_t(i1) * g->nx + j0, d = std::size_t(i1) * g->nx + j1;
    ou = (1 - ty) * ((1 - tx) * (*u)[a] + tx * (*u)[b]) + ty * ((1 - tx) * (*u)[c] + tx * (*u)[d]);
    ov = (1 - ty) * ((1 - tx) * (*v)[a] + tx * (*v)[b]) + ty * ((1 - tx) * (*v)[c] + tx * (*v)[d]);
  }
};

/// Median of n <= 8 values (p is scratch). A sorting network over the
/// values padded with +inf: min/max without a branch, where an insertion
/// sort mispredicted on every other compare (the median test calls this
/// four times per node and pass). Same sorted values, so the same median.
double median_of(double* p, int n) {
  double s[8];
  for (int k = 0; k < 8; ++k) s[k] = k < n ? p[k] : std::numeric_limits<double>::infinity();
  auto cx = [&s](int a, int b) {
    const double lo = std::min(s[a], s[b]), hi = std::max(s[a], s[b]);
    s[a] = lo;
    s[b] = hi;
  };
  // The 19-comparator network for 8 inputs (Knuth, TAOCP 3, 5.3.4).
  cx(0, 2), cx(1, 3), cx(4, 6), cx(5, 7);
  cx(0, 4), cx(1, 5), cx(2, 6), cx(3, 7);
  cx(0, 1), cx(2, 3), cx(4, 5), cx(6, 7);
  cx(2, 4), cx(3, 5);
  cx(1, 4), cx(3, 6);
  cx(1, 2), cx(3, 4), cx(5, 6);
  return n % 2 ? s[n / 2] : 0.5 * (s[n / 2 - 1] + s[n / 2]);
}

/// Normalised median test (Westerweel & Scarano 2005, eq. 2), per component,
/// 3x3 neighbourhood without the centre, valid neighbours only.
/// Only nodes with `retest[k]` set are tested (null: all).
int median_test(GridField& f, double eps, double threshold, int threads,
                const std::vector<std::uint8_t>* retest, std::vector<std::uint8_t>* rejected_out) {
  const int nx = f.grid.nx, ny = f.grid.ny;
  std::vector<std::uint8_t> reject(f.u.size(), 0);
#pragma omp parallel for schedule(static) num_threads(threads)
  for (int i = 0; i < ny; ++i) {
    double nu[8], nv[8], ru[8], rv[8];
    for (int j = 0; j < nx; ++j) {
      const std::size_t k = std::size_t(i) * nx + j;
      if (f.status[k] != kValid || (retest && !(*retest)[k])) continue;
      int n = 0;
      auto ok = [&](int a, int b) {
        return a >= 0 && b >= 0 && a < ny && b < nx && f.status[std::size_t(a) * nx + b] == kValid;
      };
      for (int di = -1; di <= 1; ++di)
        for (int dj = -1; dj <= 1; ++dj) {
          if (!di && !dj) continue;
          const int ii = i + di, jj = j + dj;
          if (ii < 0 || jj < 0 || ii >= ny || jj >= nx) {
            // Beyond the grid edge a one-sided neighbourhood would put the
            // median off in any gradient (a whole border row of a linear
            // shear fails the test). Stand-in: the linear extrapolation
            // 2 u(a) - u(b) from the two nodes inward of it, never through
            // the tested node itself.
            const int ia = std::clamp(ii, 0, ny - 1), ja = std::clamp(jj, 0, nx - 1);
            const int ib = 2 * ia - ii, jb = 2 * ja - jj;
            if ((ia == i && ja == j) || (ib == i && jb == j) || !ok(ia, ja) || !ok(ib, jb)) continue;
            const std::size_t qa = std::size_t(ia) * nx + ja, qb = std::size_t(ib) * nx + jb;
            nu[n] = 2.0 * f.u[qa] - f.u[qb];
            nv[n] = 2.0 * f.v[qa] - f.v[qb];
            ++n;
            continue;
          }
          if (!ok(ii, jj)) continue;
          const std::size_t q = std::size_t(ii) * nx + jj;
          nu[n] = f.u[q];
          nv[n] = f.v[q];
          ++n;
        }
      if (n < 3) continue;
      for (int c = 0; c < n; ++c) {
        ru[c] = nu[c];
        rv[c] = nv[c];
      }
      const double mu = median_of(ru, n), mv = median_of(rv, n);
      for (int c = 0; c < n; ++c) {
        ru[c] = std::abs(nu[c] - mu);
        rv[c] = std::abs(nv[c] - mv);
      }
      const double rmu = median_of(ru, n), rmv = median_of(rv, n);
      if (std::abs(f.u[k] - mu) / (rmu + eps) > threshold || std::abs(f.v[k] - mv) / (rmv + eps) > threshold)
        reject[k] = 1;
    }
  }
  int count = 0;
  for (std::size_t k = 0; k < reject.size(); ++k)
    if (reject[k]) {
      f.status[k] = kRejected;
      ++count;
    }
  if (rejected_out) rejected_out->swap(reject);
  return count;
}

/// Fills NaN nodes whose `fillable` flag is set from their filled 8
/// neighbours, sweep after sweep (Jacobi) until nothing changes. Returns the
/// number filled. median=true: component-wise median, else mean.
int fill_holes(const Grid& g, std::vector<double>& u, std::vector<double>& v,
               const std::vector<std::uint8_t>& fillable, bool median) {
  const int nx = g.nx, ny = g.ny;
  int filled = 0;
  std::vector<std::size_t> todo;
  for (std::size_t k = 0; k < u.size(); ++k)
    if (fillable[k] && std::isnan(u[k])) todo.push_back(k);
  std::vector<double> nu_new(todo.size()), nv_new(todo.size());
  while (!todo.empty()) {
    std::vector<std::uint8_t> got(todo.size(), 0);
    for (std::size_t t = 0; t < todo.size(); ++t) {
      const int i = static_cast<int>(todo[t] / nx), j = static_cast<int>(todo[t] % nx);
      double bu[8], bv[8];
      int n = 0;
      for (int di = -1; di <= 1; ++di)
        for (int dj = -1; dj <= 1; ++dj) {
          const int ii = i + di, jj = j + dj;
          if ((!di && !dj) || ii < 0 || jj < 0 || ii >= ny || jj >= nx) continue;
          const std::size_t q = std::size_t(ii) * nx + jj;
          if (std::isnan(u[q])) continue;
          bu[n] = u[q];
          bv[n] = v[q];
          ++n;
        }
      if (!n) continue;
      got[t] = 1;
      if (median) {
        nu_new[t] = median_of(bu, n);
        nv_new[t] = median_of(bv, n);
      } else {
        double su = 0, sv = 0;
        for (int c = 0; c < n; ++c) {
          su += bu[c];
          sv += bv[c];
        }
        nu_new[t] = su / n;
        nv_new[t] = sv / n;
      }
    }
    std::vector<std::size_t> rest;
    std::vector<double> ru, rv;
    bool progress = false;
    for (std::size_t t = 0; t < todo.size(); ++t) {
      if (got[t]) {
        u[todo[t]] = nu_new[t];
        v[todo[t]] = nv_new[t];
        ++filled;
        progress = true;
      } else {
        rest.push_back(todo[t]);
      }
    }
    if (!progress) break;
    todo.swap(rest);
  }
  return filled;
}

/// Laplace relaxation of the nodes flagged in `hole` (their values are the
/// initial guess): each becomes the mean of its non-NaN 4-neighbours.
void relax_holes(const Grid& g, std::vector<double>& u, std::vector<double>& v,
                 const std::vector<std::uint8_t>& hole, int iterations) {
  const int nx = g.nx, ny = g.ny;
  for (int it = 0; it < iterations; ++it) {
    double change = 0.0;
    for (int i = 0; i < ny; ++i)
      for (int j = 0; j < nx; ++j) {
        const std::size_t k = std::size_t(i) * nx + j;
        if (!hole[k] || std::isnan(u[k])) continue;
        double su = 0, sv = 0;
        int n = 0;
        const int di[4] = {-1, 1, 0, 0}, dj[4] = {0, 0, -1, 1};
        for (int c = 0; c < 4; ++c) {
          const int ii = i + di[c], jj = j + dj[c];
          if (ii < 0 || jj < 0 || ii >= ny || jj >= nx) continue;
          const std::size_t q = std::size_t(ii) * nx + jj;
          if (std::isnan(u[q])) continue;
          su += u[q];
          sv += v[q];
          ++n;
        }
        if (!n) continue;
        change = std::max(change, std::abs(su / n - u[k]) + std::abs(sv / n - v[k]));
        u[k] = su / n;  // Gauss-Seidel: converges twice as fast as Jacobi
        v[k] = sv / n;
      }
    if (change < 1e-4) break;
  }
}

/// Gaussian smoothing (sigma in grid spacings) as normalised convolution
/// over the non-NaN nodes; NaN nodes stay NaN.
void smooth(const Grid& g, std::vector<double>& u, std::vector<double>& v, double sigma, int threads) {
  const int nx = g.nx, ny = g.ny, r = std::max(1, static_cast<int>(std::ceil(2.5 * sigma)));
  std::vector<double> w(2 * r + 1);
  for (int k = -r; k <= r; ++k) w[k + r] = std::exp(-0.5 * k * k / (sigma * sigma));
  std::vector<double> ou(u.size(), kNaN), ov(v.size(), kNaN);
  // A field without holes (every predictor) is smoothed separably: with
  // nothing skipped the 2D weights and their sum factor into rows times
  // columns, 2(2r+1) taps per node instead of (2r+1)^2.
  bool holes = false;
  for (std::size_t k = 0; k < u.size() && !holes; ++k) holes = std::isnan(u[k]) || std::isnan(v[k]);
  if (!holes) {
    // One 1D pass of the weights along x (along_x) or y, from (iu, iv) into
    // (outu, outv), renormalised where the grid edge cuts the kernel.
    auto pass = [&](const std::vector<double>& iu, const std::vector<double>& iv, std::vector<double>& outu,
                    std::vector<double>& outv, bool along_x) {
      const int len = along_x ? nx : ny;
      const std::size_t stride = along_x ? 1 : std::size_t(nx);
#pragma omp for schedule(static)
      for (int i = 0; i < ny; ++i)
        for (int j = 0; j < nx; ++j) {
          const int at = along_x ? j : i;
          const std::size_t k = std::size_t(i) * nx + j, first = k - std::size_t(at) * stride;
          double su = 0, sv = 0, sw = 0;
          for (int q = std::max(0, at - r); q <= std::min(len - 1, at + r); ++q) {
            const double ww = w[q - at + r];
            su += ww * iu[first + std::size_t(q) * stride];
            sv += ww * iv[first + std::size_t(q) * stride];
            sw += ww;
          }
          outu[k] = su / sw;
          outv[k] = sv / sw;
        }
    };
    std::vector<double> tu(u.size()), tv(v.size());
#pragma omp parallel num_threads(threads)
    {
      pass(u, v, tu, tv, true);
      pass(tu, tv, ou, ov, false);
    }
    u.swap(ou);
    v.swap(ov);
    return;
  }
#pragma omp parallel for schedule(static) num_threads(threads)
  for (int i = 0; i < ny; ++i)
    for (int j = 0; j < nx; ++j) {
      const std::size_t k = std::size_t(i) * nx + j;
      if (std::isnan(u[k])) continue;
      double su = 0, sv = 0, sw = 0;
      for (int di = -r; di <= r; ++di) {
        const int ii = i + di;
        if (ii < 0 || ii >= ny) continue;
        for (int dj = -r; dj <= r; ++dj) {
          const int jj = j + dj;
          if (jj < 0 || jj >= nx) continue;
          const std::size_t q = std::size_t(ii) * nx + jj;
          if (std::isnan(u[q])) continue;
          const double ww = w[di + r] * w[dj + r];
          su += ww * u[q];
          sv += ww * v[q];
          sw += ww;
        }
      }
      ou[k] = su / sw;
      ov[k] = sv / sw;
    }
  u.swap(ou);
  v.swap(ov);
}

/// Least-squares plane a + b j + c i of a field on a grid (NaN skipped).
struct Plane {
  double a = 0, b = 0, c = 0;
  double at(int i, int j) const { return a + b * j + c * i; }
};
Plane fit_plane(const Grid& g, const std::vector<double>& f) {
  Eigen::Matrix3d m = Eigen::Matrix3d::Zero();  // normal equations
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
  for (int i = 0; i < g.ny; ++i)
    for (int j = 0; j < g.nx; ++j) {
      const double val = f[std::size_t(i) * g.nx + j];
      if (std::isnan(val)) continue;
      const Eigen::Vector3d basis(1.0, j, i);
      m += basis * basis.transpose();
      rhs += basis * val;
    }
  if (m.determinant() == 0) return {};  // fewer than 3 nodes, or all on a line
  const Eigen::Vector3d c = m.ldlt().solve(rhs);
  return {c[0], c[1], c[2]};
}

/// True when a field is a plane plus noise that is uncorrelated from node to
/// node, judged on the nodes `sub` apart (windows that do not overlap, where
/// the measurement noise is nearly white): the lag-1 autocorrelation of its
/// deviation from the least-squares plane (u and v pooled) is below 0.25.
/// Measured 0.01-0.08 for uniform shifts, noisy shifts and a linear shear;
/// 0.54-0.92 for a tanh band, DIC Sample 14's sine waves and a real wake.
bool plane_plus_noise(const Grid& g, const std::vector<double>& u, const std::vector<double>& v, int sub) {
  Grid sg = g;
  sg.nx = (g.nx + sub - 1) / sub;
  sg.ny = (g.ny + sub - 1) / sub;
  if (sg.nx < 4 || sg.ny < 4) return false;
  double num = 0, den = 0;
  for (const auto* f : {&u, &v}) {
    std::vector<double> s(sg.size());
    for (int i = 0; i < sg.ny; ++i)
      for (int j = 0; j < sg.nx; ++j)
        s[std::size_t(i) * sg.nx + j] = (*f)[std::size_t(i * sub) * g.nx + j * sub];
    const Plane pl = fit_plane(sg, s);
    for (int i = 0; i < sg.ny; ++i)
      for (int j = 0; j < sg.nx; ++j) s[std::size_t(i) * sg.nx + j] -= pl.at(i, j);
    for (int i = 0; i < sg.ny; ++i)
      for (int j = 0; j < sg.nx; ++j) {
        const double r0 = s[std::size_t(i) * sg.nx + j];
        if (std::isnan(r0)) continue;
        den += r0 * r0;
        if (j + 1 < sg.nx && !std::isnan(s[std::size_t(i) * sg.nx + j + 1]))
          num += 0.5 * r0 * s[std::size_t(i) * sg.nx + j + 1];
        if (i + 1 < sg.ny && !std::isnan(s[std::size_t(i + 1) * sg.nx + j]))
          num += 0.5 * r0 * s[std::size_t(i + 1) * sg.nx + j];
      }
  }
  return den > 0 && num / den < 0.25;
}

/// Smooths the deviation of a field from its least-squares plane, so the
/// plane (a uniform shift, a linear shear) passes unchanged, borders too.
void smooth_about_plane(const Grid& g, std::vector<double>& u, std::vector<double>& v, double sigma,
                        int threads) {
  const Plane pu = fit_plane(g, u), pv = fit_plane(g, v);
  for (int i = 0; i < g.ny; ++i)
    for (int j = 0; j < g.nx; ++j) {
      u[std::size_t(i) * g.nx + j] -= pu.at(i, j);
      v[std::size_t(i) * g.nx + j] -= pv.at(i, j);
    }
  smooth(g, u, v, sigma, threads);
  for (int i = 0; i < g.ny; ++i)
    for (int j = 0; j < g.nx; ++j) {
      u[std::size_t(i) * g.nx + j] += pu.at(i, j);
      v[std::size_t(i) * g.nx + j] += pv.at(i, j);
    }
}

/// Copies the ws x ws window with top-left (c0, r0) from img into dst,
/// clamping reads to the image.
inline void copy_window(const core::ImageF& img, int c0, int r0, int ws, float* dst) {
  const int w = img.width, h = img.height;
  if (c0 >= 0 && r0 >= 0 && c0 + ws <= w && r0 + ws <= h) {
    for (int i = 0; i < ws; ++i) {
      const float* src = &img.data[std::size_t(r0 + i) * w + c0];
      std::copy(src, src + ws, dst + i * ws);
    }
    return;
  }
  for (int i = 0; i < ws; ++i) {
    const int r = std::clamp(r0 + i, 0, h - 1);
    for (int j = 0; j < ws; ++j)
      dst[i * ws + j] = img.data[std::size_t(r) * w + std::clamp(c0 + j, 0, w - 1)];
  }
}

/// Masked pixels of a window get the mean of its other pixels, so they add
/// nothing to the zero-mean correlation.
void neutralise_masked(const Mask& m, int c0, int r0, int ws, float* win) {
  double s = 0;
  int n = 0;
  for (int i = 0; i < ws; ++i)
    for (int j = 0; j < ws; ++j)
      if (!m.excluded[std::size_t(r0 + i) * m.width + c0 + j]) {
        s += win[i * ws + j];
        ++n;
      }
  const float mean = n ? static_cast<float>(s / n) : 0.0f;
  for (int i = 0; i < ws; ++i)
    for (int j = 0; j < ws; ++j)
      if (m.excluded[std::size_t(r0 + i) * m.width + c0 + j]) win[i * ws + j] = mean;
}

/// Integral image of the excluded pixels ((w+1) x (h+1)); empty if none.
std::vector<int> mask_integral(const Mask& m) {
  std::vector<int> integral;
  if (!m.any_excluded()) return integral;
  const int W = m.width + 1;
  integral.assign(std::size_t(W) * (m.height + 1), 0);
  for (int r = 0; r < m.height; ++r)
    for (int c = 0; c < m.width; ++c)
      integral[std::size_t(r + 1) * W + c + 1] =
          m.excluded[std::size_t(r) * m.width + c] + integral[std::size_t(r) * W + c + 1] +
          integral[std::size_t(r + 1) * W + c] - integral[std::size_t(r) * W + c];
  return integral;
}

/// Each node's mask state on grid g: 0 computed, 1 partly masked (computed),
/// 2 masked (its centre pixel, or more than max_fraction of its window).
/// computed: the nodes not masked.
std::vector<std::uint8_t> node_states(const Grid& g, const Mask& m, const std::vector<int>& integral,
                                      double max_fraction, int& computed) {
  std::vector<std::uint8_t> nm(g.size(), 0);
  computed = 0;
  const int W = m.width + 1;
  for (int i = 0; i < g.ny; ++i)
    for (int j = 0; j < g.nx; ++j) {
      std::uint8_t state = 0;
      if (!integral.empty()) {
        const int c0 = g.x0 + j * g.step, r0 = g.y0 + i * g.step, c1 = c0 + g.window, r1 = r0 + g.window;
        const int cnt = integral[std::size_t(r1) * W + c1] - integral[std::size_t(r0) * W + c1] -
                        integral[std::size_t(r1) * W + c0] + integral[std::size_t(r0) * W + c0];
        const double frac = double(cnt) / (double(g.window) * g.window);
        // Centre pixel: the one at or right/below of the geometric centre.
        const int rc = r0 + g.window / 2, cc = c0 + g.window / 2;
        const bool centre_masked = m.excluded[std::size_t(rc) * m.width + cc] != 0;
        if (centre_masked || frac > max_fraction)
          state = 2;
        else if (cnt > 0)
          state = 1;
      }
      nm[std::size_t(i) * g.nx + j] = state;
      if (state != 2) ++computed;
    }
  return nm;
}

}  // namespace

struct Analyzer::Impl {
  PivOptions opt;
  int width = 0, height = 0;
  Mask mask;
  std::vector<Grid> grids;  ///< one per pass (extra iterations repeat the last)
  /// Per pass: 0 computed, 1 partially masked (computed), 2 masked (not computed).
  std::vector<std::vector<std::uint8_t>> node_mask;
  /// auto_first_window: larger windows (2, 4, ... x the first, ascending)
  /// with their node masks, put in front when the probe asks for them.
  std::vector<Grid> large_grids;
  std::vector<std::vector<std::uint8_t>> large_node_mask;
  /// The probe's windows (top-left corners) and size; empty = no probe.
  std::vector<std::pair<int, int>> probe_at;
  int probe_window = 0;
  int threads = 1;

  /// The largest displacement (px) the probe finds, 0 if none; m: the mask.
  double probe(const core::ImageF& a, const core::ImageF& b, const Mask& m, int nt) const;

  PivResult run(const core::ImageF& a, const core::ImageF& b, bool parallel,
                const std::vector<std::uint8_t>* pair_excluded) const;
};

Analyzer::Analyzer(const PivOptions& options, int width, int height) : impl_(std::make_unique<Impl>()) {
  options.validate();
  auto& s = *impl_;
  s.opt = options;
  s.width = width;
  s.height = height;
  s.threads = options.threads > 0 ? options.threads : omp_get_max_threads();
  s.mask = build_mask(options.mask, width, height);
  const int roi_w = s.mask.roi_x1 - s.mask.roi_x0, roi_h = s.mask.roi_y1 - s.mask.roi_y0;
  const bool roi = !options.mask.roi_px.empty();
  for (std::size_t p = 0; p < options.windows_px.size(); ++p) {
    const int ws = options.windows_px[p];
    if (ws > roi_w || ws > roi_h) {
      std::ostringstream os;
      os << "window " << ws << " px is larger than the " << (roi ? "ROI" : "image") << " (" << roi_w << "x"
         << roi_h << " px): use smaller --windows";
      throw InputError(os.str());
    }
  }
  // Integral image of the mask: masked fraction of any window in O(1).
  const std::vector<int> integral = mask_integral(s.mask);
  auto masked_grid = [&](int window, int step, std::vector<std::uint8_t>& nm, int& computed) {
    Grid g = make_grid(window, step, s.mask);
    nm = node_states(g, s.mask, integral, options.mask.max_masked_fraction, computed);
    return g;
  };
  const std::size_t npass = options.windows_px.size();
  for (std::size_t p = 0; p < npass; ++p) {
    std::vector<std::uint8_t> nm;
    int computed = 0;
    Grid g = masked_grid(options.windows_px[p], options.step_px(p), nm, computed);
    if (computed == 0)
      throw InputError("the mask leaves no " + std::to_string(g.window) +
                       " px window to compute: it covers (nearly) the whole image or ROI; check "
                       "piv.mask (black = excluded in a mask image)");
    s.grids.push_back(g);
    s.node_mask.push_back(std::move(nm));
  }
  if (options.auto_first_window) {
    const int w0 = options.windows_px.front(), limit = std::min({roi_w, roi_h, 512});
    for (int w = 2 * w0; w <= limit; w *= 2) {
      std::vector<std::uint8_t> nm;
      int computed = 0;
      const int step = std::max(1, static_cast<int>(std::lround(w * (1.0 - options.overlap))));
      Grid g = masked_grid(w, step, nm, computed);
      if (computed == 0) break;
      s.large_grids.push_back(g);
      s.large_node_mask.push_back(std::move(nm));
    }
    // The probe: 3 x 3 windows of twice the first window, spread over the
    // ROI, whose centres are not masked. Circular correlation of 2 w0 px is
    // unambiguous up to w0 px: the displacements a first pass must hold.
    s.probe_window = std::min(2 * w0, limit);
    if (s.probe_window > w0) {
      const int P = s.probe_window;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
          const int c0 = s.mask.roi_x0 + (roi_w - P) * j / 2, r0 = s.mask.roi_y0 + (roi_h - P) * i / 2;
          const int rc = r0 + P / 2, cc = c0 + P / 2;
          if (s.mask.any_excluded() && s.mask.excluded[std::size_t(rc) * width + cc]) continue;
          s.probe_at.emplace_back(c0, r0);
        }
    }
  }
}

double Analyzer::Impl::probe(const core::ImageF& a, const core::ImageF& b, const Mask& m, int nt) const {
  const int P = probe_window;
  const int n = static_cast<int>(probe_at.size());
  std::vector<double> found(static_cast<std::size_t>(n), 0.0);
#pragma omp parallel num_threads(std::min(nt, std::max(1, n)))
  {
    detail::Correlator corr(P);
#pragma omp for schedule(dynamic, 1)
    for (int k = 0; k < n; ++k) {
      const auto [c0, r0] = probe_at[static_cast<std::size_t>(k)];
      copy_window(a, c0, r0, P, corr.a());
      copy_window(b, c0, r0, P, corr.b());
      if (m.any_excluded()) {
        const int rc = r0 + P / 2, cc = c0 + P / 2;
        if (m.excluded[std::size_t(rc) * m.width + cc]) continue;
        neutralise_masked(m, c0, r0, P, corr.a());
        neutralise_masked(m, c0, r0, P, corr.b());
      }
      const detail::Peak pk =
          corr.run(SubPixel::Gauss3, static_cast<float>(opt.validation.min_window_std), false);
      // Only a clear peak counts: a blank or noisy probe must not grow the
      // windows (each growth adds a pass).
      if (pk.ok && pk.peak_ratio >= 1.2f && pk.correlation >= 0.1f)
        found[static_cast<std::size_t>(k)] = std::hypot(pk.dx, pk.dy);
    }
  }
  return found.empty() ? 0.0 : *std::max_element(found.begin(), found.end());
}

Analyzer::~Analyzer() = default;
Analyzer::Analyzer(Analyzer&&) noexcept = default;
Analyzer& Analyzer::operator=(Analyzer&&) noexcept = default;

const Grid& Analyzer::output_grid() const { return impl_->grids.back(); }
const PivOptions& Analyzer::options() const { return impl_->opt; }
const Mask& Analyzer::mask() const { return impl_->mask; }

PivResult Analyzer::analyze(const core::ImageF& a, const core::ImageF& b, bool parallel,
                            const std::vector<std::uint8_t>* pair_excluded) const {
  const auto& s = *impl_;
  if (a.width != s.width || a.height != s.height || b.width != s.width || b.height != s.height) {
    std::ostringstream os;
    os << "image sizes differ: the analysis is set up for " << s.width << "x" << s.height << " but got "
       << a.width << "x" << a.height << " and " << b.width << "x" << b.height
       << ": all frames must have the same size";
    throw InputError(os.str());
  }
  if (pair_excluded && pair_excluded->size() != std::size_t(s.width) * s.height)
    throw InputError("the pair's mask has " + std::to_string(pair_excluded->size()) +
                     " pixels but the frames " + std::to_string(std::size_t(s.width) * s.height) +
                     ": make it the frames' size");
  return s.run(a, b, parallel, pair_excluded);
}

PivResult Analyzer::Impl::run(const core::ImageF& a_in, const core::ImageF& b_in, bool parallel,
                              const std::vector<std::uint8_t>* pair_excluded) const {
  using clock = std::chrono::steady_clock;
  const auto t_start = clock::now();
  const int nt = parallel ? threads : 1;
  const auto& vo = opt.validation;
  PivResult result;
  PivSummary& sum = result.summary;

  // Image-sized buffers live per calling thread and are reused from pair to
  // pair: fresh allocations cost more (page faults, zeroing) than the
  // correlations of a small image.
  struct Workspace {
    core::ImageF preA, preB, coefA, coefB, defA, defB;
  };
  thread_local Workspace wsp;
  const auto& po = opt.preprocess;
  const bool pre = po.clahe || po.highpass_sigma_px > 0.0 || po.intensity_cap_sigma > 0.0;
  if (pre) {
    wsp.preA = detail::preprocess(a_in, po);
    wsp.preB = detail::preprocess(b_in, po);
  }
  const core::ImageF& A = pre ? wsp.preA : a_in;
  const core::ImageF& B = pre ? wsp.preB : b_in;
  // The passes' grids: the configured ones, after as many larger windows
  // as the probe's largest displacement asks for (the one-quarter rule).
  std::vector<const Grid*> pass_grid;
  std::vector<const std::vector<std::uint8_t>*> pass_mask;
  // The automatic mask is this pair's: made from the images as read (before
  // any preprocessing, which would lift a void's noise into texture).
  // The frames' own masks join it the same way.
  const bool per_pair = opt.mask.auto_mask || pair_excluded != nullptr;
  Mask run_mask;
  if (per_pair) {
    run_mask = mask;
    if (pair_excluded) {
      if (run_mask.excluded.empty()) run_mask.excluded.assign(std::size_t(width) * height, 0);
      for (std::size_t k = 0; k < run_mask.excluded.size(); ++k)
        run_mask.excluded[k] = run_mask.excluded[k] || (*pair_excluded)[k];
    }
    if (opt.mask.auto_mask) sum.auto_masked_px = add_auto_mask(opt.mask, a_in, b_in, run_mask);
  }
  const Mask& mk = per_pair ? run_mask : mask;
  if (!probe_at.empty() && !large_grids.empty()) {
    sum.probe_displacement_px = probe(A, B, mk, nt);
    const double need = 4.0 * sum.probe_displacement_px;
    if (need > opt.windows_px.front()) {
      std::size_t k = 0;  // large grids to use: up to the first that holds it, or all
      while (k < large_grids.size() && large_grids[k].window < need) ++k;
      k = std::min(k + 1, large_grids.size());
      for (std::size_t q = k; q-- > 0;) {
        pass_grid.push_back(&large_grids[q]);
        pass_mask.push_back(&large_node_mask[q]);
      }
    }
  }
  for (std::size_t q = 0; q < grids.size(); ++q) {
    pass_grid.push_back(&grids[q]);
    pass_mask.push_back(&node_mask[q]);
  }
  std::vector<std::vector<std::uint8_t>> run_states;
  if (per_pair) {
    const std::vector<int> integral = mask_integral(run_mask);
    run_states.resize(pass_grid.size());
    for (std::size_t q = 0; q < pass_grid.size(); ++q) {
      int computed = 0;
      run_states[q] = node_states(*pass_grid[q], run_mask, integral, opt.mask.max_masked_fraction, computed);
      pass_mask[q] = &run_states[q];
    }
  }
  const std::size_t nbase = pass_grid.size();
  const std::size_t npass_max = nbase + static_cast<std::size_t>(opt.final_iterations);
  const bool deform = opt.deform && npass_max > 1;
  const core::ImageF* srcA = &A;
  const core::ImageF* srcB = &B;
  core::ImageF& defA = wsp.defA;
  core::ImageF& defB = wsp.defB;
  // Large images are deformed strip by strip (tile_rows_px): coefficients
  // and deformed copies of one band of node rows at a time.
  const int strip_rows = opt.tile_rows_px > 0 ? opt.tile_rows_px
                         : std::size_t(width) * height <= kWholeImageMaxPx
                             ? height
                             : std::max(64, int(kStripPx / width));
  const bool tiled = deform && strip_rows < height;
  const bool spline =
      opt.interpolation == Interpolation::BSpline3 || opt.interpolation == Interpolation::BSpline5;
  if (deform && !tiled) {
    srcA = &detail::interpolation_source(A, opt.interpolation, wsp.coefA, nt);
    srcB = &detail::interpolation_source(B, opt.interpolation, wsp.coefB, nt);
    for (core::ImageF* d : {&defA, &defB}) {
      d->width = width;
      d->height = height;
      d->data.resize(std::size_t(width) * height);
    }
  }

  GridField prev, cur;
  for (std::size_t p = 0; p < npass_max; ++p) {
    const auto t_pass = clock::now();
    const std::size_t gp = std::min(p, nbase - 1);
    const Grid& g = *pass_grid[gp];
    const auto& nm = *pass_mask[gp];
    const int ws = g.window;
    const std::size_t n = g.size();
    cur.grid = g;
    cur.u.assign(n, kNaN);
    cur.v.assign(n, kNaN);
    cur.status.assign(n, kNoPeak);
    cur.peak_ratio.assign(n, 0.0f);
    cur.correlation.assign(n, 0.0f);
    cur.replaced.assign(n, 0);
    if (opt.uncertainty) cur.peaks.assign(n, detail::Peak{});
    Interpolator pred{&prev.grid, &prev.u, &prev.v};
    const bool have_pred = p > 0;

    const core::ImageF* wa = &A;
    const core::ImageF* wb = &B;
    int row_off = 0;  // image row of wa's and wb's first row
    // Deforms image rows [q0, q1) of both images along the predictor into
    // defA/defB, whose first row is image row out0; sa/sb (first row s0) are
    // what warp() samples. One parallel loop (rows are independent), no
    // image-sized field.
    auto deform_rows = [&](int q0, int q1, int out0, const core::ImageF& sa, const core::ImageF& sb, int s0) {
      const Grid& pg = prev.grid;
      // Bilinear weights along x are the same for every row: once per call.
      std::vector<int> cj(width);
      std::vector<double> ct(width);
      for (int c = 0; c < width; ++c) pred.index(c, pg.cx(0), pg.nx, cj[c], ct[c]);
#pragma omp parallel num_threads(nt)
      {
        std::vector<float> pu_row(width), pv_row(width);
        std::vector<double> gu(pg.nx), gv(pg.nx);
#pragma omp for schedule(static)
        for (int r = q0; r < q1; ++r) {
          int i0;
          double ty;
          pred.index(r, pg.cy(0), pg.ny, i0, ty);
          const int i1 = std::min(i0 + 1, pg.ny - 1);
          const double* u0 = prev.u.data() + std::size_t(i0) * pg.nx;
          const double* u1 = prev.u.data() + std::size_t(i1) * pg.nx;
          const double* v0 = prev.v.data() + std::size_t(i0) * pg.nx;
          const double* v1 = prev.v.data() + std::size_t(i1) * pg.nx;
          // Bilinear is separable: blend the two grid rows once per image
          // row, then each pixel is one blend along x.
          for (int j = 0; j < pg.nx; ++j) {
            gu[j] = (1 - ty) * u0[j] + ty * u1[j];
            gv[j] = (1 - ty) * v0[j] + ty * v1[j];
          }
          for (int c = 0; c < width; ++c) {
            const int j0 = cj[c], j1 = std::min(j0 + 1, pg.nx - 1);
            const double tx = ct[c];
            pu_row[c] = static_cast<float>((1 - tx) * gu[j0] + tx * gu[j1]);
            pv_row[c] = static_cast<float>((1 - tx) * gv[j0] + tx * gv[j1]);
          }
          const std::size_t off = std::size_t(r - out0) * width;
          detail::warp_row(sa, pu_row.data(), pv_row.data(), -0.5f, opt.interpolation, defA.data.data() + off,
                           r - s0);
          detail::warp_row(sb, pu_row.data(), pv_row.data(), +0.5f, opt.interpolation, defB.data.data() + off,
                           r - s0);
        }
      }
    };
    // Node rows [i0, i1) of this pass, in one strip or all at once.
    const int nodes_per_strip = tiled ? std::max(1, (strip_rows - ws) / g.step + 1) : g.ny;
    // Strips: the largest predicted |v|, which sets how far beyond its rows
    // a strip's warp samples (once per pass, not per strip).
    double vmax = 0.0;
    if (tiled && have_pred)
      for (double vv : prev.v) vmax = std::max(vmax, std::abs(vv));
    // Makes wa/wb hold what node rows [i0, i1) read: the images themselves
    // without a predictor, else their deformed copies.
    auto prepare = [&](int i0, int i1) {
      wa = &A;
      wb = &B;
      row_off = 0;
      if (!(have_pred && deform)) return;
      const int q0 = std::max(0, g.y0 + i0 * g.step), q1 = std::min(height, g.y0 + (i1 - 1) * g.step + ws);
      if (!tiled) {
        deform_rows(q0, q1, 0, *srcA, *srcB, 0);
      } else {
        // The rows the warp samples: half the largest predicted v (which
        // the predictor's extrapolation beyond the outer nodes can triple),
        // the kernel's reach, and for B-splines a 32-row margin over which
        // the strip's own boundary fades from the coefficients (pole
        // 0.43^32 < 1e-11).
        const int reach = static_cast<int>(std::ceil(1.5 * vmax)) + 4 + (spline ? 32 : 0);
        const int s0 = spline ? std::max(0, q0 - reach) : 0,
                  s1 = spline ? std::min(height, q1 + reach) : height;
        const core::ImageF* sa = &A;
        const core::ImageF* sb = &B;
        if (spline) {
          sa = &detail::interpolation_rows(A, s0, s1, opt.interpolation, wsp.coefA, nt);
          sb = &detail::interpolation_rows(B, s0, s1, opt.interpolation, wsp.coefB, nt);
        }
        for (core::ImageF* d : {&defA, &defB}) {
          d->width = width;
          d->height = q1 - q0;
          d->data.resize(std::size_t(width) * (q1 - q0));
        }
        deform_rows(q0, q1, q0, *sa, *sb, s0);
        row_off = q0;
      }
      wa = &defA;
      wb = &defB;
    };

    // "predictor_passes": the last pass fits the plain correlation, unless
    // there is no deformation (then its residual is not small and the plain
    // estimator's pull towards the integer would show). Convergence can end
    // the iterations early, after a pass that used the unbiased estimator.
    const bool unbias =
        opt.unbiased_correlation == Unbiased::AllPasses ||
        (opt.unbiased_correlation == Unbiased::PredictorPasses && (p + 1 < npass_max || !deform));
    double res2 = 0.0;
    int nres = 0;
    // Fills the correlator with node k's window pair; returns the predictor
    // (pu, pv) the pair was deformed or offset by.
    auto fill_windows = [&](detail::Correlator& corr, std::size_t k, double& pu, double& pv) {
      const int i = static_cast<int>(k / g.nx), j = static_cast<int>(k % g.nx);
      const int c0 = g.x0 + j * g.step, r0 = g.y0 + i * g.step;
      pu = pv = 0.0;
      if (have_pred) pred.at(g.cx(j), g.cy(i), pu, pv);
      int sa_x = 0, sa_y = 0, sb_x = 0, sb_y = 0;  // integer window offsets (no deformation)
      if (have_pred && !deform) {
        const int tx = static_cast<int>(std::lround(pu)), ty = static_cast<int>(std::lround(pv));
        sa_x = -(tx / 2);
        sa_y = -(ty / 2);
        sb_x = tx + sa_x;
        sb_y = ty + sa_y;
        pu = tx;
        pv = ty;
      }
      copy_window(*wa, c0 + sa_x, r0 + sa_y - row_off, ws, corr.a());
      copy_window(*wb, c0 + sb_x, r0 + sb_y - row_off, ws, corr.b());
      if (nm[k] == 1) {
        neutralise_masked(mk, c0, r0, ws, corr.a());
        neutralise_masked(mk, c0, r0, ws, corr.b());
      }
    };
    for (int i0 = 0; i0 < g.ny; i0 += nodes_per_strip) {
      const int i1 = std::min(g.ny, i0 + nodes_per_strip);
      prepare(i0, i1);
      const std::size_t k0 = std::size_t(i0) * g.nx, k1 = std::size_t(i1) * g.nx;
#pragma omp parallel num_threads(nt) reduction(+ : res2, nres)
      {
        detail::Correlator corr(ws);
#pragma omp for schedule(dynamic, 16)
        for (std::size_t k = k0; k < k1; ++k) {
          if (nm[k] == 2) {
            cur.status[k] = kMasked;
            continue;
          }
          double pu, pv;
          fill_windows(corr, k, pu, pv);
          const detail::Peak pk = corr.run(opt.subpixel, static_cast<float>(vo.min_window_std), unbias);
          if (opt.uncertainty) cur.peaks[k] = pk;
          cur.peak_ratio[k] = pk.peak_ratio;
          cur.correlation[k] = pk.correlation;
          if (!pk.ok) continue;  // blank or saturated window: kNoPeak
          cur.u[k] = pu + pk.dx;
          cur.v[k] = pv + pk.dy;
          bool ok = pk.peak_ratio >= vo.min_peak_ratio && pk.correlation >= vo.min_correlation;
          if (vo.max_displacement_px > 0.0 && std::hypot(cur.u[k], cur.v[k]) > vo.max_displacement_px)
            ok = false;
          cur.status[k] = ok ? kValid : kRejected;
          if (ok && have_pred) {
            res2 += double(pk.dx) * pk.dx + double(pk.dy) * pk.dy;
            ++nres;
          }
        }
      }
    }

    PassReport rep;
    rep.window_px = ws;
    rep.vectors = static_cast<int>(n);
    if (vo.median_test) {
      // Up to 2 more sweeps over the neighbours of the vectors just rejected:
      // an outlier in a cluster of outliers is then judged against clean
      // neighbours. Only those are re-tested, so the test does not erode
      // good vectors in gradients by thinning their neighbourhoods.
      std::vector<std::uint8_t> rejected, retest;
      int count = median_test(cur, vo.median_eps_px, vo.median_threshold, nt, nullptr, &rejected);
      for (int sweep = 0; sweep < 2 && count > 0; ++sweep) {
        retest.assign(n, 0);
        for (int i = 0; i < g.ny; ++i)
          for (int j = 0; j < g.nx; ++j) {
            if (!rejected[std::size_t(i) * g.nx + j]) continue;
            for (int di = -1; di <= 1; ++di)
              for (int dj = -1; dj <= 1; ++dj) {
                const int ii = i + di, jj = j + dj;
                if (ii >= 0 && jj >= 0 && ii < g.ny && jj < g.nx) retest[std::size_t(ii) * g.nx + jj] = 1;
              }
          }
        count = median_test(cur, vo.median_eps_px, vo.median_threshold, nt, &retest, &rejected);
      }
    }
    std::vector<std::uint8_t> hole(n, 0);
    for (std::size_t k = 0; k < n; ++k) {
      if (cur.status[k] == kMasked) {
        ++rep.masked;
        continue;
      }
      if (cur.status[k] != kValid) {
        ++rep.rejected;
        cur.u[k] = kNaN;
        cur.v[k] = kNaN;
        hole[k] = 1;
      }
    }
    if (opt.replacement != Replacement::None && rep.rejected > 0) {
      fill_holes(g, cur.u, cur.v, hole, true);
      if (opt.replacement == Replacement::Inpaint) relax_holes(g, cur.u, cur.v, hole, 200);
      for (std::size_t k = 0; k < n; ++k)
        if (hole[k] && !std::isnan(cur.u[k])) {
          cur.replaced[k] = 1;
          ++rep.replaced;
        }
    }
    rep.rms_change_px = nres ? std::sqrt(res2 / nres) : 0.0;
    // The one-quarter rule (Keane & Adrian 1990): beyond a quarter of the
    // window too few particle pairs stay inside it for a reliable peak.
    for (std::size_t k = 0; k < n; ++k)
      if (cur.status[k] == kValid && std::hypot(cur.u[k], cur.v[k]) > 0.25 * ws) ++rep.beyond_quarter;
    rep.seconds = std::chrono::duration<double>(clock::now() - t_pass).count();
    sum.passes.push_back(rep);

    const bool last = p + 1 == npass_max || (p + 1 >= nbase && p >= 1 && opt.convergence_px > 0.0 &&
                                             rep.rms_change_px < opt.convergence_px);
    if (last) {
      // Correlation statistics read the asymmetry of a peak at the residual
      // of windows deformed onto each other; with integer offsets only
      // (deform false) the residual is up to half a pixel and the estimate
      // means nothing, so the channels stay NaN.
      if (opt.uncertainty && deform) {
        // Only the output pass: its windows are refilled and their pixel
        // shares re-read, which costs far less than the correlation did.
        cur.unc_u.assign(n, std::numeric_limits<float>::quiet_NaN());
        cur.unc_v.assign(n, std::numeric_limits<float>::quiet_NaN());
        // Strips are deformed once more for it (whole images are kept).
        for (int i0 = 0; i0 < g.ny; i0 += nodes_per_strip) {
          const int i1 = std::min(g.ny, i0 + nodes_per_strip);
          if (tiled) prepare(i0, i1);
          const std::size_t k0 = std::size_t(i0) * g.nx, k1 = std::size_t(i1) * g.nx;
#pragma omp parallel num_threads(nt)
          {
            detail::Correlator corr(ws);
#pragma omp for schedule(dynamic, 16)
            for (std::size_t k = k0; k < k1; ++k) {
              if (cur.status[k] != kValid) continue;
              double pu, pv;
              fill_windows(corr, k, pu, pv);
              const detail::Uncertainty un = corr.uncertainty(cur.peaks[k]);
              cur.unc_u[k] = un.u;
              cur.unc_v[k] = un.v;
            }
          }
        }
        // A vector its own statistics call unknown to within the limit is
        // rejected and left empty: replacing it now would invent it.
        if (vo.max_uncertainty_px > 0.0)
          for (std::size_t k = 0; k < n; ++k) {
            if (cur.status[k] != kValid) continue;
            const float s = std::hypot(cur.unc_u[k], cur.unc_v[k]);
            // NaN: the peak's shape gave no estimate (a very broad peak):
            // not evidence against the vector, which stays.
            if (s > vo.max_uncertainty_px) {
              cur.status[k] = kRejected;
              cur.u[k] = cur.v[k] = kNaN;
              cur.unc_u[k] = cur.unc_v[k] = std::numeric_limits<float>::quiet_NaN();
              ++sum.passes.back().rejected;
              ++sum.passes.back().uncertain;
            }
          }
      }
      break;
    }
    // Predictor for the next pass: every node filled (masked and unfilled
    // nodes from their neighbours; zero if nothing is known at all).
    prev = cur;
    std::vector<std::uint8_t> all(n, 1);
    fill_holes(g, prev.u, prev.v, all, false);
    for (std::size_t k = 0; k < n; ++k)
      if (std::isnan(prev.u[k])) {
        prev.u[k] = 0.0;
        prev.v[k] = 0.0;
      }
    if (opt.predictor_smoothing > 0.0) {
      // At the final size a field that is a plane plus white noise holds
      // nothing more to resolve: its noise is smoothed 4x harder (about the
      // plane), so iterating does not feed it back. A coarser pass's
      // predictor, and any field with structure, keep predictor_smoothing.
      const int sub = std::max(1, (ws + g.step - 1) / g.step);
      if (opt.predictor_smoothing_auto && p + 1 >= nbase && plane_plus_noise(g, prev.u, prev.v, sub)) {
        sum.passes.back().predictor_smoothing = 4 * opt.predictor_smoothing;
        smooth_about_plane(g, prev.u, prev.v, 4 * opt.predictor_smoothing, nt);
      } else {
        sum.passes.back().predictor_smoothing = opt.predictor_smoothing;
        smooth(g, prev.u, prev.v, opt.predictor_smoothing, nt);
      }
    }
  }

  // The output keeps a median replacement only where it is surrounded by
  // measured vectors: at least half of the hole's neighbours on the grid (and
  // two) are valid. A larger gap (a void, a wall, a blank region) stays empty
  // (NaN, valid 0, replaced 0) instead of being filled with invented vectors;
  // the predictors above were filled everywhere, as they must be.
  if (opt.replacement == Replacement::Median) {
    const Grid& g = cur.grid;
    for (int i = 0; i < g.ny; ++i)
      for (int j = 0; j < g.nx; ++j) {
        const std::size_t k = std::size_t(i) * g.nx + j;
        if (!cur.replaced[k]) continue;
        int around = 0, valid = 0;
        for (int di = -1; di <= 1; ++di)
          for (int dj = -1; dj <= 1; ++dj) {
            const int ii = i + di, jj = j + dj;
            if ((!di && !dj) || ii < 0 || jj < 0 || ii >= g.ny || jj >= g.nx) continue;
            const auto st = cur.status[std::size_t(ii) * g.nx + jj];
            if (st == kMasked) continue;
            ++around;
            valid += st == kValid;
          }
        if (valid >= 2 && 2 * valid >= around) continue;
        cur.u[k] = kNaN;
        cur.v[k] = kNaN;
        cur.replaced[k] = 0;
      }
  }
  if (opt.final_smoothing > 0.0) smooth(cur.grid, cur.u, cur.v, opt.final_smoothing, nt);

  // The output field on the final grid.
  auto& f = result.field;
  const Grid& g = cur.grid;
  f.x.resize(g.nx);
  f.y.resize(g.ny);
  for (int j = 0; j < g.nx; ++j) f.x[j] = g.cx(j);
  for (int i = 0; i < g.ny; ++i) f.y[i] = g.cy(i);
  const std::size_t n = g.size();
  f.u = cur.u;
  f.v = cur.v;
  f.valid.assign(n, 0);
  auto& pr = f.extra["peak_ratio"];
  auto& cc = f.extra["correlation"];
  auto& rp = f.extra["replaced"];
  pr.resize(n);
  cc.resize(n);
  rp.resize(n);
  if (opt.uncertainty) {
    auto& uu = f.extra["uncertainty_u_px"];
    auto& uv = f.extra["uncertainty_v_px"];
    auto& um = f.extra["uncertainty_px"];
    uu.assign(n, kNaN);
    uv.assign(n, kNaN);
    um.assign(n, kNaN);
    for (std::size_t k = 0; k < n && k < cur.unc_u.size(); ++k) {
      uu[k] = cur.unc_u[k];
      uv[k] = cur.unc_v[k];
      um[k] = std::hypot(uu[k], uv[k]);
    }
  }
  for (std::size_t k = 0; k < n; ++k) {
    f.valid[k] = cur.status[k] == kValid ? 1 : 0;
    pr[k] = cur.peak_ratio[k];
    cc[k] = cur.correlation[k];
    rp[k] = cur.replaced[k];
    if (cur.status[k] == kValid) ++sum.valid;
    if (cur.replaced[k]) ++sum.replaced;
    if (cur.status[k] == kMasked) ++sum.masked;
  }
  f.length_unit = "px";
  f.time_unit = "pair";
  sum.vectors = static_cast<int>(n);
  sum.seconds = std::chrono::duration<double>(clock::now() - t_start).count();
  return result;
}

std::string PivSummary::brief() const {
  std::ostringstream os;
  os << vectors << " vectors (" << valid << " valid, " << replaced << " replaced, " << masked
     << " masked) in " << passes.size() << " passes, ";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f s", seconds);
  os << buf;
  return os.str();
}

PivResult analyze(const core::ImageF& a, const core::ImageF& b, const PivOptions& options) {
  return Analyzer(options, a.width, a.height).analyze(a, b);
}

}  // namespace shearlab::piv
