// The split box in numbers: dimensions, the shear plane, the flanges and the
// sample size derived from the options (direct shear, internal).
#pragma once

#include "shearlab/dem/direct_shear.hpp"

namespace shearlab::dem::ds {

/// Geometry derived from the options (all m, box frame).
struct Geometry {
  double L = 0, W = 0, H = 0, g = 0, r = 0;
  double z_gap_lo = 0, z_gap_hi = 0;  ///< top of the lower half, bottom of the upper half
  double z_top = 0;                   ///< top of the upper side walls, start of the platen
  double flange = 0;                  ///< flange length (max shear displacement + a bead)
  double growth_top = 0;
  int n_chains = 0, n_per_chain = 1;
  double bead_volume = 0;
};

Geometry geometry(const DirectShearOptions& o);

}  // namespace shearlab::dem::ds
