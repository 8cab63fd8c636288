// The micromechanical measures on one State (analyze.hpp): Love-Weber
// moments and REV stresses, link statistics, profiles along the region,
// Z_nc, persistence, packing. Pure functions of their inputs.
#include <algorithm>
#include <cmath>
#include <map>

#include "shearlab/core/error.hpp"
#include "shearlab/dem/analyze.hpp"

namespace shearlab::dem {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void add_outer(Tensor3& t, const Vec3& f, const Vec3& r, double w) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) t[3 * i + j] += w * f[i] * r[j];
}

Vec3 diff(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
double norm(const Vec3& a) { return std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); }

void check_id(const State& s, std::int64_t id, const char* what) {
  if (id < 0 || id >= static_cast<std::int64_t>(s.size()))
    throw InputError(std::string("state '") + s.name + "': " + what + " names bead " + std::to_string(id) +
                     " of " + std::to_string(s.size()) + ": the contact lists do not fit the beads");
}

double mean_or_nan(double sum, std::size_t n) { return n ? sum / static_cast<double>(n) : kNaN; }

Vec3 link_midpoint(const State& s, const State::Link& l) {
  check_id(s, l.a, "a link");
  check_id(s, l.b, "a link");
  const Vec3& a = s.position_m[l.a];
  const Vec3& b = s.position_m[l.b];
  return {0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1]), 0.5 * (a[2] + b[2])};
}

/// True when the link's midpoint lies in the region (always without one).
bool link_in(const State& s, const State::Link& l, const Region* region) {
  const Vec3 mid = link_midpoint(s, l);
  return !region || region->contains(mid);
}

}  // namespace

const char* stress_part_name(StressPart p) {
  switch (p) {
    case StressPart::Frictional:
      return "frictional";
    case StressPart::Link:
      return "link";
    case StressPart::Bending:
      return "bending";
    case StressPart::Wall:
      return "wall";
  }
  return "?";
}

void State::add_interaction(ContactKind kind, std::int64_t a, std::int64_t b, const Vec3& force_N,
                            const Vec3& branch_m) {
  if (kind == ContactKind::Link) {
    const double l = norm(branch_m);
    const double F =
        l > 0 ? (force_N[0] * branch_m[0] + force_N[1] * branch_m[1] + force_N[2] * branch_m[2]) / l : 0.0;
    links.push_back({a, b, F, branch_m});
  } else {
    (kind == ContactKind::Wall ? walls : frictional).push_back({a, b, force_N, branch_m});
  }
}

Region deformation_region(const std::array<double, 4>& bounds_m, double width_m, double delta_m,
                          const std::string& initiation) {
  Region r;
  r.x_min_m = bounds_m[0];
  r.x_max_m = bounds_m[1];
  r.z_min_m = bounds_m[2];
  r.z_max_m = bounds_m[3];
  r.y_min_m = 0;
  r.y_max_m = width_m;
  r.initiation_at_x_min = (initiation == "moving") == (delta_m >= 0);
  return r;
}

State capture_state(const Engine& e, const std::string& name) {
  State s;
  s.name = name;
  const Snapshot sn = e.snapshot();
  s.step = sn.step;
  s.time_s = sn.time_s;
  const std::size_t n = sn.radius_m.size();
  s.position_m.resize(n);
  s.rotation_rad.resize(n);
  for (std::size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) {
      s.position_m[i][k] = sn.position_m[3 * i + k];
      s.rotation_rad[i][k] = sn.rotation_rad[3 * i + k];
    }
  s.radius_m = sn.radius_m;
  s.chain_id = sn.chain_id;
  s.chain_index = sn.chain_index;
  for (const auto& c : e.contacts())
    s.add_interaction(
        c.kind, c.a, c.b,
        {c.normal_force_N[0] + c.tangential_force_N[0], c.normal_force_N[1] + c.tangential_force_N[1],
         c.normal_force_N[2] + c.tangential_force_N[2]},
        c.branch_m);
  s.bends = e.bends();
  return s;
}

