// A batch of touching bead pairs for the pair pass, in structure-of-arrays
// form, so that the contact law runs over it in SIMD lanes.
//
// The pair pass fills a batch with the geometry, the relative motion and the
// history of the touching pairs of consecutive beads (gather), runs the law
// on all of them at once (compute: one `omp simd` loop, no branch per
// contact, since the laws are written with selects), and then adds the forces
// to the beads in the order one scalar loop would have taken them (scatter).
// The law reads only positions and velocities and writes only the forces and
// the history, so the result is the scalar loop's bit for bit.
//
// The law step is compiled three times (engine.cpp): for the baseline x86-64
// (SSE2, 2 lanes) and, chosen once at start-up where the CPU has them, AVX2
// (4 lanes) and AVX-512 (8). None contracts a * b + c into an FMA (dem/ is
// built with -ffp-contract=off), so all give the same bits.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "laws/friction.hpp"

namespace shearlab::dem {

// One per thread, each on its own cache lines (the counters change at every
// bead: sharing a line with another thread's batch would bounce it).
struct alignas(64) PairBatch {
  /// Per-contact input and output columns, in this order (named for the
  /// reader; the storage is one block).
  // clang-format off
  enum Col : int {
    kDx, kDy, kDz,                 ///< x_i - x_j (minimum image), m
    kRs,                           ///< r_i + r_j, m
    kRi, kRj,                      ///< the radii, m
    kVr0, kVr1, kVr2,              ///< v_i - v_j, m/s
    kSw0, kSw1, kSw2,              ///< r_i w_i + r_j w_j, m/s
    kWr0, kWr1, kWr2,              ///< w_i - w_j, rad/s (rolling resistance only)
    kSqm,                          ///< sqrt(m_i m_j / (m_i + m_j)), sqrt(kg)
    kRstar, kIr,                   ///< R* (m), reduced rolling inertia (kg m^2)
    kH0, kH1, kH2, kH3, kH4, kH5,  ///< history (laws::ContactHistory s, m), in and out
    kFc0, kFc1, kFc2,              ///< force on i, N (out)
    kTi0, kTi1, kTi2,              ///< torque on i, N m (out)
    kTj0, kTj1, kTj2,              ///< torque on j, N m (out)
    kCols
  };
  // clang-format on

  /// Entries a batch holds: enough to fill the SIMD lanes many times over,
  /// few enough for the columns to stay in the L1/L2 cache. A compile-time
  /// column stride, so that every column is one base register plus a constant
  /// (a stride known only at run time kept ~30 column pointers on the stack,
  /// reloaded at every store: up to 5 % of the step). A bead's row longer than the
  /// room left is split over batches (carry_in / carry_out below).
  static constexpr int kCap = 256;

  int n = 0;                        ///< contacts in the batch
  std::vector<double> data;         ///< kCols columns of kCap doubles
  std::vector<std::int64_t> entry;  ///< the neighbour-list entry of each contact
  std::vector<std::int32_t> other;  ///< its second bead j
  std::vector<std::int64_t> bead;   ///< the beads of the batch, in order
  std::vector<int> bead_end;        ///< one past each bead's last contact
  int beads = 0;
  /// A row split over batches: the first bead of this batch goes on with the
  /// sums `carry` of the previous one (carry_in), the last bead's row goes on
  /// in the next (carry_out), so its sums run in one sequence, as unsplit.
  bool carry_in = false, carry_out = false;
  double carry[6] = {0, 0, 0, 0, 0, 0};

