// Value types that travel between modules.
//
// A VectorField is a displacement (or velocity) field sampled on a regular,
// rectilinear grid, whether PIV measured it or DEM produced it, so strain
// takes either. Image axes throughout: x = column to the right, y = row
// downward; positions are in the field's length unit (px for PIV before
// calibration). Storage is row-major: index(i_row, j_col) = i * nx + j.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace shearlab::core {

/// A single-channel floating-point image (grey levels as read, no rescaling).
struct ImageF {
  int width = 0;
  int height = 0;
  std::vector<float> data;  ///< row-major, height * width

  ImageF() = default;
  ImageF(int w, int h, float fill = 0.0f)
      : width(w), height(h), data(static_cast<std::size_t>(w) * h, fill) {}
  float& at(int row, int col) { return data[static_cast<std::size_t>(row) * width + col]; }
  float at(int row, int col) const { return data[static_cast<std::size_t>(row) * width + col]; }
  bool empty() const { return data.empty(); }
};

/// 2-D vector field on a regular grid.
struct VectorField {
  std::vector<double> x;  ///< nx column positions, strictly increasing
  std::vector<double> y;  ///< ny row positions, strictly increasing
  std::vector<double> u;  ///< ny*nx, x component (to the right)
  std::vector<double> v;  ///< ny*nx, y component (downward in image axes)
  /// 1 where the vector was measured and passed validation; 0 where it was
  /// rejected (and possibly replaced) or not measured (masked).
  std::vector<std::uint8_t> valid;
  /// Optional named per-node channels (same size as u), e.g. "peak_ratio",
  /// "correlation", "replaced". Written to CSV/HDF5 after the core columns.
  std::map<std::string, std::vector<double>> extra;

  std::string length_unit = "px";    ///< unit of x, y, u, v
  std::string time_unit = "frame";   ///< u, v are per this time unit

  std::size_t nx() const { return x.size(); }
  std::size_t ny() const { return y.size(); }
  std::size_t size() const { return x.size() * y.size(); }
  std::size_t index(std::size_t row, std::size_t col) const { return row * x.size() + col; }

  /// Allocates u, v (0) and valid (1) for the current x, y.
  void allocate();
  /// Throws InputError naming the problem if sizes disagree, the grid is not
  /// strictly increasing, or a valid vector holds NaN/Inf.
  void check(const std::string& where) const;
  /// Number of nodes with valid == 1.
  std::size_t count_valid() const;
};

}  // namespace shearlab::core