BeadMoments bead_moments(const State& s) {
  BeadMoments m;
  m.w.assign(s.size(), {});
  const auto F = static_cast<int>(StressPart::Frictional), Lk = static_cast<int>(StressPart::Link),
             B = static_cast<int>(StressPart::Bending), Wl = static_cast<int>(StressPart::Wall);
  for (const auto& c : s.frictional) {
    check_id(s, c.a, "a contact");
    check_id(s, c.b, "a contact");
    add_outer(m.w[c.a][F], c.force_N, c.branch_m, 0.5);
    add_outer(m.w[c.b][F], c.force_N, c.branch_m, 0.5);
  }
  for (const auto& l : s.links) {
    check_id(s, l.a, "a link");
    check_id(s, l.b, "a link");
    const double len = norm(l.branch_m);
    if (!(len > 0)) continue;
    const Vec3 f{l.force_N * l.branch_m[0] / len, l.force_N * l.branch_m[1] / len,
                 l.force_N * l.branch_m[2] / len};
    add_outer(m.w[l.a][Lk], f, l.branch_m, 0.5);
    add_outer(m.w[l.b][Lk], f, l.branch_m, 0.5);
  }
  for (const auto& b : s.bends) {
    for (auto id : {b.a, b.b, b.c}) check_id(s, id, "a bend");
    Tensor3 t{};
    add_outer(t, b.force_a_N, diff(s.position_m[b.a], s.position_m[b.b]), 1.0);
    add_outer(t, b.force_c_N, diff(s.position_m[b.c], s.position_m[b.b]), 1.0);
    for (auto id : {b.a, b.b, b.c})
      for (int k = 0; k < 9; ++k) m.w[id][B][k] += t[k] / 3.0;
  }
  for (const auto& c : s.walls) {
    check_id(s, c.a, "a wall contact");
    // x_a - x_contact = -branch
    add_outer(m.w[c.a][Wl], c.force_N, {-c.branch_m[0], -c.branch_m[1], -c.branch_m[2]}, 1.0);
  }
  return m;
}

namespace {

RevStress rev_over(const State& s, const BeadMoments& w, const Region& r, double lo, double hi) {
  RevStress out;
  out.x_lo_m = lo;
  out.x_hi_m = hi;
  out.along = r.along(0.5 * (lo + hi));
  Region rev = r;  // the slab [lo, hi] of the region
  rev.x_min_m = lo;
  rev.x_max_m = hi;
  const double V = rev.volume_m3();
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (!rev.contains(s.position_m[i])) continue;
    ++out.beads;
    for (int q = 0; q < kStressParts; ++q)
      for (int k = 0; k < 9; ++k) out.part[q][k] += w.w[i][q][k];
  }
  for (int q = 0; q < kStressParts; ++q)
    for (int k = 0; k < 9; ++k) {
      out.part[q][k] /= V;
      out.total[k] += out.part[q][k];
    }
  return out;
}

}  // namespace

RevStress region_stress(const State& s, const BeadMoments& w, const Region& r) {
  return rev_over(s, w, r, r.x_min_m, r.x_max_m);
}

std::vector<RevStress> rev_stresses(const State& s, const BeadMoments& w, const Region& r,
                                    double rev_length_m, double stride_m) {
  if (!(rev_length_m > 0) || !(stride_m > 0))
    throw ConfigError("REV length and stride must be > 0 (got " + std::to_string(rev_length_m) + " m, " +
                      std::to_string(stride_m) + " m)");
  std::vector<RevStress> out;
  const double L = r.length_m();
  if (!(L > 0)) return out;
  if (rev_length_m >= L) {
    out.push_back(region_stress(s, w, r));
    return out;
  }
  const double first = r.x_min_m + 0.5 * rev_length_m, last = r.x_max_m - 0.5 * rev_length_m;
  // 1e-3: rounding in the bounds may let the last REV overhang by 0.1 % of
  // a stride, never drop it.
  const int n = static_cast<int>(std::floor((last - first) / stride_m + 1e-3)) + 1;
  for (int k = 0; k < n; ++k) {
    const double c = first + k * stride_m;
    out.push_back(rev_over(s, w, r, c - 0.5 * rev_length_m, c + 0.5 * rev_length_m));
  }
  if (!r.initiation_at_x_min) std::reverse(out.begin(), out.end());  // in L/L0 order
  return out;
}

LinkStatistics link_statistics(const State& s, const Region* region) {
  LinkStatistics st;
  double sum = 0, sum_t = 0, sum_c = 0;
  for (const auto& l : s.links) {
    if (!link_in(s, l, region)) continue;
    ++st.links;
    sum += l.force_N;
    if (l.force_N < 0) {
      ++st.tensile;
      sum_t += -l.force_N;
      st.max_tension_N = std::max(st.max_tension_N, -l.force_N);
    } else if (l.force_N > 0) {
      ++st.compressive;
      sum_c += l.force_N;
    }
  }
  st.mean_N = mean_or_nan(sum, st.links);
  st.mean_tensile_N = mean_or_nan(sum_t, st.tensile);
  st.mean_compressive_N = mean_or_nan(sum_c, st.compressive);
  st.tensile_fraction = st.links ? static_cast<double>(st.tensile) / static_cast<double>(st.links) : kNaN;
  return st;
}

