// Helpers of the PIV tests: the synthetic anchor set and error measures.
#pragma once

#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "shearlab/core/field.hpp"
#include "shearlab/core/json_options.hpp"
#include "shearlab/piv/piv.hpp"
#include "test_util.hpp"

namespace shearlab::piv::testing {

inline std::string synthetic_dir() { return test::shared_dir() + "/data/piv_synthetic/"; }

struct Errors {
  double rms_u = 0, rms_v = 0, bias_u = 0, bias_v = 0;
  int n = 0, outliers = 0;
  double rms() const { return std::max(rms_u, rms_v); }
};

/// The anchor's error measure (../shared/anchors/piv.md): interior nodes
/// (border of `border` vectors dropped), inliers |err| <= 0.5 px; rms and
/// mean of the inlier errors per component.
inline Errors errors(const core::VectorField& f,
                     const std::function<void(double, double, double&, double&)>& truth, int border = 2) {
  Errors e;
  double su = 0, sv = 0, su2 = 0, sv2 = 0;
  for (std::size_t i = border; i + border < f.ny(); ++i)
    for (std::size_t j = border; j + border < f.nx(); ++j) {
      const std::size_t k = f.index(i, j);
      double tu, tv;
      truth(f.x[j], f.y[i], tu, tv);
      const double eu = f.u[k] - tu, ev = f.v[k] - tv;
      if (!(std::abs(eu) <= 0.5 && std::abs(ev) <= 0.5)) {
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

inline PivResult analyze_files(const std::string& a, const std::string& b, const PivOptions& o = {}) {
  return analyze(load_image(a), load_image(b), o);
}

inline double valid_fraction(const core::VectorField& f) {
  return f.size() ? double(f.count_valid()) / double(f.size()) : 0.0;
}

}  // namespace shearlab::piv::testing
