// A uniform cell grid for neighbour search among discs (packing, rendering).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

namespace shearlab::synth::detail {

struct Domain {
  double x0, x1, y0, y1;  // extended placement rectangle (px)
  double area() const { return (x1 - x0) * (y1 - y0); }
};

// A uniform cell grid over the domain for neighbour search among discs.
class CellGrid {
 public:
  CellGrid(const Domain& d, double cell) : d_(d), cell_(cell) {
    nx_ = std::max(1, static_cast<int>(std::ceil((d.x1 - d.x0) / cell)));
    ny_ = std::max(1, static_cast<int>(std::ceil((d.y1 - d.y0) / cell)));
  }
  void build(const std::vector<double>& x, const std::vector<double>& y) {
    start_.assign(static_cast<std::size_t>(nx_) * ny_ + 1, 0);
    cell_of_.resize(x.size());
    for (std::size_t i = 0; i < x.size(); ++i) {
      cell_of_[i] = cell_index(x[i], y[i]);
      ++start_[cell_of_[i] + 1];
    }
    for (std::size_t c = 1; c < start_.size(); ++c) start_[c] += start_[c - 1];
    items_.resize(x.size());
    std::vector<std::size_t> fill(start_.begin(), start_.end() - 1);
    for (std::size_t i = 0; i < x.size(); ++i) items_[fill[cell_of_[i]]++] = i;
  }
  int cx(double x) const { return std::clamp(static_cast<int>(std::floor((x - d_.x0) / cell_)), 0, nx_ - 1); }
  int cy(double y) const { return std::clamp(static_cast<int>(std::floor((y - d_.y0) / cell_)), 0, ny_ - 1); }
  std::size_t cell_index(double x, double y) const {
    return static_cast<std::size_t>(cy(y)) * nx_ + static_cast<std::size_t>(cx(x));
  }
  // Calls fn(j) for every item in the 3x3 cells around (x, y).
  template <class Fn>
  void for_neighbours(double x, double y, Fn&& fn) const {
    int ix = cx(x), iy = cy(y);
    for (int a = std::max(0, iy - 1); a <= std::min(ny_ - 1, iy + 1); ++a)
      for (int b = std::max(0, ix - 1); b <= std::min(nx_ - 1, ix + 1); ++b) {
        std::size_t c = static_cast<std::size_t>(a) * nx_ + b;
        for (std::size_t k = start_[c]; k < start_[c + 1]; ++k) fn(items_[k]);
      }
  }

 private:
  Domain d_;
  double cell_;
  int nx_ = 1, ny_ = 1;
  std::vector<std::size_t> start_, cell_of_, items_;
};

}  // namespace shearlab::synth::detail

namespace shearlab::synth::detail {

// A cell grid on a periodic rectangle (the bead packing is built periodic so
// that no wall layer makes the density uneven). Cells are at least `cell`
// wide; with 3 or more cells per axis the 3x3 neighbourhood has no repeats.
class PeriodicGrid {
 public:
  PeriodicGrid(const Domain& d, double cell) : d_(d) {
    lx_ = d.x1 - d.x0;
    ly_ = d.y1 - d.y0;
    nx_ = std::max(1, static_cast<int>(std::floor(lx_ / cell)));
    ny_ = std::max(1, static_cast<int>(std::floor(ly_ / cell)));
  }
  bool usable() const { return nx_ >= 3 && ny_ >= 3; }
  double lx() const { return lx_; }
  double ly() const { return ly_; }
  // Wraps a position into the domain.
  void wrap(double& x, double& y) const {
    x = d_.x0 + std::fmod(std::fmod(x - d_.x0, lx_) + lx_, lx_);
    y = d_.y0 + std::fmod(std::fmod(y - d_.y0, ly_) + ly_, ly_);
  }
  // Minimum-image separation.
  // Inputs are differences of wrapped positions (|d| < 2 L), so one
  // comparison per side suffices and avoids a costly round().
  void min_image(double& dx, double& dy) const {
    if (dx > 0.5 * lx_)
      dx -= lx_;
    else if (dx < -0.5 * lx_)
      dx += lx_;
    if (dy > 0.5 * ly_)
      dy -= ly_;
    else if (dy < -0.5 * ly_)
      dy += ly_;
  }
  void build(const std::vector<double>& x, const std::vector<double>& y) {
    start_.assign(static_cast<std::size_t>(nx_) * ny_ + 1, 0);
    cell_of_.resize(x.size());
    for (std::size_t i = 0; i < x.size(); ++i) {
      cell_of_[i] = static_cast<std::size_t>(cy(y[i])) * nx_ + cx(x[i]);
      ++start_[cell_of_[i] + 1];
    }
    for (std::size_t c = 1; c < start_.size(); ++c) start_[c] += start_[c - 1];
    items_.resize(x.size());
    std::vector<std::size_t> fill(start_.begin(), start_.end() - 1);
    for (std::size_t i = 0; i < x.size(); ++i) items_[fill[cell_of_[i]]++] = i;
  }
  template <class Fn>
  void for_neighbours(double x, double y, Fn&& fn) const {
    int ix = cx(x), iy = cy(y);
    for (int a = -1; a <= 1; ++a)
      for (int b = -1; b <= 1; ++b) {
        int r = (iy + a + ny_) % ny_, c = (ix + b + nx_) % nx_;
        std::size_t cell = static_cast<std::size_t>(r) * nx_ + c;
        for (std::size_t k = start_[cell]; k < start_[cell + 1]; ++k) fn(items_[k]);
      }
  }

 private:
  int cx(double x) const {
    return std::clamp(static_cast<int>(std::floor((x - d_.x0) / lx_ * nx_)), 0, nx_ - 1);
  }
  int cy(double y) const {
    return std::clamp(static_cast<int>(std::floor((y - d_.y0) / ly_ * ny_)), 0, ny_ - 1);
  }
  Domain d_;
  double lx_, ly_;
  int nx_ = 1, ny_ = 1;
  std::vector<std::size_t> start_, cell_of_, items_;
};

}  // namespace shearlab::synth::detail