Histogram link_force_histogram(const State& s, const Region* region, int bins) {
  if (bins < 1) throw ConfigError("histogram bins must be >= 1 (got " + std::to_string(bins) + ")");
  Histogram h;
  std::vector<double> f;
  double m = 0;
  for (const auto& l : s.links)
    if (link_in(s, l, region)) {
      f.push_back(l.force_N);
      m = std::max(m, std::abs(l.force_N));
    }
  if (f.empty() || !(m > 0)) return h;
  const double w = 2 * m / bins;
  h.count.assign(static_cast<std::size_t>(bins), 0);
  for (double x : f)
    ++h.count[std::min<std::size_t>(static_cast<std::size_t>(bins) - 1,
                                    static_cast<std::size_t>((x + m) / w))];
  for (int k = 0; k < bins; ++k) {
    h.lo.push_back(-m + k * w);
    h.hi.push_back(-m + (k + 1) * w);
    h.pdf.push_back(static_cast<double>(h.count[static_cast<std::size_t>(k)]) /
                    (static_cast<double>(f.size()) * w));
  }
  return h;
}

std::vector<int> non_covalent_coordination(const State& s) {
  std::vector<int> z(s.size(), 0);
  for (const auto& c : s.frictional) {
    check_id(s, c.a, "a contact");
    check_id(s, c.b, "a contact");
    ++z[c.a];
    ++z[c.b];
  }
  return z;
}

std::vector<double> adjacent_link_force(const State& s) {
  std::vector<double> f(s.size(), 0.0);
  for (const auto& l : s.links) {
    check_id(s, l.a, "a link");
    check_id(s, l.b, "a link");
    f[l.a] += l.force_N;
    f[l.b] += l.force_N;
  }
  return f;
}

namespace {

/// |rotation since the reference| and its y component, per bead.
void rotations(const State& s, const State* ref, std::vector<double>& mag, std::vector<double>& ry) {
  if (ref && ref->size() != s.size())
    throw InputError("state '" + s.name + "' has " + std::to_string(s.size()) + " beads, its reference '" +
                     ref->name + "' " + std::to_string(ref->size()));
  mag.resize(s.size());
  ry.resize(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    Vec3 d = s.rotation_rad[i];
    if (ref) d = diff(d, ref->rotation_rad[i]);
    mag[i] = norm(d);
    ry[i] = d[1];
  }
}

int bin_of(double t, int bins) {
  if (!(t >= 0) || !(t <= 1)) return -1;
  return std::min(bins - 1, static_cast<int>(t * bins));
}

}  // namespace

AlongProfile along_profile(const State& s, const Region& r, int bins, const State* reference) {
  if (bins < 1) throw ConfigError("profile bins must be >= 1 (got " + std::to_string(bins) + ")");
  AlongProfile p;
  const auto nb = static_cast<std::size_t>(bins);
  p.along_lo.resize(nb);
  p.along_hi.resize(nb);
  for (std::size_t k = 0; k < nb; ++k) {
    p.along_lo[k] = static_cast<double>(k) / bins;
    p.along_hi[k] = static_cast<double>(k + 1) / bins;
  }
  p.links.assign(nb, 0);
  p.beads.assign(nb, 0);
  std::vector<double> lsum(nb, 0), tsum(nb, 0), rsum(nb, 0), rysum(nb, 0), zsum(nb, 0);
  std::vector<std::size_t> tn(nb, 0);
  for (const auto& l : s.links) {
    const Vec3 mid = link_midpoint(s, l);
    if (!r.contains(mid)) continue;
    const int k = bin_of(r.along(mid[0]), bins);
    if (k < 0) continue;
    ++p.links[k];
    lsum[k] += l.force_N;
    if (l.force_N < 0) {
      ++tn[k];
      tsum[k] += -l.force_N;
    }
  }
  std::vector<double> mag, ry;
  rotations(s, reference, mag, ry);
  const auto z = non_covalent_coordination(s);
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (!r.contains(s.position_m[i])) continue;
    const int k = bin_of(r.along(s.position_m[i][0]), bins);
    if (k < 0) continue;
    ++p.beads[k];
    rsum[k] += mag[i];
    rysum[k] += ry[i];
    zsum[k] += z[i];
  }
  for (std::size_t k = 0; k < nb; ++k) {
    p.link_mean_N.push_back(mean_or_nan(lsum[k], p.links[k]));
    p.link_mean_tensile_N.push_back(mean_or_nan(tsum[k], tn[k]));
    p.tensile_fraction.push_back(p.links[k] ? static_cast<double>(tn[k]) / static_cast<double>(p.links[k])
                                            : kNaN);
    p.rotation_rad.push_back(mean_or_nan(rsum[k], p.beads[k]));
    p.rotation_y_rad.push_back(mean_or_nan(rysum[k], p.beads[k]));
    p.z_nc.push_back(mean_or_nan(zsum[k], p.beads[k]));
  }
  return p;
}

