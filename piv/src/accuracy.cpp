#include "shearlab/piv/accuracy.hpp"

#include <cmath>

namespace shearlab::piv {

FieldErrors field_errors(const core::VectorField& f, const TruthFunction& truth, int border_vectors,
                         double inlier_px) {
  FieldErrors e;
  const std::size_t b = static_cast<std::size_t>(std::max(border_vectors, 0));
  double su = 0, sv = 0, su2 = 0, sv2 = 0;
  for (std::size_t i = b; i + b < f.ny(); ++i)
    for (std::size_t j = b; j + b < f.nx(); ++j) {
      const std::size_t k = f.index(i, j);
      double tu = 0, tv = 0;
      truth(f.x[j], f.y[i], tu, tv);
      const double eu = f.u[k] - tu, ev = f.v[k] - tv;
      if (!(std::abs(eu) <= inlier_px && std::abs(ev) <= inlier_px)) {  // NaN counts as an outlier
        ++e.outliers;
        continue;
      }
      su += eu;
      sv += ev;
      su2 += eu * eu;
      sv2 += ev * ev;
      ++e.n;
    }
  if (e.n) {
    e.bias_u = su / e.n;
    e.bias_v = sv / e.n;
    e.rms_u = std::sqrt(su2 / e.n);
    e.rms_v = std::sqrt(sv2 / e.n);
  }
  return e;
}

}  // namespace shearlab::piv
