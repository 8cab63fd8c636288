// Gradient kernels, Green-Lagrange strain and its derived maps.
#include "shearlab/strain/strain.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "shearlab/core/error.hpp"

namespace shearlab::strain {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = 180.0 / kPi;

double spacing(const std::vector<double>& p) {
  return p.size() > 1 ? (p.back() - p.front()) / double(p.size() - 1) : 1.0;
}

// Least-squares plane through the valid vectors of the clipped window, solved
// on coordinates centred on their mean (the normal equations of the slopes
// then decouple from the offset and stay well conditioned).
void plane_fit(const core::VectorField& f, const GradientOptions& o, int rx, int ry, std::vector<double>& ux,
               std::vector<double>& uy, std::vector<double>& vx, std::vector<double>& vy) {
  const long nx = long(f.nx()), ny = long(f.ny());
  const long window = long(2 * rx + 1) * long(2 * ry + 1);
  const long min_points = std::max(3L, long(std::ceil(o.min_valid_fraction * double(window) - 1e-9)));
#pragma omp parallel for schedule(static)
  for (long i = 0; i < ny; ++i) {
    for (long j = 0; j < nx; ++j) {
      const std::size_t k = std::size_t(i * nx + j);
      if (!f.valid[k] && !o.fill_invalid) continue;
      double n = 0, sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
      double su = 0, sv = 0, sxu = 0, syu = 0, sxv = 0, syv = 0;
      const double x0 = f.x[std::size_t(j)], y0 = f.y[std::size_t(i)];
      for (long a = std::max(0L, i - ry); a <= std::min(ny - 1, i + ry); ++a) {
        const double dy = f.y[std::size_t(a)] - y0;
        for (long b = std::max(0L, j - rx); b <= std::min(nx - 1, j + rx); ++b) {
          const std::size_t m = std::size_t(a * nx + b);
          if (!f.valid[m]) continue;
          const double dx = f.x[std::size_t(b)] - x0, u = f.u[m], v = f.v[m];
          n += 1;
          sx += dx;
          sy += dy;
          sxx += dx * dx;
          syy += dy * dy;
          sxy += dx * dy;
          su += u;
          sv += v;
          sxu += dx * u;
          syu += dy * u;
          sxv += dx * v;
          syv += dy * v;
        }
      }
      if (n < double(min_points)) continue;
      const double cxx = sxx - sx * sx / n, cyy = syy - sy * sy / n, cxy = sxy - sx * sy / n;
      const double det = cxx * cyy - cxy * cxy;
      // Points on one line (or one point) cannot fix a plane.
      if (!(cxx > 0 && cyy > 0 && det > 1e-9 * cxx * cyy)) continue;
      const double cxu = sxu - sx * su / n, cyu = syu - sy * su / n;
      const double cxv = sxv - sx * sv / n, cyv = syv - sy * sv / n;
      ux[k] = (cyy * cxu - cxy * cyu) / det;
      uy[k] = (cxx * cyu - cxy * cxu) / det;
      vx[k] = (cyy * cxv - cxy * cyv) / det;
      vy[k] = (cxx * cyv - cxy * cxv) / det;
    }
  }
}

// d/dx (or d/dy) of one component at node k along an axis with neighbours
// km (previous) and kp (next): central if both are valid, else one-sided.
inline double diff(const std::vector<double>& c, const std::vector<std::uint8_t>& valid, std::size_t k,
                   long km, long kp, double pm, double p0, double pp) {
  const bool m = km >= 0 && valid[std::size_t(km)], p = kp >= 0 && valid[std::size_t(kp)];
  if (m && p) return (c[std::size_t(kp)] - c[std::size_t(km)]) / (pp - pm);
  if (p) return (c[std::size_t(kp)] - c[k]) / (pp - p0);
  if (m) return (c[k] - c[std::size_t(km)]) / (p0 - pm);
  return kNaN;
}

void central_difference(const core::VectorField& f, std::vector<double>& ux, std::vector<double>& uy,
                        std::vector<double>& vx, std::vector<double>& vy) {
  const long nx = long(f.nx()), ny = long(f.ny());
#pragma omp parallel for schedule(static)
  for (long i = 0; i < ny; ++i) {
    for (long j = 0; j < nx; ++j) {
      const std::size_t k = std::size_t(i * nx + j);
      if (!f.valid[k]) continue;
      const long jm = j > 0 ? long(k) - 1 : -1, jp = j + 1 < nx ? long(k) + 1 : -1;
      const long im = i > 0 ? long(k) - nx : -1, ip = i + 1 < ny ? long(k) + nx : -1;
      const double xm = j > 0 ? f.x[std::size_t(j - 1)] : 0, xp = j + 1 < nx ? f.x[std::size_t(j + 1)] : 0;
      const double ym = i > 0 ? f.y[std::size_t(i - 1)] : 0, yp = i + 1 < ny ? f.y[std::size_t(i + 1)] : 0;
      const double x0 = f.x[std::size_t(j)], y0 = f.y[std::size_t(i)];
      ux[k] = diff(f.u, f.valid, k, jm, jp, xm, x0, xp);
      vx[k] = diff(f.v, f.valid, k, jm, jp, xm, x0, xp);
      uy[k] = diff(f.u, f.valid, k, im, ip, ym, y0, yp);
      vy[k] = diff(f.v, f.valid, k, im, ip, ym, y0, yp);
      if (!(std::isfinite(ux[k]) && std::isfinite(uy[k]))) ux[k] = uy[k] = vx[k] = vy[k] = kNaN;
    }
  }
}
}  // namespace