std::vector<double> rotation_since(const State& s, const State* reference) {
  std::vector<double> mag, ry;
  rotations(s, reference, mag, ry);
  return mag;
}

RotationSymmetry rotation_symmetry(const State& s, const Region& r, const State* reference) {
  std::vector<double> mag, ry;
  rotations(s, reference, mag, ry);
  double sum = 0, moment = 0, first = 0, second = 0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (!r.contains(s.position_m[i])) continue;
    const double t = r.along(s.position_m[i][0]);
    ++n;
    sum += mag[i];
    moment += t * mag[i];
    (t < 0.5 ? first : second) += mag[i];
  }
  RotationSymmetry out;
  if (n == 0) return out;
  out.mean_rad = sum / static_cast<double>(n);
  if (sum > 0) {
    out.centroid = moment / sum;
    out.asymmetry = (first - second) / (first + second);
  }
  return out;
}

ZncRelation znc_relation(const State& s, const Region* region) {
  const auto z = non_covalent_coordination(s);
  const auto f = adjacent_link_force(s);
  std::map<int, std::vector<double>> by;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s.chain_id[i] < 0) continue;
    if (region && !region->contains(s.position_m[i])) continue;
    by[z[i]].push_back(f[i]);
  }
  ZncRelation out;
  for (const auto& [zz, v] : by) {
    double m = 0;
    for (double x : v) m += x;
    m /= static_cast<double>(v.size());
    double var = 0;
    for (double x : v) var += (x - m) * (x - m);
    out.z_nc.push_back(zz);
    out.beads.push_back(v.size());
    out.mean_N.push_back(m);
    out.std_N.push_back(v.size() > 1 ? std::sqrt(var / static_cast<double>(v.size() - 1)) : 0.0);
  }
  return out;
}

Persistence persistence(const State& s) {
  Persistence out;
  std::map<std::int32_t, std::vector<std::pair<std::int32_t, std::size_t>>> chains;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (s.chain_id[i] >= 0) chains[s.chain_id[i]].push_back({s.chain_index[i], i});
  std::vector<double> csum;
  std::vector<std::size_t> cn;
  double lsum = 0;
  std::size_t ln = 0;
  for (auto& [id, beads] : chains) {
    std::sort(beads.begin(), beads.end());
    if (beads.size() < 3) continue;
    std::vector<Vec3> t;
    for (std::size_t k = 0; k + 1 < beads.size(); ++k) {
      const Vec3 u = diff(s.position_m[beads[k + 1].second], s.position_m[beads[k].second]);
      const double l = norm(u);
      lsum += l;
      ++ln;
      t.push_back({u[0] / l, u[1] / l, u[2] / l});
    }
    if (csum.size() < t.size()) {
      csum.resize(t.size(), 0.0);
      cn.resize(t.size(), 0);
    }
    for (std::size_t a = 0; a < t.size(); ++a)
      for (std::size_t b = a; b < t.size(); ++b) {
        csum[b - a] += t[a][0] * t[b][0] + t[a][1] * t[b][1] + t[a][2] * t[b][2];
        ++cn[b - a];
      }
  }
  if (ln == 0) return out;
  out.bond_length_m = lsum / static_cast<double>(ln);
  for (std::size_t k = 0; k < csum.size(); ++k)
    out.correlation.push_back(csum[k] / static_cast<double>(cn[k]));
  double sxy = 0, sxx = 0;
  for (std::size_t k = 1; k < out.correlation.size(); ++k) {
    if (!(out.correlation[k] > 0.1)) break;
    sxy += static_cast<double>(k) * std::log(out.correlation[k]);
    sxx += static_cast<double>(k * k);
  }
  if (sxx > 0) {
    const double slope = sxy / sxx;
    out.length_m = slope < 0 ? -out.bond_length_m / slope : std::numeric_limits<double>::infinity();
  }
  return out;
}

