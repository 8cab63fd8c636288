// Image interpolation for window deformation (private).
#pragma once

#include <vector>

#include "shearlab/core/field.hpp"
#include "shearlab/piv/options.hpp"

namespace shearlab::piv::detail {

/// What warp() samples: the image itself (bilinear, bicubic) or its B-spline
/// coefficients (computed once per image into buffer, reused by every pass).
const core::ImageF& interpolation_source(const core::ImageF& image, Interpolation kind, core::ImageF& buffer,
                                         int threads);

/// Rows [row0, row1) of image as what warp() samples (for B-splines their
/// coefficients, made on those rows alone: mirror boundaries at the strip's
/// ends, so a caller leaves a margin of rows it does not sample), in buffer,
/// which is returned. Other kinds: the rows copied.
const core::ImageF& interpolation_rows(const core::ImageF& image, int row0, int row1, Interpolation kind,
                                       core::ImageF& buffer, int threads);

/// One row: out[c] = source sampled at (c + scale*du[c], row + scale*dv[c]),
/// du, dv, out pointing at that row's values.
void warp_row(const core::ImageF& source, const float* du, const float* dv, float scale, Interpolation kind,
              float* out, int row);

/// out(r, c) = source sampled at (c + scale*du(r, c), r + scale*dv(r, c)),
/// mirror boundaries, rows [row0, row1) only (others untouched). out must be
/// allocated. Parallel over rows on `threads` OpenMP threads.
void warp_rows(const core::ImageF& source, const float* du, const float* dv, float scale, Interpolation kind,
               core::ImageF& out, int row0, int row1, int threads);

}  // namespace shearlab::piv::detail
