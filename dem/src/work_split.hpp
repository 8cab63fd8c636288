// WorkSplit: the beads of a step shared among the threads as contiguous
// ranges of about equal work, instead of equal counts, and the beads each
// thread's force buffer can receive forces for.
//
// Beads are sorted by cell, so a static split by count gave one thread the
// dense, walled bottom of the anchor scene's packing and the other its
// looser top: one thread waited 11 % of the step at the barrier (docs/dem.md,
// "The threads' shares of a step").
//
// The work of a bead is counted from what is fixed between two rebuilds
// (its neighbour row, its walls within reach, the links and bends it
// leads), never from what changes every step (touching pairs): the split is
// then the same when a checkpoint is resumed, and a resumed run continues
// bit for bit.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include "chain_links.hpp"
#include "neighbor_list.hpp"
#include "wall_set.hpp"

namespace shearlab::dem {

struct WorkSplit {
  /// Relative cost of each item of a bead's work before the step's barrier
  /// (one neighbour entry = 1), from `perf` shares of the passes divided by
  /// their item counts: the anchor scene's dense phase (pair pass 72 %,
  /// walls 8 %) and the full-size N = 10 sample's shear stage (pair 61 %,
  /// links and bends 12 %, walls 5 %). Most links are slack and half the
  /// bends free: both cost less than a neighbour entry, of which a share
  /// touches and runs the law.
  static constexpr double kBead = 0.3;   ///< per bead: its row's set-up
  static constexpr double kEntry = 1.0;  ///< per neighbour entry
  static constexpr double kWall = 1.5;   ///< per wall within reach
  static constexpr double kLink = 0.3;   ///< per link the bead leads (links sorted by first bead)
  static constexpr double kBend = 0.6;   ///< per bend it is the middle of (bends sorted by middle bead)

  /// Relative cost of gathering a bead's force from one more thread's buffer
  /// (a bead read from its own buffer only = 1). A bead that another thread
  /// also wrote (a partner across the split) is read from two buffers, one of
  /// them in the other core's cache, and zeroed there: the anchor scene's
  /// dense phase on 2 threads measured 43 ns for such a bead against 9.6 ns
  /// for one read locally (docs/dem.md, "The gather's own split").
  static constexpr double kGatherShared = 3.5;

  /// T + 1: thread t computes the pairs, walls and links of beads
  /// [bead[t], bead[t + 1]).
  std::vector<std::int64_t> bead;
  /// T + 1: thread t gathers, kicks and drifts beads [gather[t], gather[t + 1]).
  /// The gather sums every buffer in thread order whichever thread reads it,
  /// so this split changes no bit; it is its own because the beads written
  /// by two threads cost more to gather than the rest.
  std::vector<std::int64_t> gather;
  std::vector<std::int64_t> link;  ///< T + 1: thread t's links
  std::vector<std::int64_t> bend;  ///< T + 1: thread t's bends
  /// T each: thread t adds forces to beads [write_lo[t], write_hi[t]) only
  /// (its beads, their partners j > i, its links' and bends' beads). The
  /// gather reads a thread's buffer there only: the rest of it stays zero,
  /// and on 2 threads the other core's lines are not read for nothing.
  std::vector<std::int64_t> write_lo, write_hi;

