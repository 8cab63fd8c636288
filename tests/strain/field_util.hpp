// Analytic displacement fields on a regular grid for the strain tests.
#pragma once

#include <functional>
#include <utility>

#include "shearlab/core/field.hpp"

namespace shearlab::test {

/// nx x ny nodes at x0 + j h, y0 + i h with (u, v) = f(x, y).
inline core::VectorField make_field(std::size_t nx, std::size_t ny, double h,
                                    const std::function<std::pair<double, double>(double, double)>& f,
                                    double x0 = 8.0, double y0 = 8.0) {
  core::VectorField fld;
  for (std::size_t j = 0; j < nx; ++j) fld.x.push_back(x0 + double(j) * h);
  for (std::size_t i = 0; i < ny; ++i) fld.y.push_back(y0 + double(i) * h);
  fld.allocate();
  for (std::size_t i = 0; i < ny; ++i)
    for (std::size_t j = 0; j < nx; ++j) {
      auto [u, v] = f(fld.x[j], fld.y[i]);
      fld.u[fld.index(i, j)] = u;
      fld.v[fld.index(i, j)] = v;
    }
  return fld;
}

/// Affine field u = A (X - X0) with A = [[a, b], [c, d]] (the displacement
/// gradient).
inline core::VectorField affine_field(double a, double b, double c, double d, std::size_t nx = 24,
                                      std::size_t ny = 18, double h = 16.0) {
  return make_field(nx, ny, h, [=](double x, double y) {
    const double X = x - 100.0, Y = y - 90.0;
    return std::make_pair(a * X + b * Y, c * X + d * Y);
  });
}

}  // namespace shearlab::test