Tensor2 green_lagrange(const Gradient& g) {
  Tensor2 e;
  e.xx = g.ux + 0.5 * (g.ux * g.ux + g.vx * g.vx);
  e.yy = g.vy + 0.5 * (g.uy * g.uy + g.vy * g.vy);
  e.xy = 0.5 * (g.uy + g.vx) + 0.5 * (g.ux * g.uy + g.vx * g.vy);
  return e;
}

double wrap180(double a) {
  if (!std::isfinite(a)) return kNaN;
  double r = std::fmod(a, 180.0);
  if (r < 0) r += 180.0;
  if (r >= 180.0) r -= 180.0;
  return r;
}

Principal principal(const Tensor2& e) {
  Principal p;
  const double mean = 0.5 * (e.xx + e.yy), half = 0.5 * (e.xx - e.yy);
  const double radius = std::hypot(half, e.xy);
  p.e1 = mean + radius;
  p.e2 = mean - radius;
  // Mohr's circle: tan 2 theta1 = 2 Exy / (Exx - Eyy).
  p.theta1_deg = wrap180(0.5 * std::atan2(2.0 * e.xy, e.xx - e.yy) * kDeg);
  return p;
}

ZelPair zero_extension_lines(const Tensor2& e, double noise_floor) {
  ZelPair z;
  const Principal p = principal(e);
  if (!(p.e1 > noise_floor && p.e2 < -noise_floor)) return z;
  // e1 cos^2 a + e2 sin^2 a = 0  =>  tan^2 a = -e1 / e2.
  const double alpha = std::atan(std::sqrt(-p.e1 / p.e2)) * kDeg;
  z.zel1_deg = wrap180(p.theta1_deg + alpha);
  z.zel2_deg = wrap180(p.theta1_deg - alpha);
  return z;
}

double rotation_deg(const Gradient& g) {
  // F = [[1 + ux, uy], [vx, 1 + vy]]; the rotation of its polar decomposition
  // in 2-D is atan2(F21 - F12, F11 + F22).
  return std::atan2(g.vx - g.uy, 2.0 + g.ux + g.vy) * kDeg;
}

double volumetric_strain(const Gradient& g) { return (1.0 + g.ux) * (1.0 + g.vy) - g.uy * g.vx - 1.0; }

double normal_strain(const Tensor2& e, double angle_deg) {
  const double c = std::cos(angle_deg / kDeg), s = std::sin(angle_deg / kDeg);
  return e.xx * c * c + 2.0 * e.xy * c * s + e.yy * s * s;
}

