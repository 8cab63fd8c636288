// The simulation box as the neighbour search and the integrator see it: its
// bounds and which axes are periodic (x and y at most), with the minimum-image
// convention and the wrap of a position back into the box.
#pragma once

#include <cmath>

namespace shearlab::dem {

struct Domain {
  double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  double Lp[3] = {0, 0, 0}, iLp[3] = {0, 0, 0};  ///< periodic lengths and their inverses (0 = not periodic)
  bool periodic = false;

  /// The shortest image of a separation (dx, dy) on the periodic axes.
  void min_image(double& dx, double& dy) const {
    dx -= Lp[0] * std::nearbyint(dx * iLp[0]);
    dy -= Lp[1] * std::nearbyint(dy * iLp[1]);
  }
};

}  // namespace shearlab::dem
