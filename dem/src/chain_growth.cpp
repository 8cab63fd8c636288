#include "shearlab/dem/chain_growth.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>

#include "shearlab/core/error.hpp"

namespace shearlab::dem {
namespace {

constexpr double kPi = 3.14159265358979323846;
const char* const kAxis[3] = {"x", "y", "z"};

// Uniform in [0, 1) from the top 53 bits: identical on every platform,
// unlike std::uniform_real_distribution.
double uniform01(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * (1.0 / 9007199254740992.0);
}

// Cell grid over the box with head/next linked lists. Beads are removed in
// the reverse order they were added (a dead end is unwound from the chain's
// tail), so the bead to remove is always the head of its cell.
class Grid {
 public:
  Grid(const Vec3& lo, const Vec3& hi, double min_cell) : lo_(lo) {
    for (int a = 0; a < 3; ++a) {
      const double len = hi[a] - lo[a];
      n_[a] = std::max<std::int64_t>(1, static_cast<std::int64_t>(std::floor(len / min_cell)));
    }
    // Bound the memory of huge boxes: larger cells stay correct.
    while (n_[0] * n_[1] * n_[2] > (std::int64_t{1} << 22)) {
      const int a = static_cast<int>(std::max_element(n_, n_ + 3) - n_);
      n_[a] = std::max<std::int64_t>(1, n_[a] / 2);
    }
    for (int a = 0; a < 3; ++a) h_[a] = (hi[a] - lo[a]) / static_cast<double>(n_[a]);
    head_.assign(static_cast<std::size_t>(n_[0] * n_[1] * n_[2]), -1);
  }

  std::int64_t coord(int a, double v) const {
    const auto c = static_cast<std::int64_t>(std::floor((v - lo_[a]) / h_[a]));
    return std::clamp<std::int64_t>(c, 0, n_[a] - 1);
  }
  std::size_t cell(const Vec3& p) const {
    return static_cast<std::size_t>((coord(2, p[2]) * n_[1] + coord(1, p[1])) * n_[0] + coord(0, p[0]));
  }

  void add(int bead, const Vec3& p) {
    const std::size_t c = cell(p);
    if (next_.size() <= static_cast<std::size_t>(bead)) next_.resize(static_cast<std::size_t>(bead) + 1, -1);
    next_[static_cast<std::size_t>(bead)] = head_[c];
    head_[c] = bead;
  }
  void remove_last(int bead, const Vec3& p) {
    head_[cell(p)] = next_[static_cast<std::size_t>(bead)];  // bead is the newest in its cell
  }

  // True if a bead of pts lies closer than dmin to p.
  bool overlaps(const Vec3& p, const std::vector<Vec3>& pts, double dmin) const {
    const double d2 = dmin * dmin;
    std::int64_t c[3];
    for (int a = 0; a < 3; ++a) c[a] = coord(a, p[a]);
    for (std::int64_t k = std::max<std::int64_t>(0, c[2] - 1);
         k <= std::min<std::int64_t>(n_[2] - 1, c[2] + 1); ++k)
      for (std::int64_t j = std::max<std::int64_t>(0, c[1] - 1);
           j <= std::min<std::int64_t>(n_[1] - 1, c[1] + 1); ++j)
        for (std::int64_t i = std::max<std::int64_t>(0, c[0] - 1);
             i <= std::min<std::int64_t>(n_[0] - 1, c[0] + 1); ++i)
          for (int b = head_[static_cast<std::size_t>((k * n_[1] + j) * n_[0] + i)]; b >= 0;
               b = next_[static_cast<std::size_t>(b)]) {
            const Vec3& q = pts[static_cast<std::size_t>(b)];
            const double dx = p[0] - q[0], dy = p[1] - q[1], dz = p[2] - q[2];
            if (dx * dx + dy * dy + dz * dz < d2) return true;
          }
    return false;
  }

