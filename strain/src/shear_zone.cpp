// Shear-zone thresholds and widths, and the time average over a window of a
// PIV sequence (paper: "Suppression of Shear Localization", shear-zone figure).
#include "shearlab/strain/shear_zone.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include "shearlab/core/error.hpp"
#include "shearlab/core/progress.hpp"

namespace shearlab::strain {

namespace {
// Position where the profile crosses t between node a (above) and b (below).
double crossing(double ya, double ga, double yb, double gb, double t) {
  return ya + (yb - ya) * (ga - t) / (ga - gb);
}

// Per column j, the row of its largest finite value of g (ny x nx), -1 if
// none: the same for every level and for the band's angle, so found once.
std::vector<long> column_maxima(const std::vector<double>& g, std::size_t nx, std::size_t ny) {
  std::vector<long> rows(nx, -1);
  for (std::size_t j = 0; j < nx; ++j)
    for (std::size_t i = 0; i < ny; ++i) {
      const double v = g[i * nx + j];
      if (std::isfinite(v) && (rows[j] < 0 || v > g[std::size_t(rows[j]) * nx + j])) rows[j] = long(i);
    }
  return rows;
}

// The line y = a + b x through the column maxima (weights: the maxima) of
// the columns that reach half the map's maximum; a second pass without the
// columns more than two grid spacings off the first line. Returns atan(b).
double band_angle_deg(const std::vector<double>& x, const std::vector<double>& y,
                      const std::vector<double>& g, const std::vector<long>& maxima, double gmax) {
  const std::size_t nx = x.size(), ny = y.size();
  if (nx < 3 || ny < 2 || !(gmax > 0)) return 0.0;
  std::vector<double> cx, cy, cw;
  for (std::size_t j = 0; j < nx; ++j) {
    const long imax = maxima[j];
    if (imax < 0) continue;
    const double v = g[std::size_t(imax) * nx + j];
    if (v < 0.5 * gmax) continue;
    // Sub-node peak position from the parabola through the three nodes.
    double yc = y[std::size_t(imax)];
    if (imax > 0 && imax + 1 < long(ny)) {
      const double gm = g[std::size_t(imax - 1) * nx + j], gp = g[std::size_t(imax + 1) * nx + j];
      const double den = gm - 2 * v + gp;
      if (std::isfinite(gm) && std::isfinite(gp) && den < 0)
        yc +=
            std::clamp(0.5 * (gm - gp) / den, -0.5, 0.5) * (y[std::size_t(imax) + 1] - y[std::size_t(imax)]);
    }
    cx.push_back(x[j]);
    cy.push_back(yc);
    cw.push_back(v);
  }
  const double spacing = std::abs(y[1] - y[0]);
  std::vector<std::uint8_t> use(cx.size(), 1);
  double b = 0.0;
  for (int pass = 0; pass < 2; ++pass) {
    double sw = 0, sx = 0, sy = 0;
    for (std::size_t k = 0; k < cx.size(); ++k)
      if (use[k]) {
        sw += cw[k];
        sx += cw[k] * cx[k];
        sy += cw[k] * cy[k];
      }
    if (sw <= 0) return 0.0;
    const double mx = sx / sw, my = sy / sw;
    double sxx = 0, sxy = 0;
    std::size_t n = 0;
    for (std::size_t k = 0; k < cx.size(); ++k)
      if (use[k]) {
        sxx += cw[k] * (cx[k] - mx) * (cx[k] - mx);
        sxy += cw[k] * (cx[k] - mx) * (cy[k] - my);
        ++n;
      }
    if (n < 3 || sxx <= 0) return 0.0;
    b = sxy / sxx;
    const double a = my - b * mx;
    for (std::size_t k = 0; k < cx.size(); ++k) use[k] = std::abs(cy[k] - (a + b * cx[k])) <= 2 * spacing;
  }
  return std::atan(b) * 180.0 / M_PI;
}
}  // namespace

ShearZones shear_zones(const std::vector<double>& x, const std::vector<double>& y,
                       const std::vector<double>& dvxdy, const ShearZoneOptions& o) {
  const std::size_t nx = x.size(), ny = y.size();
  ShearZones z;
  z.abs_gradient.assign(nx * ny, kNaN);
  z.max_gradient = 0;
  for (std::size_t k = 0; k < nx * ny; ++k) {
    if (!std::isfinite(dvxdy[k])) continue;
    z.abs_gradient[k] = std::abs(dvxdy[k]);
    z.max_gradient = std::max(z.max_gradient, z.abs_gradient[k]);
  }
  const auto& g = z.abs_gradient;
  const std::vector<long> maxima = column_maxima(g, nx, ny);
  for (double p : o.levels) {
    ZoneLevel L;
    L.level = p;
    L.threshold = (o.threshold == ZoneThreshold::FractionOfMax ? p : 1.0 - p) * z.max_gradient;
    L.mask.assign(nx * ny, 0);
    for (std::size_t k = 0; k < nx * ny; ++k)
      L.mask[k] = std::isfinite(g[k]) && g[k] >= L.threshold && z.max_gradient > 0;
    L.width.assign(nx, kNaN);
    L.centre.assign(nx, kNaN);
    double sum = 0;
    std::size_t count = 0;
    for (std::size_t j = 0; j < nx; ++j) {
      const long imax = maxima[j];
      if (imax < 0) continue;
      L.centre[j] = y[std::size_t(imax)];
      const double gmax = g[std::size_t(imax) * nx + j];
      double w = 0;
      if (z.max_gradient > 0 && gmax >= L.threshold) {
        bool truncated = false;
        // Walk up (decreasing row) and down to the first node below threshold.
        long a = imax;
        while (a > 0 && std::isfinite(g[std::size_t(a - 1) * nx + j]) &&
               g[std::size_t(a - 1) * nx + j] >= L.threshold)
          --a;
        double top;
        if (a > 0 && std::isfinite(g[std::size_t(a - 1) * nx + j]))
          top = crossing(y[std::size_t(a)], g[std::size_t(a) * nx + j], y[std::size_t(a - 1)],
                         g[std::size_t(a - 1) * nx + j], L.threshold);
        else {
          top = y[std::size_t(a)];
          truncated = true;
        }
        long b = imax;
        const long last = long(ny) - 1;
        while (b < last && std::isfinite(g[std::size_t(b + 1) * nx + j]) &&
               g[std::size_t(b + 1) * nx + j] >= L.threshold)
          ++b;
        double bottom;
        if (b < last && std::isfinite(g[std::size_t(b + 1) * nx + j]))
          bottom = crossing(y[std::size_t(b)], g[std::size_t(b) * nx + j], y[std::size_t(b + 1)],
                            g[std::size_t(b + 1) * nx + j], L.threshold);
        else {
          bottom = y[std::size_t(b)];
          truncated = true;
        }
        w = bottom - top;
        if (truncated) ++L.truncated;
      }
      L.width[j] = w;
      sum += w;
      ++count;
    }
    L.mean_width = count ? sum / double(count) : kNaN;
    z.levels.push_back(std::move(L));
  }
  z.band_angle_deg = band_angle_deg(x, y, g, maxima, z.max_gradient);
  const double c = std::cos(z.band_angle_deg * M_PI / 180.0);
  for (auto& L : z.levels) L.mean_width_normal = L.mean_width * c;
  return z;
}

SequenceResult analyze_sequence(const std::vector<core::PivPair>& pairs, const core::Calibration& cal_file,
                                const StrainOptions& o, PairSink sink, void* user, bool show_progress) {
  if (pairs.empty()) throw InputError("the PIV file holds no complete pair: nothing to strain");
  const double mm_per_unit = o.calibration.mm_per_px > 0 ? o.calibration.mm_per_px : cal_file.mm_per_px;
  const double dt =
      o.calibration.frame_interval_s > 0 ? o.calibration.frame_interval_s : cal_file.frame_interval_s;
  if (o.window.mode == WindowMode::TimeS && !(dt > 0))
    throw ConfigError(
        "strain.window.mode = \"time_s\" needs the frame interval: the PIV file has none, set "
        "strain.calibration.frame_interval_s (or use window.mode \"frames\")");

  SequenceResult r;
  const auto& f0 = pairs.front().field;
  r.x = f0.x;
  r.y = f0.y;
  const std::size_t n = f0.size(), np = pairs.size();
  r.frame_a.resize(np);
  r.frame_b.resize(np);
  r.time_mid_s.assign(np, kNaN);
  r.gamma_mid.assign(np, kNaN);
  r.gamma_increment.assign(np, kNaN);
  r.in_window.assign(np, 0);
  for (std::size_t p = 0; p < np; ++p) {
    r.frame_a[p] = pairs[p].frame_a;
    r.frame_b[p] = pairs[p].frame_b;
    if (pairs[p].field.nx() != f0.nx() || pairs[p].field.ny() != f0.ny())
      throw InputError("PIV pair " + std::to_string(p) + " has a different grid from pair 0");
    if (pairs[p].frame_b <= pairs[p].frame_a)
      throw InputError("PIV pair " + std::to_string(p) + " has frame_b <= frame_a (" +
                       std::to_string(pairs[p].frame_a) + ", " + std::to_string(pairs[p].frame_b) + ")");
    if (dt > 0) r.time_mid_s[p] = 0.5 * double(pairs[p].frame_a + pairs[p].frame_b) * dt;
  }

  // Cumulative shear strain per frame: the rate of each pair spread over its
  // frames (overlapping pairs averaged), or the nominal rate. Needs every
  // pair's du/dy first when it is measured.
  std::int64_t fmin = r.frame_a[0], fmax = r.frame_b[0];
  for (std::size_t p = 0; p < np; ++p) {
    fmin = std::min(fmin, r.frame_a[p]);
    fmax = std::max(fmax, r.frame_b[p]);
  }
  const bool window_known = o.window.mode != WindowMode::ShearStrain || o.window.shear_strain_per_frame > 0;

  // Window membership from the pair's midpoint (frames, s or shear strain).
  double vmin = 0, vmax = 0;
  auto midpoint = [&](std::size_t p) {
    switch (o.window.mode) {
      case WindowMode::Frames:
        return 0.5 * double(r.frame_a[p] + r.frame_b[p]);
      case WindowMode::TimeS:
        return r.time_mid_s[p];
      case WindowMode::ShearStrain:
        return r.gamma_mid[p];
      case WindowMode::All:
        break;
    }
    return 0.0;
  };
  auto decide_window = [&] {
    r.pairs_in_window = 0;
    for (std::size_t p = 0; p < np; ++p) {
      const double m = midpoint(p);
      if (p == 0 || m < vmin) vmin = m;
      if (p == 0 || m > vmax) vmax = m;
      r.in_window[p] = o.window.mode == WindowMode::All || (m >= o.window.range[0] && m <= o.window.range[1]);
      r.pairs_in_window += r.in_window[p];
    }
    if (r.pairs_in_window == 0) {
      const char* unit = o.window.mode == WindowMode::Frames  ? "frames"
                         : o.window.mode == WindowMode::TimeS ? "s"
                                                              : "(shear strain)";
      std::ostringstream os;
      os << "strain.window.range = [" << o.window.range[0] << ", " << o.window.range[1] << "] ("
         << to_string(o.window.mode) << ") selects no pair: the " << np << " pairs' midpoints span " << vmin
         << " to " << vmax << " " << unit << "; choose a range inside it";
      throw ConfigError(os.str());
    }
  };
  auto cumulative_gamma = [&](const std::vector<double>& rate_per_frame) {
    std::vector<double> frame_rate(std::size_t(fmax - fmin + 1), 0.0), frame_cnt(frame_rate.size(), 0.0);
    for (std::size_t p = 0; p < np; ++p)
      for (std::int64_t fr = r.frame_a[p]; fr < r.frame_b[p]; ++fr) {
        frame_rate[std::size_t(fr - fmin)] += rate_per_frame[p];
        frame_cnt[std::size_t(fr - fmin)] += 1;
      }
    std::vector<double> gamma(frame_rate.size(), 0.0);  // at frame fmin + i
    for (std::size_t i = 1; i < gamma.size(); ++i)
      gamma[i] = gamma[i - 1] + (frame_cnt[i - 1] > 0 ? frame_rate[i - 1] / frame_cnt[i - 1] : 0.0);
    const double sign = gamma.back() < 0 ? -1.0 : 1.0;
    for (std::size_t p = 0; p < np; ++p)
      r.gamma_mid[p] =
          0.5 * sign * (gamma[std::size_t(r.frame_a[p] - fmin)] + gamma[std::size_t(r.frame_b[p] - fmin)]);
  };
  if (o.window.shear_strain_per_frame > 0) {
    // Nominal strain counts from frame 0.
    for (std::size_t p = 0; p < np; ++p) {
      r.gamma_increment[p] = o.window.shear_strain_per_frame * double(r.frame_b[p] - r.frame_a[p]);
      r.gamma_mid[p] = 0.5 * o.window.shear_strain_per_frame * double(r.frame_a[p] + r.frame_b[p]);
    }
  }
  if (window_known) decide_window();

  // Time average over the window, node by node over the pairs where defined.
  // dVx/dy = (du/dy) / (frames * dt): per s with a frame interval, else per frame.
  StrainField& m = r.mean;
  m.x = r.x;
  m.y = r.y;
  m.length_unit = f0.length_unit;
  std::vector<double>* dst[7] = {&m.dudx, &m.dudy, &m.dvdx, &m.dvdy, &m.exx, &m.eyy, &m.exy};
  for (auto* d : dst) d->assign(n, 0.0);
  std::vector<double> cnt(n, 0.0);
  r.dvxdy.assign(n, 0.0);
  auto accumulate = [&](std::size_t p, const std::vector<double>* const* src) {
    const double per = double(r.frame_b[p] - r.frame_a[p]) * (dt > 0 ? dt : 1.0);
    for (std::size_t k = 0; k < n; ++k) {
      if (!std::isfinite((*src[4])[k])) continue;
      cnt[k] += 1;
      for (int c = 0; c < 7; ++c) (*dst[c])[k] += (*src[c])[k];
      r.dvxdy[k] += (*src[1])[k] / per;
    }
  };

  // One pass over the pairs; when the window depends on the measured shear
  // strain, each pair's maps are kept (float) until the window is known.
  std::vector<std::vector<double>> kept;
  std::vector<double> rate_per_frame(np, 0.0);
  core::Progress progress("strain", double(np), "pairs", show_progress);
  StrainSummary summary;
  for (std::size_t p = 0; p < np; ++p) {
    StrainField s = compute(pairs[p].field, o, mm_per_unit, &summary);
    if (sink) sink(user, p, pairs[p], s);
    const std::vector<double>* src[7] = {&s.dudx, &s.dudy, &s.dvdx, &s.dvdy, &s.exx, &s.eyy, &s.exy};
    if (o.window.shear_strain_per_frame <= 0) {
      double sum = 0, c = 0;
      for (std::size_t k = 0; k < n; ++k)
        if (std::isfinite(s.dudy[k])) {
          sum += s.dudy[k];
          c += 1;
        }
      r.gamma_increment[p] = c > 0 ? sum / c : 0.0;
      rate_per_frame[p] = r.gamma_increment[p] / double(r.frame_b[p] - r.frame_a[p]);
    }
    if (window_known) {
      if (r.in_window[p]) accumulate(p, src);
    } else {
      for (int c = 0; c < 7; ++c) kept.emplace_back(src[c]->begin(), src[c]->end());
    }
    progress.advance();
  }
  progress.finish();
  r.summary = summary;
  if (o.window.shear_strain_per_frame <= 0) cumulative_gamma(rate_per_frame);
  if (!window_known) {
    decide_window();
    for (std::size_t p = 0; p < np; ++p) {
      if (!r.in_window[p]) continue;
      const std::vector<double>* src[7];
      for (int c = 0; c < 7; ++c) src[c] = &kept[p * 7 + std::size_t(c)];
      accumulate(p, src);
    }
  }
  for (std::size_t k = 0; k < n; ++k) {
    const double c = cnt[k];
    for (auto* d : dst) (*d)[k] = c > 0 ? (*d)[k] / c : kNaN;
    r.dvxdy[k] = c > 0 ? r.dvxdy[k] / c : kNaN;
  }
  r.dvxdy_unit = dt > 0 ? "1/s" : "1/frame";
  derive_maps(m, o, summary.zel_radius_x, summary.zel_radius_y);
  r.zones = shear_zones(r.x, r.y, r.dvxdy, o.shear_zone);
  return r;
}

}  // namespace shearlab::strain
