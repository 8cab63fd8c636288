// See neighbor_list.hpp.
#include "neighbor_list.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "shearlab/core/error.hpp"

namespace shearlab::dem {

void NeighborList::setup(const Domain& d, double cut, std::int64_t n) {
  double cs = cut;
  for (;;) {
    std::int64_t total = 1;
    for (int a = 0; a < 3; ++a) {
      nc_[a] = std::max(1, static_cast<int>(std::floor((d.hi[a] - d.lo[a]) / cs)));
      total *= nc_[a];
    }
    if (total <= std::max<std::int64_t>(64, 2 * n)) break;
    cs *= 1.25;  // keep the grid memory proportional to the beads
  }
  for (int a = 0; a < 3; ++a) {
    lo_[a] = d.lo[a];
    csz_[a] = d.hi[a] > d.lo[a] ? (d.hi[a] - d.lo[a]) / nc_[a] : 1.0;
    per_[a] = d.Lp[a] > 0;
    if (per_[a] && nc_[a] < 3)
      throw ConfigError(std::string("dem.domain: the periodic length along ") + (a == 0 ? "x" : "y") + " (" +
                        std::to_string(d.Lp[a]) + " m) must be at least 3 neighbour cutoffs (3 x " +
                        std::to_string(cut) + " m)");
  }
  // z, then y, then x, until the first re-sort chooses (choose_order).
  const int zyx[3] = {2, 1, 0};
  set_order(zyx);
  off.assign(static_cast<std::size_t>(n) + 1, 0);
}

void NeighborList::set_order(const int order[3]) {
  stride_[order[2]] = 1;
  stride_[order[1]] = nc_[order[2]];
  stride_[order[0]] = static_cast<std::int64_t>(nc_[order[2]]) * nc_[order[1]];
}

void NeighborList::choose_order(const BeadState& b, int T) {
  // From the beads' positions only, so a resumed run chooses the same. A
  // cell is monotone in its coordinate, so the cells spanned follow from
  // the extreme positions: one parallel min/max pass (exact in any order).
  const std::int64_t N = b.n;
  if (N == 0) return;
  const double* __restrict px = b.x.data();
  const double* __restrict py = b.y.data();
  const double* __restrict pz = b.z.data();
  double x0 = px[0], x1 = px[0], y0 = py[0], y1 = py[0], z0 = pz[0], z1 = pz[0];
#pragma omp parallel for num_threads(T) reduction(min : x0, y0, z0) reduction(max : x1, y1, z1)
  for (std::int64_t i = 0; i < N; ++i) {
    x0 = std::min(x0, px[i]);
    x1 = std::max(x1, px[i]);
    y0 = std::min(y0, py[i]);
    y1 = std::max(y1, py[i]);
    z0 = std::min(z0, pz[i]);
    z1 = std::max(z1, pz[i]);
  }
  const int span[3] = {cell_at(x1, 0) - cell_at(x0, 0), cell_at(y1, 1) - cell_at(y0, 1),
                       cell_at(z1, 2) - cell_at(z0, 2)};
  // Slowest first: the most cells spanned; ties keep z before y before x.
  int order[3] = {2, 1, 0};
  std::stable_sort(order, order + 3, [&](int p, int q) { return span[p] > span[q]; });
  set_order(order);
}

int NeighborList::cell_at(double p, int axis) const {
  const int c = static_cast<int>(std::floor((p - lo_[axis]) / csz_[axis]));
  return std::clamp(c, 0, nc_[axis] - 1);
}

int NeighborList::cell_of(const BeadState& b, std::int64_t i, int axis) const {
  return cell_at(axis == 0 ? b.x[i] : axis == 1 ? b.y[i] : b.z[i], axis);
}

std::int64_t NeighborList::cell_index(const BeadState& b, std::int64_t i) const {
  return cell_of(b, i, 0) * stride_[0] + cell_of(b, i, 1) * stride_[1] + cell_of(b, i, 2) * stride_[2];
}

void NeighborList::bin(const BeadState& b, int T) {
  // A stable counting sort by cell, on T threads: each thread counts the
  // cells of a contiguous block of beads, and within a cell the blocks are
  // placed in thread order, so the order is that of one thread.
  const std::int64_t N = b.n;
  const std::int64_t ncell = static_cast<std::int64_t>(nc_[0]) * nc_[1] * nc_[2];
  cell_start_.resize(ncell + 1);
  cell_items_.resize(N);
  auto& ci = bin_cell_;
  ci.resize(N);
  auto& fill = bin_fill_;  // T x ncell: each thread's count, then its next slot, per cell
  fill.assign(static_cast<std::size_t>(T) * ncell, 0);
#pragma omp parallel num_threads(T)
  {
    const int t = omp_get_thread_num();
    const std::int64_t i0 = N * t / T, i1 = N * (t + 1) / T;
    std::int32_t* mine = fill.data() + static_cast<std::size_t>(t) * ncell;
    for (std::int64_t i = i0; i < i1; ++i) {
      ci[i] = cell_index(b, i);
      ++mine[ci[i]];
    }
#pragma omp barrier
    // The cells' totals, then their starts (one pass over the cells), then
    // each thread's first slot in each cell.
#pragma omp for schedule(static)
    for (std::int64_t c = 0; c < ncell; ++c) {
      std::int32_t n = 0;
      for (int u = 0; u < T; ++u) n += fill[static_cast<std::size_t>(u) * ncell + c];
      cell_start_[c + 1] = n;
    }
#pragma omp single
    {
      cell_start_[0] = 0;
      for (std::int64_t c = 0; c < ncell; ++c) cell_start_[c + 1] += cell_start_[c];
    }
#pragma omp for schedule(static)
    for (std::int64_t c = 0; c < ncell; ++c) {
      std::int32_t at = cell_start_[c];
      for (int u = 0; u < T; ++u) {
        std::int32_t& f = fill[static_cast<std::size_t>(u) * ncell + c];
        const std::int32_t n = f;
        f = at;
        at += n;
      }
    }
    for (std::int64_t i = i0; i < i1; ++i) cell_items_[mine[ci[i]]++] = static_cast<std::int32_t>(i);
  }
}

void NeighborList::rebuild(BeadState& b, const Domain& d, double skin, int T, bool sort,
                           const Reorder& reorder) {
  const std::int64_t N = b.n;
  // The history of touching pairs is carried across the rebuild from a
  // source list in CSR form, sorted by (i, j): without a re-sort that is the
  // old list itself (no copy); after a re-sort, its touching entries renamed
  // to the new order and sorted.
  auto& src_off = src_off_;
  auto& src_j = src_j_;
  auto& src_h = src_h_;
  auto& src_active = src_active_;
  if (sort) {
    struct Entry {
      std::int32_t a, b;
      Hist h;
    };
    std::vector<Entry> old;
    {
      // collected per thread over contiguous blocks, then joined in order
      const std::int64_t nl = static_cast<std::int64_t>(off.size()) - 1;
      std::vector<std::vector<Entry>> part(T);
#pragma omp parallel num_threads(T)
      {
        auto& mine = part[omp_get_thread_num()];
#pragma omp for schedule(static)
        for (std::int64_t i = 0; i < nl; ++i)
          for (std::int64_t k = off[i]; k < off[i + 1]; ++k)
            if (active[k]) mine.push_back({static_cast<std::int32_t>(i), j[k], hist[k]});
      }
      std::size_t total = 0;
      for (const auto& p : part) total += p.size();
      old.reserve(total);
      for (const auto& p : part) old.insert(old.end(), p.begin(), p.end());
    }
    // One thread has no split to thin: it keeps z-major, which ran 2-3 %
    // faster on one thread (docs/dem.md, "The gather's own split, and the
    // cells' axis order").
    if (T > 1) choose_order(b, T);
    bin(b, T);  // cell_items_ is a stable counting sort by cell: the new order
    const std::vector<std::int32_t> perm = cell_items_;
    std::vector<std::int32_t> inv(N, 0);
    for (std::int64_t k = 0; k < N; ++k) inv[perm[k]] = static_cast<std::int32_t>(k);
    b.permute(perm, inv);
    reorder(perm, inv);
    for (auto& e : old) {
      e.a = inv[e.a];
      e.b = inv[e.b];
      if (e.a > e.b) {
        std::swap(e.a, e.b);
        for (int c = 0; c < 3; ++c) {  // both are antisymmetric in the pair
          e.h.s[c] = -e.h.s[c];
          e.h.m[c] = -e.h.m[c];
        }
      }
    }
    std::sort(old.begin(), old.end(),
              [](const Entry& p, const Entry& q) { return p.a != q.a ? p.a < q.a : p.b < q.b; });
    src_off.assign(N + 1, 0);
    for (const auto& e : old) ++src_off[e.a + 1];
    for (std::int64_t i = 0; i < N; ++i) src_off[i + 1] += src_off[i];
    src_j.resize(old.size());
    src_h.resize(old.size());
    for (std::size_t k = 0; k < old.size(); ++k) {
      src_j[k] = old[k].b;
      src_h[k] = old[k].h;
    }
    src_active.clear();
  } else if (static_cast<std::int64_t>(off.size()) == N + 1 && !j.empty()) {
    // The last list becomes the source; the new list is written into the
    // buffers of the one before it.
    src_off.swap(off);
    src_j.swap(j);
    src_h.swap(hist);
    src_active.swap(active);
  } else {
    src_off.assign(N + 1, 0);  // the first build: nothing to carry
    src_j.clear();
    src_h.clear();
    src_active.clear();
  }
  bin(b, T);

  const double* x = b.x.data();
  const double* y = b.y.data();
  const double* z = b.z.data();
  const double* rad = b.rad.data();
  auto& tj = tj_;
  auto& th = th_;
  auto& ta = ta_;
  tj.resize(T);
  th.resize(T);
  ta.resize(T);
  for (int t = 0; t < T; ++t) {
    tj[t].clear();
    th[t].clear();
    ta[t].clear();
  }
  std::vector<std::int64_t> first_i(T + 1, N);  // the first bead of each thread's block
  std::vector<std::int64_t> row_maxes(T, 0);
  off.assign(N + 1, 0);
  bx.resize(N);
  by.resize(N);
  bz.resize(N);
#pragma omp parallel num_threads(T)
  {
    const int t = omp_get_thread_num();
    std::vector<std::int32_t> cand;
#pragma omp for schedule(static)
    for (std::int64_t i = 0; i < N; ++i) {
      if (first_i[t] == N) first_i[t] = i;
      cand.clear();
      const int c0 = cell_of(b, i, 0), c1 = cell_of(b, i, 1), c2 = cell_of(b, i, 2);
      const bool fixed_i = b.imass[i] == 0;
      for (int dz = -1; dz <= 1; ++dz) {
        const int k2 = c2 + dz;
        if (k2 < 0 || k2 >= nc_[2]) continue;
        for (int dy = -1; dy <= 1; ++dy) {
          int k1 = c1 + dy;
          if (per_[1])
            k1 = (k1 + nc_[1]) % nc_[1];
          else if (k1 < 0 || k1 >= nc_[1])
            continue;
          for (int dx = -1; dx <= 1; ++dx) {
            int k0 = c0 + dx;
            if (per_[0])
              k0 = (k0 + nc_[0]) % nc_[0];
            else if (k0 < 0 || k0 >= nc_[0])
              continue;
            const std::int64_t cell = k0 * stride_[0] + k1 * stride_[1] + k2 * stride_[2];
            for (std::int32_t q = cell_start_[cell]; q < cell_start_[cell + 1]; ++q) {
              const std::int32_t jj = cell_items_[q];
              if (jj <= i || jj == b.lprev[i] || jj == b.lnext[i]) continue;
              // Two fixed beads never move each other: a rough base of
              // fixed beads costs no pair work of its own.
              if (fixed_i && b.imass[jj] == 0) continue;
              double ddx = x[i] - x[jj], ddy = y[i] - y[jj], ddz = z[i] - z[jj];
              if (d.periodic) d.min_image(ddx, ddy);
              const double rc = rad[i] + rad[jj] + skin;
              if (ddx * ddx + ddy * ddy + ddz * ddz < rc * rc) cand.push_back(jj);
            }
          }
        }
      }
      std::sort(cand.begin(), cand.end());
      off[i + 1] = static_cast<std::int64_t>(cand.size());
      std::int64_t e = src_off[i];
      const std::int64_t e_end = src_off[i + 1];
      for (const auto jj : cand) {
        while (e < e_end && src_j[e] < jj) ++e;
        tj[t].push_back(jj);
        if (e < e_end && src_j[e] == jj && (src_active.empty() || src_active[e])) {
          th[t].push_back(src_h[e]);
          ta[t].push_back(1);
        } else {
          th[t].push_back(Hist{});
          ta[t].push_back(0);
        }
      }
    }
    // The list in bead order: each thread holds a contiguous, ordered block
    // of beads (static schedule), turns its rows' counts into offsets from
    // the blocks before it, and copies its block to its place (the loop's
    // end was a barrier: every block is complete).
    std::int64_t at = 0, row_max = 0;
    for (int u = 0; u < t; ++u) at += static_cast<std::int64_t>(tj[u].size());
    // A thread's block ends where the next one's begins (first_i[T] = N; a
    // thread without beads has first_i = N).
    for (std::int64_t i = first_i[t], run = at; i < first_i[t + 1]; ++i) {
      row_max = std::max(row_max, off[i + 1]);
      run += off[i + 1];
      off[i + 1] = run;
    }
    row_maxes[t] = row_max;
#pragma omp barrier
#pragma omp single
    {
      max_row = *std::max_element(row_maxes.begin(), row_maxes.end());
      j.resize(static_cast<std::size_t>(off[N]));
      hist.resize(static_cast<std::size_t>(off[N]));
      active.resize(static_cast<std::size_t>(off[N]));
    }
    if (!tj[t].empty()) {
      std::copy(tj[t].begin(), tj[t].end(), j.begin() + at);
      std::copy(th[t].begin(), th[t].end(), hist.begin() + at);
      std::copy(ta[t].begin(), ta[t].end(), active.begin() + at);
    }
#pragma omp for schedule(static) nowait
    for (std::int64_t i = 0; i < N; ++i) {
      bx[i] = x[i];
      by[i] = y[i];
      bz[i] = z[i];
    }
  }
}

std::size_t NeighborList::touching() const {
  std::size_t n = 0;
  for (auto a : active) n += a;
  return n;
}

void NeighborList::save(core::H5File& f, const std::string& g) const {
  f.write(g + "/neighbors/offsets", off);
  f.write(g + "/neighbors/j", j);
  f.write(g + "/neighbors/active", active);
  f.write(g + "/neighbors/history", flatten(hist));
  f.write(g + "/neighbors/x_at_build_m", bx);
  f.write(g + "/neighbors/y_at_build_m", by);
  f.write(g + "/neighbors/z_at_build_m", bz);
}

void NeighborList::load(const CheckpointReader& r, std::int64_t n) {
  off = r.read<std::int64_t>("neighbors/offsets", n + 1);
  max_row = 0;
  for (std::int64_t i = 0; i < n; ++i) max_row = std::max(max_row, off[i + 1] - off[i]);
  const std::int64_t pairs = off.back();
  j = r.read<std::int32_t>("neighbors/j", pairs);
  active = r.read<std::uint8_t>("neighbors/active", pairs);
  hist = unflatten(r.read<double>("neighbors/history", pairs * 6));
  bx = r.read<double>("neighbors/x_at_build_m", n);
  by = r.read<double>("neighbors/y_at_build_m", n);
  bz = r.read<double>("neighbors/z_at_build_m", n);
}

}  // namespace shearlab::dem