double dominant_zel_deg(const ZelPair& z, const Gradient& g) {
  if (!std::isfinite(z.zel1_deg)) return kNaN;
  // Rate of rotation of a material line along n: t^T (grad u) n, t = n + 90.
  auto spin = [&](double a) {
    const double c = std::cos(a / kDeg), s = std::sin(a / kDeg);
    const double gn_x = g.ux * c + g.uy * s, gn_y = g.vx * c + g.vy * s;
    return std::abs(-s * gn_x + c * gn_y);
  };
  return spin(z.zel1_deg) <= spin(z.zel2_deg) ? z.zel1_deg : z.zel2_deg;
}

Radii neighbourhood_radii(const core::VectorField& f, const StrainOptions& o, double mm_per_unit) {
  Radii r;
  const double hx = spacing(f.x), hy = spacing(f.y);
  const double bd_units = mm_per_unit > 0 ? o.calibration.bead_diameter_mm / mm_per_unit : 0.0;
  auto nodes = [](double half, double h) { return std::max(1, int(std::lround(half / h))); };
  if (o.gradient.fit_window_bd > 0) {
    if (bd_units <= 0)
      throw ConfigError("strain.gradient.fit_window_bd = " + core::to_message(o.gradient.fit_window_bd) +
                        " needs a calibration: set strain.calibration.mm_per_px (or use "
                        "gradient.fit_radius_nodes)");
    r.fit_x = nodes(0.5 * o.gradient.fit_window_bd * bd_units, hx);
    r.fit_y = nodes(0.5 * o.gradient.fit_window_bd * bd_units, hy);
  } else {
    r.fit_x = r.fit_y = o.gradient.fit_radius_nodes;
  }
  if (bd_units > 0) {
    r.zel_x = std::max(0, int(std::lround(0.5 * o.zel.window_bd * bd_units / hx)));
    r.zel_y = std::max(0, int(std::lround(0.5 * o.zel.window_bd * bd_units / hy)));
  } else {
    r.zel_x = r.zel_y = o.zel.radius_nodes;
  }
  return r;
}

void displacement_gradient(const core::VectorField& f, const GradientOptions& o, int rx, int ry,
                           std::vector<double>& ux, std::vector<double>& uy, std::vector<double>& vx,
                           std::vector<double>& vy) {
  const std::size_t n = f.size();
  ux.assign(n, kNaN);
  uy.assign(n, kNaN);
  vx.assign(n, kNaN);
  vy.assign(n, kNaN);
  if (o.method == GradientMethod::PlaneFit)
    plane_fit(f, o, rx, ry, ux, uy, vx, vy);
  else
    central_difference(f, ux, uy, vx, vy);
}

std::vector<double> box_mean(const std::vector<double>& values, std::size_t nx, std::size_t ny, int rx,
                             int ry) {
  // Summed-area tables of the finite values and of their count.
  const std::size_t w = nx + 1;
  std::vector<double> sum(w * (ny + 1), 0.0), cnt(w * (ny + 1), 0.0);
  for (std::size_t i = 0; i < ny; ++i) {
    double rs = 0, rc = 0;
    for (std::size_t j = 0; j < nx; ++j) {
      const double v = values[i * nx + j];
      if (std::isfinite(v)) {
        rs += v;
        rc += 1;
      }
      sum[(i + 1) * w + j + 1] = sum[i * w + j + 1] + rs;
      cnt[(i + 1) * w + j + 1] = cnt[i * w + j + 1] + rc;
    }
  }
  std::vector<double> out(nx * ny, kNaN);
  for (std::size_t i = 0; i < ny; ++i) {
    const std::size_t a0 = i >= std::size_t(ry) ? i - std::size_t(ry) : 0,
                      a1 = std::min(ny, i + std::size_t(ry) + 1);
    for (std::size_t j = 0; j < nx; ++j) {
      const std::size_t b0 = j >= std::size_t(rx) ? j - std::size_t(rx) : 0,
                        b1 = std::min(nx, j + std::size_t(rx) + 1);
      auto box = [&](const std::vector<double>& t) {
        return t[a1 * w + b1] - t[a0 * w + b1] - t[a1 * w + b0] + t[a0 * w + b0];
      };
      const double c = box(cnt);
      if (c > 0.5) out[i * nx + j] = box(sum) / c;
    }
  }
  return out;
}