  /// Splits the N beads among T threads. With one thread the split is the
  /// whole range: the loops of a single thread are unchanged.
  void balance(int T, std::int64_t N, const NeighborList& nl, const WallSet& ws, const ChainLinks& cl) {
    const bool bends = cl.law.k_theta > 0;
    bead.assign(static_cast<std::size_t>(T) + 1, N);
    bead[0] = 0;
    if (T > 1 && N > 0) {
      // Cumulative cost, cut where it crosses t / T of the total.
      const auto& row = nl.off;
      const auto& reach = ws.reach_off;
      const bool walls = static_cast<std::int64_t>(reach.size()) == N + 1;
      std::vector<double> cum(static_cast<std::size_t>(N) + 1, 0.0);
      for (std::int64_t i = 0; i < N; ++i)
        cum[i + 1] = cum[i] + kBead + kEntry * static_cast<double>(row[i + 1] - row[i]) +
                     (walls ? kWall * static_cast<double>(reach[i + 1] - reach[i]) : 0.0);
      add_counts(cum, cl.a, kLink);
      if (bends) add_counts(cum, cl.bb, kBend);
      const double total = cum[N];
      for (int t = 1; t < T; ++t) {
        const double want = total * t / T;
        bead[t] = std::lower_bound(cum.begin(), cum.end(), want) - cum.begin();
        bead[t] = std::clamp<std::int64_t>(bead[t], bead[t - 1], N);
      }
    }
    link = ranges_of(cl.a, T);
    bend = bends ? ranges_of(cl.bb, T) : std::vector<std::int64_t>(static_cast<std::size_t>(T) + 1, 0);
    write_lo.assign(static_cast<std::size_t>(T), N);
    write_hi.assign(static_cast<std::size_t>(T), 0);
    if (T == 1) {  // one buffer: the whole range, without scanning the list
      write_lo[0] = 0;
      write_hi[0] = N;
      gather = bead;
      return;
    }
    for (int t = 0; t < T; ++t) {
      std::int64_t lo = N, hi = 0;
      const auto cover = [&](std::int64_t q) {
        lo = std::min(lo, q);
        hi = std::max(hi, q + 1);
      };
      if (bead[t] < bead[t + 1]) {
        cover(bead[t]);
        cover(bead[t + 1] - 1);
      }
      for (std::int64_t k = nl.off[bead[t]]; k < nl.off[bead[t + 1]]; ++k) cover(nl.j[k]);
      for (std::int64_t l = link[t]; l < link[t + 1]; ++l) {
        cover(cl.a[l]);
        cover(cl.b[l]);
      }
      for (std::int64_t k = bend[t]; k < bend[t + 1]; ++k) {
        cover(cl.ba[k]);
        cover(cl.bb[k]);
        cover(cl.bc[k]);
      }
      write_lo[t] = std::min(lo, hi);
      write_hi[t] = hi;
    }
    balance_gather(T, N);
  }

 private:
  /// The gather's split: equal cost, where a bead costs 1 plus kGatherShared
  /// for each buffer beyond the first whose window holds it.
  void balance_gather(int T, std::int64_t N) {
    std::vector<double> per(static_cast<std::size_t>(N) + 1, 0.0);  // windows opening minus closing at i
    for (int t = 0; t < T; ++t)
      if (write_lo[t] < write_hi[t]) {
        per[write_lo[t]] += 1;
        per[write_hi[t]] -= 1;
      }
    std::vector<double> cum(static_cast<std::size_t>(N) + 1, 0.0);
    double open = 0;
    for (std::int64_t i = 0; i < N; ++i) {
      open += per[i];
      cum[i + 1] = cum[i] + 1.0 + kGatherShared * std::max(0.0, open - 1.0);
    }
    gather.assign(static_cast<std::size_t>(T) + 1, N);
    gather[0] = 0;
    for (int t = 1; t < T; ++t) {
      const double want = cum[N] * t / T;
      gather[t] = std::lower_bound(cum.begin(), cum.end(), want) - cum.begin();
      gather[t] = std::clamp<std::int64_t>(gather[t], gather[t - 1], N);
    }
  }
  /// Adds w per item to the cumulative cost of the bead it belongs to.
  static void add_counts(std::vector<double>& cum, const std::vector<std::int32_t>& owner, double w) {
    if (owner.empty()) return;
    const std::int64_t N = static_cast<std::int64_t>(cum.size()) - 1;
    std::vector<double> per(static_cast<std::size_t>(N), 0.0);
    for (const auto q : owner) per[q] += w;
    double run = 0;
    for (std::int64_t i = 0; i < N; ++i) {
      run += per[i];
      cum[i + 1] += run;
    }
  }
  /// Each thread's items: those whose bead is in its range. Items not sorted
  /// by bead (never, after ChainLinks::order()) are split by count.
  std::vector<std::int64_t> ranges_of(const std::vector<std::int32_t>& owner, int T) const {
    const auto n = static_cast<std::int64_t>(owner.size());
    std::vector<std::int64_t> r(static_cast<std::size_t>(T) + 1, n);
    r[0] = 0;
    const bool sorted = std::is_sorted(owner.begin(), owner.end());
    for (int t = 1; t < T; ++t)
      r[t] = sorted ? std::lower_bound(owner.begin(), owner.end(), bead[t]) - owner.begin() : n * t / T;
    return r;
  }
};

}  // namespace shearlab::dem
