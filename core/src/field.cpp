#include "shearlab/core/field.hpp"

#include <cmath>
#include <sstream>

#include "shearlab/core/error.hpp"

namespace shearlab::core {

void VectorField::allocate() {
  u.assign(size(), 0.0);
  v.assign(size(), 0.0);
  valid.assign(size(), 1);
}

void VectorField::check(const std::string& where) const {
  auto fail = [&](const std::string& what) { throw InputError(where + ": " + what); };
  if (x.empty() || y.empty()) fail("the vector field has no grid points");
  if (u.size() != size() || v.size() != size() || valid.size() != size())
    fail("u, v and valid must each hold nx*ny = " + std::to_string(size()) + " values");
  for (const auto& [name, values] : extra)
    if (values.size() != size()) fail("channel '" + name + "' has the wrong size");
  for (std::size_t j = 1; j < x.size(); ++j)
    if (!(x[j] > x[j - 1])) fail("x positions must be strictly increasing (a regular grid)");
  for (std::size_t i = 1; i < y.size(); ++i)
    if (!(y[i] > y[i - 1])) fail("y positions must be strictly increasing (a regular grid)");
  for (std::size_t k = 0; k < size(); ++k) {
    if (valid[k] && (!std::isfinite(u[k]) || !std::isfinite(v[k]))) {
      std::ostringstream os;
      os << "non-finite vector marked valid at x=" << x[k % nx()] << ", y=" << y[k / nx()]
         << " (mark it valid=0 or fix the input)";
      fail(os.str());
    }
  }
}

std::size_t VectorField::count_valid() const {
  std::size_t n = 0;
  for (auto f : valid) n += f ? 1 : 0;
  return n;
}

}  // namespace shearlab::core
