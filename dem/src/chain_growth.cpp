#include "shearlab/dem/chain_growth.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>

#include "shearlab/core/error.hpp"
#include "shearlab/core/memory.hpp"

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

namespace {

// Where the caller's keys differ: the direct shear scene sets these options
// from its own keys, and its user must be told which one to change.
std::string keys(const char* own, const char* direct_shear) {
  return std::string("chain_growth.") + own + " (" + direct_shear + " in a direct shear scene)";
}

// Growth bytes per bead: centres (24), the grid's next list (4), the sample
// (x, y, z, chain_id, index_in_chain: 32) and the positions handed on (24).
constexpr double kGrowthBytesPerBead = 84.0;

void check_memory(const ChainGrowthOptions& o, const std::string& p, core::Violations& v) {
  if (o.n_chains < 1 || o.beads_per_chain < 1) return;  // reported by the table
  const double beads = static_cast<double>(o.n_chains) * o.beads_per_chain;
  const double need = beads * (kGrowthBytesPerBead + std::max(0.0, o.simulation_bytes_per_bead));
  const double have = core::physical_memory_bytes();
  if (have > 0 && need > have) {
    std::ostringstream os;
    os << p << ".n_chains * " << p << ".beads_per_chain = " << static_cast<long long>(beads)
       << " beads need about " << core::format_bytes(need) << " (" << kGrowthBytesPerBead
       << " B per bead to grow, " << o.simulation_bytes_per_bead
       << " B to simulate), more than this machine's " << core::format_bytes(have) << ": lower "
       << keys("n_chains", "direct_shear.sample.chains") << " or beads_per_chain";
    v.add(os.str());
  }
}

}  // namespace

const core::Fields<ChainGrowthOptions>& chain_growth_fields() {
  static const core::Fields<ChainGrowthOptions> table = [] {
    using O = ChainGrowthOptions;
    using core::closed;
    core::Fields<O> f;
    f.add("n_chains", &O::n_chains, "", "Chains to grow").range(closed(1, 1e9));
    f.add("beads_per_chain", &O::beads_per_chain, "", "Beads per chain (1 = unlinked beads)")
        .range(closed(1, 100000));
    f.add("radius_m", &O::radius_m, "m", "Bead radius").range(core::open_closed(0, 1));
    f.add("gap_max_m", &O::gap_max_m, "m", "Largest extra separation of linked beads, <= 2 radius_m")
        .range(closed(0, 2));
    f.add("theta_max_deg", &O::theta_max_deg, "deg", "Largest bend angle between consecutive bonds")
        .range(closed(0, 180));
    // The bound of every DEM coordinate; a direct shear scene's growth box is
    // a column over its shear box, as tall as its bead count needs.
    const core::Range box = closed(-kMaxCoordinate_m, kMaxCoordinate_m)
                                .hint(
                                    "coordinates must lie within 1 km of the origin (a direct shear scene "
                                    "grows its beads in a column over the box, as tall as "
                                    "direct_shear.sample.chains and growth_packing need)");
    f.add("box_min_m", &O::box_min_m, "m", "Box corner").range(box);
    f.add("box_max_m", &O::box_max_m, "m", "Opposite box corner; every edge >= 2 radius_m").range(box);
    f.add("seed", &O::seed, "", "Seed of the random walk (std::mt19937_64)");
    f.add("max_tries_per_bead", &O::max_tries_per_bead, "", "Rejected candidates per bead before a backtrack")
        .range(closed(1, 1e6));
    f.add("max_restarts_per_chain", &O::max_restarts_per_chain, "", "Restarts of a chain before giving up")
        .range(closed(0, 1e6));
    f.add("max_candidates_per_bead", &O::max_candidates_per_bead, "",
          "Candidate positions per bead of the sample, on average, before giving up (bounds the time)")
        .range(closed(1, 1e9));
    f.add("simulation_bytes_per_bead", &O::simulation_bytes_per_bead, "B",
          "Memory the caller needs per bead after growth, counted in the memory check")
        .range(closed(0, 1e9));
    f.cross_check([](const O& o, const std::string& p, core::Violations& v) {
      if (o.gap_max_m <= 2 && std::isfinite(o.radius_m))
        v.check_range(p + ".gap_max_m", o.gap_max_m, 0.0, 2.0 * o.radius_m, true, true,
                      "the link gap may not exceed a bead diameter 2 * radius_m");
      for (int a = 0; a < 3; ++a) {
        const double w = o.box_max_m[a] - o.box_min_m[a];
        if (!(std::isfinite(w) && w >= 2.0 * o.radius_m)) {
          std::ostringstream os;
          os << p << ".box_max_m[" << a << "] - " << p << ".box_min_m[" << a << "] = " << w
             << " m is invalid: the box must be at least a bead diameter 2 * radius_m = " << 2.0 * o.radius_m
             << " m wide along " << kAxis[a];
          v.add(os.str());
        }
      }
      const double beads = static_cast<double>(o.n_chains) * o.beads_per_chain;
      v.check(beads <= 1e9, p + ".n_chains * " + p + ".beads_per_chain", beads,
              "<= 1e9 (the engine's limit)");
      check_memory(o, p, v);
    });
    return f;
  }();
  return table;
}

void ChainGrowthOptions::validate() const { chain_growth_fields().validate(*this, "chain_growth"); }

core::Json to_json(const ChainGrowthOptions& o) { return chain_growth_fields().to_json(o); }

ChainGrowthOptions chain_growth_from_json(const core::Json& j, const std::string& path) {
  ChainGrowthOptions o;
  chain_growth_fields().read(j, o, path);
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
  // Every candidate counts against one budget for the sample: a chain that
  // cannot fit (100000 beads in a 16 mm box) ends in bounded time, not after
  // restarts x backtracks x tries.
  const double budget = o.max_candidates_per_bead * static_cast<double>(total);
  double candidates = 0;
  auto give_up = [&](int chain) {
    std::ostringstream os;
    os << "chain_growth: gave up after " << candidates << " candidate positions ("
       << o.max_candidates_per_bead << " per bead of the sample, chain_growth.max_candidates_per_bead) with "
       << chain << " of " << o.n_chains << " chains of " << n
       << " beads placed: such chains do not fit the box "
       << "as random walks; lower " << keys("beads_per_chain", "direct_shear.sample.beads_per_chain")
       << " or enlarge the box";
    throw ConfigError(os.str());
  };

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
          if (candidates >= budget) give_up(c);
          ++candidates;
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
