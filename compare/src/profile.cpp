// Velocity profiles and their sigmoid fit (profile.hpp).
#include "shearlab/compare/profile.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

#include "shearlab/core/error.hpp"

namespace shearlab::compare {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}

VelocityProfile velocity_profile(const core::PivHeader& h, const std::vector<core::PivPair>& pairs,
                                 const std::vector<std::size_t>& use, const ProfileOptions& o) {
  const auto& c = h.calibration;
  if (!c.has_length())
    throw ConfigError("velocity profile: the field has no mm_per_px; give the PIV run --mm-per-px");
  if (!c.has_time())
    throw ConfigError(
        "velocity profile: the field has no frame_interval_s; give the PIV run --frame-interval-s");
  if (!c.has_shear_speed())
    throw ConfigError(
        "velocity profile: the field has no shear_speed_mm_per_s; give the PIV run --shear-speed-mm-per-s");
  if (!(o.column_fraction > 0 && o.column_fraction <= 1))
    throw ConfigError("velocity profile: column_fraction = " + std::to_string(o.column_fraction) +
                      " must be in (0, 1]");
  const std::size_t nx = h.x_px.size(), ny = h.y_px.size();
  // The middle columns: the fraction of the grid centred on its middle.
  const auto keep = std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(o.column_fraction * nx)));
  const std::size_t c0 = (nx - std::min(keep, nx)) / 2, c1 = c0 + std::min(keep, nx);
  const double scale = c.mm_per_px / c.frame_interval_s / c.shear_speed_mm_per_s;
  VelocityProfile p;
  p.y_px = h.y_px;
  std::vector<double> sum(ny, 0.0), sum2(ny, 0.0);
  p.count.assign(ny, 0);
  for (std::size_t k : use) {
    if (k >= pairs.size())
      throw InputError("velocity profile: pair " + std::to_string(k) + " does not exist");
    const core::VectorField& f = pairs[k].field;
    if (f.nx() != nx || f.ny() != ny)
      throw InputError("velocity profile: pair " + std::to_string(k) + " is not on the file's grid");
    for (std::size_t r = 0; r < ny; ++r)
      for (std::size_t col = c0; col < c1; ++col) {
        const std::size_t i = f.index(r, col);
        if (!f.valid[i] || !std::isfinite(f.u[i])) continue;
        const double v = f.u[i] * scale;
        sum[r] += v;
        sum2[r] += v * v;
        ++p.count[r];
      }
    ++p.pairs;
  }
  p.vx_norm.assign(ny, kNaN);
  p.std.assign(ny, kNaN);
  for (std::size_t r = 0; r < ny; ++r) {
    if (p.count[r] < std::max<std::size_t>(1, o.min_vectors)) continue;
    const double n = static_cast<double>(p.count[r]), m = sum[r] / n;
    p.vx_norm[r] = m;
    p.std[r] = std::sqrt(std::max(0.0, sum2[r] / n - m * m));
  }
  return p;
}

double sigmoid(const SigmoidFit& f, double y) {
  return f.lo + (f.hi - f.lo) / (1.0 + std::exp(-(y - f.centre_px) / f.width_px));
}

SigmoidFit fit_sigmoid(const std::vector<double>& y, const std::vector<double>& v) {
  std::vector<double> ys, vs;
  for (std::size_t i = 0; i < std::min(y.size(), v.size()); ++i)
    if (std::isfinite(y[i]) && std::isfinite(v[i])) {
      ys.push_back(y[i]);
      vs.push_back(v[i]);
    }
  SigmoidFit f;
  f.rows = ys.size();
  if (ys.size() < 5) return f;
  // Start: the ends' levels, the centre where the profile crosses their
  // mean, a width of a tenth of the span.
  const std::size_t q = std::max<std::size_t>(1, ys.size() / 5);
  double lo = 0, hi = 0;
  for (std::size_t i = 0; i < q; ++i) {
    lo += vs[i] / q;
    hi += vs[ys.size() - 1 - i] / q;
  }
  const double mid = 0.5 * (lo + hi);
  double centre = 0.5 * (ys.front() + ys.back());
  for (std::size_t i = 1; i < ys.size(); ++i)
    if ((vs[i - 1] - mid) * (vs[i] - mid) <= 0) {
      const double t = vs[i] != vs[i - 1] ? (mid - vs[i - 1]) / (vs[i] - vs[i - 1]) : 0.5;
      centre = ys[i - 1] + t * (ys[i] - ys[i - 1]);
      break;
    }
  const double span = std::abs(ys.back() - ys.front());
  Eigen::Vector4d p(lo, hi, centre, std::max(1e-3 * span, 0.1 * span));
  auto residuals = [&](const Eigen::Vector4d& a, Eigen::VectorXd& r, Eigen::MatrixXd* J) {
    const std::size_t n = ys.size();
    r.resize(static_cast<Eigen::Index>(n));
    if (J) J->resize(static_cast<Eigen::Index>(n), 4);
    for (std::size_t i = 0; i < n; ++i) {
      const double z = (ys[i] - a[2]) / a[3], e = std::exp(-z), s = 1.0 / (1.0 + e);
      const auto k = static_cast<Eigen::Index>(i);
      r[k] = a[0] + (a[1] - a[0]) * s - vs[i];
      if (J) {
        const double ds = s * s * e;  // ds/dz
        (*J)(k, 0) = 1 - s;
        (*J)(k, 1) = s;
        (*J)(k, 2) = (a[1] - a[0]) * ds * (-1.0 / a[3]);
        (*J)(k, 3) = (a[1] - a[0]) * ds * (-z / a[3]);
      }
    }
  };
  Eigen::VectorXd r, rn;
  Eigen::MatrixXd J;
  residuals(p, r, &J);
  double cost = r.squaredNorm(), lambda = 1e-3;
  bool converged = false;
  for (int it = 0; it < 200; ++it) {
    const Eigen::Matrix4d A = J.transpose() * J;
    const Eigen::Vector4d g = J.transpose() * r;
    Eigen::Matrix4d M = A;
    for (int d = 0; d < 4; ++d) M(d, d) += lambda * std::max(A(d, d), 1e-12);
    const Eigen::Vector4d step = M.ldlt().solve(-g);
    Eigen::Vector4d trial = p + step;
    if (std::abs(trial[3]) < 1e-6 * std::max(1.0, span))
      trial[3] = std::copysign(1e-6 * std::max(1.0, span), p[3]);
    residuals(trial, rn, nullptr);
    const double c2 = rn.squaredNorm();
    if (std::isfinite(c2) && c2 < cost) {
      const bool small = cost - c2 < 1e-14 * std::max(1.0, cost) || step.norm() < 1e-10 * (1 + p.norm());
      p = trial;
      cost = c2;
      residuals(p, r, &J);
      lambda = std::max(1e-12, lambda / 3);
      if (small) {
        converged = true;
        break;
      }
    } else {
      lambda *= 4;
      if (lambda > 1e12) {
        converged = true;  // no descent left: a minimum to the precision available
        break;
      }
    }
  }
  // One function, two parameter sets: keep the width positive.
  if (p[3] < 0) {
    std::swap(p[0], p[1]);
    p[3] = -p[3];
  }
  f.lo = p[0];
  f.hi = p[1];
  f.centre_px = p[2];
  f.width_px = p[3];
  f.rmse = std::sqrt(cost / static_cast<double>(ys.size()));
  f.ok = converged && std::isfinite(f.rmse);
  return f;
}

}  // namespace shearlab::compare
