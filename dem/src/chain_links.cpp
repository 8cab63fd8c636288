// See chain_links.hpp.
#include "chain_links.hpp"

#include <algorithm>
#include <numeric>

#include "shearlab/core/error.hpp"

namespace shearlab::dem {

void ChainLinks::setup(const Scene& sc, BeadState& s, const Domain& d) {
  const std::int64_t N = s.n;
  std::vector<std::vector<std::int64_t>> lists = sc.chains.lists;
  if (sc.chains.chain_length >= 2) {
    if (N % sc.chains.chain_length != 0)
      throw ConfigError("dem.chains.chain_length = " + std::to_string(sc.chains.chain_length) +
                        " does not divide the number of beads (" + std::to_string(N) +
                        "): use a divisor or explicit dem.chains.lists");
    for (std::int64_t c = 0; c < N / sc.chains.chain_length; ++c) {
      std::vector<std::int64_t> l;
      for (int k = 0; k < sc.chains.chain_length; ++k) l.push_back(c * sc.chains.chain_length + k);
      lists.push_back(l);
    }
  }
  const double tol = sc.particles.overlap_tolerance_m;
  for (std::size_t c = 0; c < lists.size(); ++c) {
    const auto& l = lists[c];
    for (std::size_t k = 0; k < l.size(); ++k) {
      const std::int64_t q = l[k];
      const std::string where = "dem.chains: bead " + std::to_string(q) + " (chain " + std::to_string(c) +
                                ", position " + std::to_string(k) + ")";
      if (q < 0 || q >= N)
        throw ConfigError(where + " does not exist: bead indices must be in [0, " + std::to_string(N) + ")");
      if (s.chain[q] >= 0)
        throw ConfigError(where + " is already in chain " + std::to_string(s.chain[q]) +
                          ": a bead belongs to one chain at most");
      s.chain[q] = static_cast<std::int32_t>(c);
      s.cidx[q] = static_cast<std::int32_t>(k);
      if (k > 0) {
        const std::int64_t p = l[k - 1];
        double dx = s.x[q] - s.x[p], dy = s.y[q] - s.y[p], dz = s.z[q] - s.z[p];
        d.min_image(dx, dy);
        const double dist = std::sqrt(dx * dx + dy * dy + dz * dz);
        const double rs = s.rad[p] + s.rad[q];
        if (dist > rs + law.gap + tol)
          throw InputError("dem.chains: beads " + std::to_string(p) + " and " + std::to_string(q) +
                           " are consecutive in chain " + std::to_string(c) + " but " + std::to_string(dist) +
                           " m apart, more than r_a + r_b + gap_max = " + std::to_string(rs + law.gap) +
                           " m: links join only neighbouring beads");
        s.lprev[q] = static_cast<std::int32_t>(p);
        s.lnext[p] = static_cast<std::int32_t>(q);
        a.push_back(static_cast<std::int32_t>(p));
        b.push_back(static_cast<std::int32_t>(q));
      }
      if (k >= 2) {
        ba.push_back(static_cast<std::int32_t>(l[k - 2]));
        bb.push_back(static_cast<std::int32_t>(l[k - 1]));
        bc.push_back(static_cast<std::int32_t>(q));
      }
    }
  }
  reduced_masses(s);
  chains = lists.size();
}

void ChainLinks::reduced_masses(const BeadState& s) {
  sqrt_meff.resize(a.size());
  for (std::size_t l = 0; l < a.size(); ++l) {
    const auto p = a[l], q = b[l];
    sqrt_meff[l] = std::sqrt(s.mass[p] * s.mass[q] / (s.mass[p] + s.mass[q]));
  }
  bend_c.resize(ba.size());
  for (std::size_t k = 0; k < ba.size(); ++k) {
    const double l = 0.5 * (s.rad[ba[k]] + s.rad[bc[k]]) + s.rad[bb[k]];
    bend_c[k] = law.bend_dashpot(s.mass[bb[k]], l);
  }
}

BendStatistics ChainLinks::bend_statistics(const BeadState& s, const Domain& d) const {
  constexpr double kDeg = 180.0 / 3.14159265358979323846;
  BendStatistics st;
  st.bends = ba.size();
  if (ba.empty()) return st;
  const double lim = law.theta_max * kDeg;
  std::size_t over = 0, over2 = 0;
  for (std::size_t k = 0; k < ba.size(); ++k) {
    const double deg = angle(s, d, k) * kDeg;
    over += deg > lim;
    over2 += deg > lim + 2.0;
    st.max_deg = std::max(st.max_deg, deg);
  }
  st.fraction_beyond = static_cast<double>(over) / static_cast<double>(ba.size());
  st.fraction_beyond_2deg = static_cast<double>(over2) / static_cast<double>(ba.size());
  return st;
}

void ChainLinks::order() {
  std::vector<std::int32_t> perm(a.size());
  std::iota(perm.begin(), perm.end(), 0);
  std::sort(perm.begin(), perm.end(),
            [&](std::int32_t p, std::int32_t q) { return a[p] != a[q] ? a[p] < a[q] : b[p] < b[q]; });
  permute(a, perm);
  permute(b, perm);
  permute(sqrt_meff, perm);
  perm.resize(ba.size());
  std::iota(perm.begin(), perm.end(), 0);
  std::sort(perm.begin(), perm.end(),
            [&](std::int32_t p, std::int32_t q) { return bb[p] != bb[q] ? bb[p] < bb[q] : ba[p] < ba[q]; });
  permute(ba, perm);
  permute(bb, perm);
  permute(bc, perm);
  permute(bend_c, perm);
}

}  // namespace shearlab::dem