std::vector<std::vector<double>> box_means(const std::vector<const std::vector<double>*>& channels,
                                           std::size_t nx, std::size_t ny, int rx, int ry) {
  // One count table and one reused sum table (fewer large allocations than
  // box_mean per channel: this runs on every field).
  const std::size_t w = nx + 1, n = nx * ny;
  std::vector<std::uint8_t> use(n, 1);
  for (const auto* c : channels)
    for (std::size_t k = 0; k < n; ++k) use[k] &= std::isfinite((*c)[k]) ? 1 : 0;
  auto table = [&](std::vector<double>& t, const std::vector<double>* c) {
    for (std::size_t i = 0; i < ny; ++i) {
      double rs = 0;
      for (std::size_t j = 0; j < nx; ++j) {
        const std::size_t k = i * nx + j;
        if (use[k]) rs += c ? (*c)[k] : 1.0;
        t[(i + 1) * w + j + 1] = t[i * w + j + 1] + rs;
      }
    }
  };
  std::vector<double> cnt(w * (ny + 1), 0.0);
  table(cnt, nullptr);
  std::vector<std::vector<double>> out(channels.size());
  // Channels are independent: one per thread, each with its own sum table.
#pragma omp parallel for schedule(dynamic)
  for (std::size_t ch = 0; ch < channels.size(); ++ch) {
    std::vector<double> sum(w * (ny + 1), 0.0);
    table(sum, channels[ch]);
    std::vector<double>& m = out[ch];
    m.assign(n, kNaN);
    for (std::size_t i = 0; i < ny; ++i) {
      const std::size_t a0 = i >= std::size_t(ry) ? i - std::size_t(ry) : 0,
                        a1 = std::min(ny, i + std::size_t(ry) + 1);
      for (std::size_t j = 0; j < nx; ++j) {
        const std::size_t b0 = j >= std::size_t(rx) ? j - std::size_t(rx) : 0,
                          b1 = std::min(nx, j + std::size_t(rx) + 1);
        const double cc = cnt[a1 * w + b1] - cnt[a0 * w + b1] - cnt[a1 * w + b0] + cnt[a0 * w + b0];
        if (cc > 0.5)
          m[i * nx + j] = (sum[a1 * w + b1] - sum[a0 * w + b1] - sum[a1 * w + b0] + sum[a0 * w + b0]) / cc;
      }
    }
  }
  return out;
}