 private:
  Vec3 lo_;
  std::int64_t n_[3];
  double h_[3];
  std::vector<int> head_, next_;
};

Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
Vec3 normalized(const Vec3& v) {
  const double n = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  return {v[0] / n, v[1] / n, v[2] / n};
}

// Uniform direction on the cap of half-angle acos(cos_max) around the unit
// axis (cos_max = -1: the whole sphere): cos(angle) uniform in [cos_max, 1]
// gives equal area (Archimedes), azimuth uniform.
Vec3 cap_direction(std::mt19937_64& rng, const Vec3& axis, double cos_max) {
  const double ct = 1.0 - uniform01(rng) * (1.0 - cos_max);
  const double st = std::sqrt(std::max(0.0, 1.0 - ct * ct));
  const double phi = 2.0 * kPi * uniform01(rng);
  // Orthonormal frame around axis, from a coordinate axis far from it.
  Vec3 ref{1, 0, 0};
  if (std::abs(axis[0]) > 0.6) ref = {0, 1, 0};
  const Vec3 e1 = normalized(cross(axis, ref));
  const Vec3 e2 = cross(axis, e1);
  const double c = st * std::cos(phi), s = st * std::sin(phi);
  return normalized({ct * axis[0] + c * e1[0] + s * e2[0], ct * axis[1] + c * e1[1] + s * e2[1],
                     ct * axis[2] + c * e1[2] + s * e2[2]});
}

double box_volume(const ChainGrowthOptions& o) {
  return (o.box_max_m[0] - o.box_min_m[0]) * (o.box_max_m[1] - o.box_min_m[1]) *
         (o.box_max_m[2] - o.box_min_m[2]);
}

}  // namespace

void ChainGrowthOptions::validate() const {
  const std::string p = "chain_growth.";
  core::check(n_chains >= 1, p + "n_chains", n_chains, ">= 1");
  core::check(beads_per_chain >= 1, p + "beads_per_chain", beads_per_chain, ">= 1 (1 = unlinked beads)");
  core::check(std::isfinite(radius_m) && radius_m > 0.0, p + "radius_m", radius_m, "> 0 (m)");
  core::check_range(p + "gap_max_m", gap_max_m, 0.0, 2.0 * radius_m, true, true,
                    "the link gap may not exceed a bead diameter 2 * radius_m");
  core::check_range(p + "theta_max_deg", theta_max_deg, 0.0, 180.0);
  for (int a = 0; a < 3; ++a) {
    const double w = box_max_m[a] - box_min_m[a];
    if (!(std::isfinite(w) && w >= 2.0 * radius_m)) {
      std::ostringstream os;
      os << p << "box_max_m[" << a << "] - " << p << "box_min_m[" << a << "] = " << w
         << " m is invalid: the box must be at least a bead diameter 2 * radius_m = " << 2.0 * radius_m
         << " m wide along " << kAxis[a];
      throw ConfigError(os.str());
    }
  }
  core::check(max_tries_per_bead >= 1, p + "max_tries_per_bead", max_tries_per_bead, ">= 1");
  core::check(max_restarts_per_chain >= 0, p + "max_restarts_per_chain", max_restarts_per_chain, ">= 0");
  const double beads = static_cast<double>(n_chains) * beads_per_chain;
  core::check(beads <= 2.0e9, p + "n_chains * beads_per_chain", beads, "<= 2e9");
}

core::Json to_json(const ChainGrowthOptions& o) {
  core::Json j;
  j["n_chains"] = o.n_chains;
  j["beads_per_chain"] = o.beads_per_chain;
  j["radius_m"] = o.radius_m;
  j["gap_max_m"] = o.gap_max_m;
  j["theta_max_deg"] = o.theta_max_deg;
  j["box_min_m"] = o.box_min_m;
  j["box_max_m"] = o.box_max_m;
  j["seed"] = o.seed;
  j["max_tries_per_bead"] = o.max_tries_per_bead;
  j["max_restarts_per_chain"] = o.max_restarts_per_chain;
  return j;
}

ChainGrowthOptions chain_growth_from_json(const core::Json& j, const std::string& path) {
  ChainGrowthOptions o;
  core::JsonReader r(j, path);
  r.get("n_chains", o.n_chains);
  r.get("beads_per_chain", o.beads_per_chain);
  r.get("radius_m", o.radius_m);
  r.get("gap_max_m", o.gap_max_m);
  r.get("theta_max_deg", o.theta_max_deg);
  r.get("box_min_m", o.box_min_m);
  r.get("box_max_m", o.box_max_m);
  r.get("seed", o.seed);
  r.get("max_tries_per_bead", o.max_tries_per_bead);
  r.get("max_restarts_per_chain", o.max_restarts_per_chain);
  r.finish();
  return o;
}

std::vector<Vec3> ChainSample::positions() const {
  std::vector<Vec3> p(size());
  for (std::size_t i = 0; i < size(); ++i) p[i] = {x[i], y[i], z[i]};
  return p;
}

ChainSample grow_chains(const ChainGrowthOptions& o) {
  o.validate();
  const double r = o.radius_m, d = 2.0 * r;
  // Placed beads never come closer than d up to rounding; the tolerance only
  // absorbs the last bits of gap-free links (gap_max = 0).
  const double dmin = d * (1.0 - 1e-12);
  const double cos_max = std::cos(o.theta_max_deg * kPi / 180.0);
  const int n = o.beads_per_chain;
  Vec3 lo, hi;
  for (int a = 0; a < 3; ++a) {
    lo[a] = o.box_min_m[a] + r;
    hi[a] = o.box_max_m[a] - r;
  }
  auto inside = [&](const Vec3& p) {
    for (int a = 0; a < 3; ++a)
      if (p[a] < lo[a] || p[a] > hi[a]) return false;
    return true;
  };

  std::mt19937_64 rng(o.seed);
  Grid grid(o.box_min_m, o.box_max_m, d);
  std::vector<Vec3> pts;
  const std::size_t total = static_cast<std::size_t>(o.n_chains) * static_cast<std::size_t>(n);
  pts.reserve(total);
  std::int64_t restarts = 0;
  // A dead end (a walk into a wall or a pocket) is first undone a few beads
  // at a time, up to this many times per attempt, before the whole chain is
  // regrown elsewhere: long chains rarely survive 60 mm of wall-free walk.
  const int max_backtracks = 4 * n;

  for (int c = 0; c < o.n_chains; ++c) {
    const std::size_t start = pts.size();
    bool placed = false;
    for (int attempt = 0; attempt <= o.max_restarts_per_chain && !placed; ++attempt) {
      int backtracks = 0;
      bool failed = false;
      while (!failed && pts.size() - start < static_cast<std::size_t>(n)) {
        const std::size_t k = pts.size() - start;  // index in chain of the next bead
        Vec3 bond{0, 0, 1};
        if (k >= 2) {
          const Vec3 &a = pts[pts.size() - 2], &b = pts.back();
          bond = normalized({b[0] - a[0], b[1] - a[1], b[2] - a[2]});
        }
        bool ok = false;
        for (int t = 0; t < o.max_tries_per_bead && !ok; ++t) {
          Vec3 q;
          if (k == 0) {
            for (int a = 0; a < 3; ++a) q[a] = lo[a] + uniform01(rng) * (hi[a] - lo[a]);
          } else {
            // First bond: any direction; later bonds: within theta_max.
            const Vec3 dir = cap_direction(rng, bond, k == 1 ? -1.0 : cos_max);
            const double s = d + uniform01(rng) * o.gap_max_m;
            const Vec3& prev = pts.back();
            q = {prev[0] + s * dir[0], prev[1] + s * dir[1], prev[2] + s * dir[2]};
          }
          if (!inside(q) || grid.overlaps(q, pts, dmin)) continue;
          pts.push_back(q);
          grid.add(static_cast<int>(pts.size() - 1), q);
          ok = true;
        }
        if (ok) continue;
        // Dead end: undo 1, 2, 3 beads (growing with repeated failures), or
        // the whole chain once the backtracks are spent.
        std::size_t undo = pts.size() - start;
        if (k > 0 && backtracks < max_backtracks)
          undo = std::min(undo, static_cast<std::size_t>(1 + backtracks % 3));
        else
          failed = true;
        ++backtracks;
        for (std::size_t u = 0; u < undo; ++u) {
          grid.remove_last(static_cast<int>(pts.size() - 1), pts.back());
          pts.pop_back();
        }
      }
      if (failed) {
        while (pts.size() > start) {
          grid.remove_last(static_cast<int>(pts.size() - 1), pts.back());
          pts.pop_back();
        }
        ++restarts;
      } else {
        placed = true;
      }
    }
    if (!placed) {
      const double phi = static_cast<double>(pts.size()) * 4.0 / 3.0 * kPi * r * r * r / box_volume(o);
      std::ostringstream os;
      os << "chain_growth: could place only " << c << " of " << o.n_chains
         << " chains: enlarge the box (chain_growth.box_min_m/box_max_m) or lower the count "
            "(chain_growth.n_chains); chains of "
         << n << " beads reached packing fraction " << phi << " before chain " << c + 1 << " failed "
         << o.max_restarts_per_chain + 1 << " times";
      throw ConfigError(os.str());
    }
  }

  ChainSample out;
  out.beads_per_chain = n;
  out.radius_m = r;
  out.restarts = restarts;
  out.x.resize(total);
  out.y.resize(total);
  out.z.resize(total);
  out.chain_id.resize(total);
  out.index_in_chain.resize(total);
  for (std::size_t i = 0; i < total; ++i) {
    out.x[i] = pts[i][0];
    out.y[i] = pts[i][1];
    out.z[i] = pts[i][2];
    out.chain_id[i] = static_cast<int>(i / static_cast<std::size_t>(n));
    out.index_in_chain[i] = static_cast<int>(i % static_cast<std::size_t>(n));
  }
  out.packing_fraction = static_cast<double>(total) * 4.0 / 3.0 * kPi * r * r * r / box_volume(o);
  return out;
}

}  // namespace shearlab::dem
