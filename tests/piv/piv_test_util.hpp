// Helpers of the PIV tests: the synthetic set (synthetic_set.hpp) and error measures.
#pragma once

#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "shearlab/core/field.hpp"
#include "shearlab/core/json_options.hpp"
#include "shearlab/piv/accuracy.hpp"
#include "shearlab/piv/piv.hpp"
#include "synthetic_set.hpp"
#include "test_util.hpp"

namespace shearlab::piv::testing {

using Errors = FieldErrors;

/// The anchor's error measure (piv/accuracy.hpp) with the tests' signature.
inline Errors errors(const core::VectorField& f, const TruthFunction& truth, int border = 2) {
  return field_errors(f, truth, border);
}

inline PivResult analyze_files(const std::string& a, const std::string& b, const PivOptions& o = {}) {
  return analyze(load_image(a), load_image(b), o);
}

inline double valid_fraction(const core::VectorField& f) {
  return f.size() ? double(f.count_valid()) / double(f.size()) : 0.0;
}

}  // namespace shearlab::piv::testing