void derive_maps(StrainField& s, const StrainOptions& o, int zel_rx, int zel_ry) {
  const std::size_t n = s.size();
  for (auto* a : {&s.e1, &s.e2, &s.theta1_deg, &s.zel1_deg, &s.zel2_deg, &s.volumetric, &s.max_shear,
                  &s.rotation_deg, &s.dominant_zel_deg, &s.dominant_zel_shear})
    a->assign(n, kNaN);
  s.valid.assign(n, 0);
#pragma omp parallel for schedule(static)
  for (std::size_t k = 0; k < n; ++k) {
    const Tensor2 e{s.exx[k], s.eyy[k], s.exy[k]};
    const Gradient g{s.dudx[k], s.dudy[k], s.dvdx[k], s.dvdy[k]};
    if (!(std::isfinite(e.xx) && std::isfinite(e.yy) && std::isfinite(e.xy))) continue;
    s.valid[k] = 1;
    const Principal p = principal(e);
    s.e1[k] = p.e1;
    s.e2[k] = p.e2;
    s.theta1_deg[k] = p.theta1_deg;
    const ZelPair z = zero_extension_lines(e, o.zel.noise_floor);
    s.zel1_deg[k] = z.zel1_deg;
    s.zel2_deg[k] = z.zel2_deg;
    s.max_shear[k] = p.e1 - p.e2;
    if (std::isfinite(g.ux)) {
      s.volumetric[k] = volumetric_strain(g);
      s.rotation_deg[k] = rotation_deg(g);
    }
  }
  // Dominant ZEL: ZEL of the strain (and gradient) averaged over the window,
  // over the nodes where all seven are defined.
  const auto means =
      box_means({&s.exx, &s.eyy, &s.exy, &s.dudx, &s.dudy, &s.dvdx, &s.dvdy}, s.nx(), s.ny(), zel_rx, zel_ry);
  const auto &mxx = means[0], &myy = means[1], &mxy = means[2];
  const auto &gux = means[3], &guy = means[4], &gvx = means[5], &gvy = means[6];
#pragma omp parallel for schedule(static)
  for (std::size_t k = 0; k < n; ++k) {
    if (!s.valid[k]) continue;
    const Tensor2 e{mxx[k], myy[k], mxy[k]};
    const ZelPair z = zero_extension_lines(e, o.zel.noise_floor);
    const double d = dominant_zel_deg(z, Gradient{gux[k], guy[k], gvx[k], gvy[k]});
    s.dominant_zel_deg[k] = d;
    if (std::isfinite(d)) {
      // Engineering shear strain on the ZEL: 2 t^T E n.
      const double c = std::cos(d / kDeg), sn = std::sin(d / kDeg);
      s.dominant_zel_shear[k] = 2.0 * ((e.yy - e.xx) * c * sn + e.xy * (c * c - sn * sn));
    }
  }
}

StrainField compute(const core::VectorField& f, const StrainOptions& o, double mm_per_unit,
                    StrainSummary* summary) {
  f.check("strain input");
  if (f.nx() < 2 || f.ny() < 2)
    throw InputError("strain input: the grid is " + std::to_string(f.nx()) + " x " + std::to_string(f.ny()) +
                     " nodes; a gradient needs at least 2 x 2");
  const std::size_t nvalid = f.count_valid();
  if (nvalid == 0)
    throw InputError("strain input: all " + std::to_string(f.size()) +
                     " vectors are invalid (valid = 0 or NaN): there is nothing to differentiate");
  const Radii r = neighbourhood_radii(f, o, mm_per_unit);
  if (o.output.threads > 0) omp_set_num_threads(o.output.threads);
  StrainField s;
  s.x = f.x;
  s.y = f.y;
  s.length_unit = f.length_unit;
  displacement_gradient(f, o.gradient, r.fit_x, r.fit_y, s.dudx, s.dudy, s.dvdx, s.dvdy);
  const std::size_t n = f.size();
  s.exx.assign(n, kNaN);
  s.eyy.assign(n, kNaN);
  s.exy.assign(n, kNaN);
  for (std::size_t k = 0; k < n; ++k) {
    if (!std::isfinite(s.dudx[k])) continue;
    const Tensor2 e = green_lagrange({s.dudx[k], s.dudy[k], s.dvdx[k], s.dvdy[k]});
    s.exx[k] = e.xx;
    s.eyy[k] = e.yy;
    s.exy[k] = e.xy;
  }
  derive_maps(s, o, r.zel_x, r.zel_y);
  if (summary) {
    summary->fit_radius_x = o.gradient.method == GradientMethod::PlaneFit ? r.fit_x : 1;
    summary->fit_radius_y = o.gradient.method == GradientMethod::PlaneFit ? r.fit_y : 1;
    summary->zel_radius_x = r.zel_x;
    summary->zel_radius_y = r.zel_y;
    summary->calibrated = mm_per_unit > 0;
    summary->nodes = n;
    summary->valid_in = nvalid;
    summary->valid_out = 0;
    summary->zel_nodes = 0;
    for (std::size_t k = 0; k < n; ++k) {
      summary->valid_out += s.valid[k];
      summary->zel_nodes += std::isfinite(s.zel1_deg[k]) ? 1 : 0;
    }
  }
  return s;
}

}  // namespace shearlab::strain
