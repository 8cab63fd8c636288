// The synthetic PIV set of the accuracy tests, rendered at test time.
//
// Same cases as the benchmark anchor set (names, fields, seeds, image model:
// 512x512, pixel-integrated Gaussian particles d_p = 3 px, 0.02 ppp, peaks
// U[180, 255]), drawn by shearlab's own generator so the repository needs no
// stored images and no folder beside it (tests/data/PROVENANCE.md).
#pragma once

#include <string>

namespace shearlab::piv::testing {

/// Folder holding NAME_A.png and NAME_B.png for every case below, rendered on
/// first use (each file written atomically, so CTest's parallel processes
/// may race harmlessly) into the build tree. Ends with '/'.
///   uniform_s0.0 ... uniform_s1.0, uniform_s2.5, uniform_s5.3: u = S, v = -S/2
///   uniform_s2.5_n5: the same with Gaussian noise sigma = 5 grey levels
///   shearband: u = 2 (1 + erf((y - 256) / 12)), v = 0
///   linshear:  u = 0.02 (y - 256), v = 0
std::string synthetic_dir();

}  // namespace shearlab::piv::testing