  /// Allocates the columns. Called by the thread that fills the batch, so
  /// that they come from its own malloc arena.
  void allocate() {
    if (!data.empty()) return;
    data.assign(static_cast<std::size_t>(kCols) * kCap, 0.0);
    entry.assign(kCap, 0);
    other.assign(kCap, 0);
    bead.assign(kCap, 0);
    bead_end.assign(kCap, 0);
  }
  double* col(int c) { return data.data() + static_cast<std::ptrdiff_t>(c) * kCap; }
  const double* col(int c) const { return data.data() + static_cast<std::ptrdiff_t>(c) * kCap; }
  void clear() {
    n = beads = 0;
    carry_in = carry_out;
    carry_out = false;
  }
};

/// A batch's columns at its fixed stride, all from one base: cols[c][k] is
/// column c's entry k (the same addressing as PairBatch::col, without a
/// pointer per column to keep in a register or on the stack).
struct BatchCols {
  double* base;
  double* operator[](int c) const { return base + static_cast<std::ptrdiff_t>(c) * PairBatch::kCap; }
};

/// Contact k's history to and from the history columns hc[0..5]
/// (PairBatch::kH0..kH5): the gather, the law and the scatter move it the
/// same way. Without rolling resistance the law never touches the rolling
/// spring m, which stays at its initial zero, so only s moves (kRoll false:
/// three columns, not six).
template <bool kRoll, class Cols>
__attribute__((always_inline)) inline void store_history(Cols hc, int k, const laws::ContactHistory& h) {
  for (int q = 0; q < 3; ++q) {
    hc[q][k] = h.s[q];
    if constexpr (kRoll) hc[3 + q][k] = h.m[q];
  }
}
template <bool kRoll, class Cols>
__attribute__((always_inline)) inline void load_history(Cols hc, int k, laws::ContactHistory& h) {
  for (int q = 0; q < 3; ++q) {
    h.s[q] = hc[q][k];
    if constexpr (kRoll) h.m[q] = hc[3 + q][k];
  }
}

/// The law on contacts [0, n) of a batch: forces, torques and the new
/// history. kRoll: rolling resistance on. Forced inline into the two
/// instantiations of the pair pass's compute step (engine.cpp).
template <class Law, bool kRoll>
__attribute__((always_inline)) inline void pair_batch_law(const Law& lp, PairBatch& bt, double dth) {
  double* __restrict c[PairBatch::kCols];
  for (int k = 0; k < PairBatch::kCols; ++k) c[k] = bt.col(k);
  const double* __restrict dx = c[PairBatch::kDx];
  const double* __restrict dy = c[PairBatch::kDy];
  const double* __restrict dz = c[PairBatch::kDz];
  const double* __restrict rs = c[PairBatch::kRs];
  const double* __restrict ri = c[PairBatch::kRi];
  const double* __restrict rj = c[PairBatch::kRj];
  const double* __restrict vr0 = c[PairBatch::kVr0];
  const double* __restrict vr1 = c[PairBatch::kVr1];
  const double* __restrict vr2 = c[PairBatch::kVr2];
  const double* __restrict sw0 = c[PairBatch::kSw0];
  const double* __restrict sw1 = c[PairBatch::kSw1];
  const double* __restrict sw2 = c[PairBatch::kSw2];
  const double* __restrict wr0 = c[PairBatch::kWr0];
  const double* __restrict wr1 = c[PairBatch::kWr1];
  const double* __restrict wr2 = c[PairBatch::kWr2];
  const double* __restrict sqm = c[PairBatch::kSqm];
  const double* __restrict rst = c[PairBatch::kRstar];
  const double* __restrict irr = c[PairBatch::kIr];
  double* __restrict const* hc = c + PairBatch::kH0;
  double* __restrict f0 = c[PairBatch::kFc0];
  double* __restrict f1 = c[PairBatch::kFc1];
  double* __restrict f2 = c[PairBatch::kFc2];
  double* __restrict ti0 = c[PairBatch::kTi0];
  double* __restrict ti1 = c[PairBatch::kTi1];
  double* __restrict ti2 = c[PairBatch::kTi2];
  double* __restrict tj0 = c[PairBatch::kTj0];
  double* __restrict tj1 = c[PairBatch::kTj1];
  double* __restrict tj2 = c[PairBatch::kTj2];
  const int n = bt.n;
  const Law law = lp;  // a local copy: its constants stay in registers
#pragma GCC ivdep
  for (int k = 0; k < n; ++k) {
    const double r2 = dx[k] * dx[k] + dy[k] * dy[k] + dz[k] * dz[k];
    const double r = std::sqrt(r2), rinv = 1.0 / r;
    const double nn[3] = {dx[k] * rinv, dy[k] * rinv, dz[k] * rinv};
    const double vr[3] = {vr0[k], vr1[k], vr2[k]};
    const double sw[3] = {sw0[k], sw1[k], sw2[k]};
    double wr[3] = {0, 0, 0};
    if constexpr (kRoll) {
      wr[0] = wr0[k];
      wr[1] = wr1[k];
      wr[2] = wr2[k];
    }
    laws::ContactHistory h;
    load_history<kRoll>(hc, k, h);
    const laws::ContactForce o =
        law.template force<kRoll>(nn, rs[k] - r, vr, sw, wr, sqm[k], rst[k], irr[k], dth, h);
    store_history<kRoll>(hc, k, h);
    double Fc[3], q[3];
    laws::contact_force_and_lever(o, nn, Fc, q);
    f0[k] = Fc[0];
    f1[k] = Fc[1];
    f2[k] = Fc[2];
    ti0[k] = -ri[k] * q[0] + o.m[0];
    ti1[k] = -ri[k] * q[1] + o.m[1];
    ti2[k] = -ri[k] * q[2] + o.m[2];
    tj0[k] = -rj[k] * q[0] - o.m[0];
    tj1[k] = -rj[k] * q[1] - o.m[1];
    tj2[k] = -rj[k] * q[2] - o.m[2];
  }
}

}  // namespace shearlab::dem
