// Accuracy of a measured field against a known displacement field, with the
// error measure of the anchors (../shared/anchors/piv.md): interior nodes
// only (a border of vectors dropped), inliers |error| <= inlier_px per
// component, rms and mean (bias) of the inlier errors per component. Used by
// the tests and by bench/piv, and by anyone testing PIV on synthetic images.
#pragma once

#include <algorithm>
#include <functional>

#include "shearlab/core/field.hpp"

namespace shearlab::piv {

struct FieldErrors {
  double rms_u = 0, rms_v = 0;    ///< rms of the inlier errors, px
  double bias_u = 0, bias_v = 0;  ///< mean of the inlier errors, px
  int n = 0;                      ///< inliers counted
  int outliers = 0;               ///< interior nodes with |error| > inlier_px (or NaN)
  double rms() const { return std::max(rms_u, rms_v); }
};

/// truth(x, y, u, v) writes the exact displacement at a node position.
using TruthFunction = std::function<void(double x, double y, double& u, double& v)>;

/// Errors of field against truth over nodes at least border_vectors from the
/// grid edge.
FieldErrors field_errors(const core::VectorField& field, const TruthFunction& truth, int border_vectors = 2,
                         double inlier_px = 0.5);

}  // namespace shearlab::piv