VelocityProfile velocity_profile(const State& from, const State& to, const Region& r, double bin_m,
                                 const std::vector<double>& levels) {
  if (!(bin_m > 0))
    throw ConfigError("velocity profile bins must be > 0 m (got " + std::to_string(bin_m) + ")");
  if (from.size() != to.size())
    throw InputError("states '" + from.name + "' and '" + to.name + "' hold different beads");
  VelocityProfile p;
  p.levels = levels;
  const double dd = to.shear_displacement_m - from.shear_displacement_m;
  if (!(std::abs(dd) > 0) || to.size() == 0) {
    p.width_m.assign(levels.size(), kNaN);
    return p;
  }
  const double L = r.length_m(), x0 = r.x_min_m + L / 3, x1 = r.x_max_m - L / 3;
  double zlo = std::numeric_limits<double>::infinity(), zhi = -zlo;
  for (const auto& q : to.position_m) {
    zlo = std::min(zlo, q[2]);
    zhi = std::max(zhi, q[2]);
  }
  const auto nb = static_cast<std::size_t>(std::floor((zhi - zlo) / bin_m)) + 1;
  std::vector<double> sum(nb, 0.0);
  p.beads.assign(nb, 0);
  for (std::size_t i = 0; i < to.size(); ++i) {
    const Vec3& q = to.position_m[i];
    if (q[0] < x0 || q[0] > x1) continue;
    const auto k = std::min(nb - 1, static_cast<std::size_t>((q[2] - zlo) / bin_m));
    sum[k] += (q[0] - from.position_m[i][0]) / dd;
    ++p.beads[k];
  }
  for (std::size_t k = 0; k < nb; ++k) {
    p.z_m.push_back(zlo + (static_cast<double>(k) + 0.5) * bin_m);
    p.v.push_back(mean_or_nan(sum[k], p.beads[k]));
  }
  p.gradient_1_m.assign(nb, kNaN);
  for (std::size_t k = 0; k < nb; ++k) {
    const std::size_t a = k > 0 ? k - 1 : k, b = k + 1 < nb ? k + 1 : k;
    if (a == b || !std::isfinite(p.v[a]) || !std::isfinite(p.v[b])) continue;
    p.gradient_1_m[k] = -(p.v[b] - p.v[a]) / (p.z_m[b] - p.z_m[a]);
  }
  std::size_t peak = nb;
  for (std::size_t k = 0; k < nb; ++k)
    if (std::isfinite(p.gradient_1_m[k]) && (peak == nb || p.gradient_1_m[k] > p.gradient_1_m[peak]))
      peak = k;
  if (peak == nb || !(p.gradient_1_m[peak] > 0)) {
    p.width_m.assign(levels.size(), kNaN);
    return p;
  }
  p.max_gradient_1_m = p.gradient_1_m[peak];
  const auto& g = p.gradient_1_m;
  for (double lev : levels) {
    const double th = lev * p.max_gradient_1_m;
    // walk from the peak to the last bin above, then interpolate to the
    // crossing with the first bin below (the end bin where data stops)
    auto end = [&](int dir) {
      std::size_t k = peak;
      while (true) {
        const long nk = static_cast<long>(k) + dir;
        if (nk < 0 || nk >= static_cast<long>(nb) || !std::isfinite(g[static_cast<std::size_t>(nk)]))
          return p.z_m[k];
        const auto n = static_cast<std::size_t>(nk);
        if (g[n] < th) return p.z_m[k] + (p.z_m[n] - p.z_m[k]) * (g[k] - th) / (g[k] - g[n]);
        k = n;
      }
    };
    p.width_m.push_back(end(+1) - end(-1));
  }
  return p;
}

double packing_fraction(const State& s, const Region& r) {
  const double V = r.volume_m3();
  if (!(V > 0)) return kNaN;
  double solid = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const Vec3& p = s.position_m[i];
    if (p[0] < r.x_min_m || p[0] > r.x_max_m || p[1] < r.y_min_m || p[1] > r.y_max_m) continue;
    const double R = s.radius_m[i];
    const double lo = std::max(r.z_min_m, p[2] - R) - p[2], hi = std::min(r.z_max_m, p[2] + R) - p[2];
    if (hi <= lo) continue;
    auto F = [R](double u) { return R * R * u - u * u * u / 3.0; };
    solid += kPi * (F(hi) - F(lo));
  }
  return solid / V;
}

}  // namespace shearlab::dem
