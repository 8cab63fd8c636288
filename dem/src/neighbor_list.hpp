// The neighbour list: a cell grid over the domain, the half Verlet list
// (pairs i < j within r_i + r_j + skin, linked neighbours excluded) in CSR
// form, and the contact history of each entry (laws/friction.hpp), carried
// across rebuilds and across the re-sorts of the beads into cell order.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "bead_state.hpp"
#include "checkpoint.hpp"
#include "domain.hpp"
#include "laws/friction.hpp"

namespace shearlab::dem {

class NeighborList {
 public:
  using Hist = laws::ContactHistory;

  /// Sizes the cell grid for cutoff `cut` (2 r_max + skin) and n beads; a
  /// periodic axis must hold 3 cells at least (ConfigError otherwise).
  void setup(const Domain& d, double cut, std::int64_t n);

  /// Called by a re-sorting rebuild once the beads are in their new order
  /// (perm: new -> old index; inv: old -> new), so the other parts that hold
  /// per-bead data or bead indices follow.
  using Reorder =
      std::function<void(const std::vector<std::int32_t>& perm, const std::vector<std::int32_t>& inv)>;

  /// Builds the list from the beads' positions (re-sorting them into cell
  /// order first when `sort`), carrying the history of every touching pair;
  /// records the positions at the build. T threads.
  void rebuild(BeadState& b, const Domain& d, double skin, int T, bool sort, const Reorder& reorder);

  /// Number of entries that touch (carry history).
  std::size_t touching() const;

  void save(core::H5File& f, const std::string& g) const;
  void load(const CheckpointReader& r, std::int64_t n);

  // The list, read by the pair pass and the records.
  std::vector<std::int64_t> off;     ///< CSR offsets, n + 1
  std::vector<std::int32_t> j;       ///< partner of each entry (j > i in internal order)
  std::vector<Hist> hist;            ///< contact history of each entry
  std::vector<std::uint8_t> active;  ///< 1 while the entry touches (its history is live)
  std::vector<double> bx, by, bz;    ///< positions at the last build (the skin test)
  std::int64_t max_row = 0;          ///< the most entries of one bead

 private:
  int cell_at(double p, int axis) const;
  int cell_of(const BeadState& b, std::int64_t i, int axis) const;
  std::int64_t cell_index(const BeadState& b, std::int64_t i) const;
  void bin(const BeadState& b, int T);
  void choose_order(const BeadState& b, int T);
  /// The strides of the axis order, slowest first (order[0]) to fastest.
  void set_order(const int order[3]);

  double lo_[3] = {0, 0, 0}, csz_[3] = {1, 1, 1};
  int nc_[3] = {1, 1, 1};
  /// The cells' linear index is sum over axes of cell[a] * stride_[a]. On
  /// several threads the axis the beads span the most cells of varies
  /// slowest (choose_order; one thread keeps z-major), so the partners j > i
  /// of a bead lie within one slab across the shortest extent and the fewest
  /// beads are written by two threads (the anchor packing is 60 x 60 mm wide
  /// and 19 mm high).
  std::int64_t stride_[3] = {1, 1, 1};
  bool per_[3] = {false, false, false};
  std::vector<std::int32_t> cell_start_, cell_items_;
  // Kept across rebuilds so a rebuild reuses their memory instead of
  // allocating, page-faulting and zero-filling ~50 bytes per entry serially:
  // the list a rebuild reads the history from (the last list, or after a
  // re-sort its touching entries renamed), each thread's block of the new
  // list, and the binning's scratch.
  std::vector<std::int64_t> src_off_;
  std::vector<std::int32_t> src_j_;
  std::vector<Hist> src_h_;
  std::vector<std::uint8_t> src_active_;  ///< empty: every source entry touches
  std::vector<std::vector<std::int32_t>> tj_;
  std::vector<std::vector<Hist>> th_;
  std::vector<std::vector<std::uint8_t>> ta_;
  std::vector<std::int64_t> bin_cell_;
  std::vector<std::int32_t> bin_fill_;  ///< T x cells: counts, then next slots
};

}  // namespace shearlab::dem
