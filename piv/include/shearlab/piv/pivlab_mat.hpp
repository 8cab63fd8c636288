// PIVlab-compatible MATLAB files (.mat, MAT 5 with zlib compression = what
// MATLAB's `save` writes by default): the variables PIVlab's "Save MAT file,
// all frames" export holds, so scripts written for PIVlab results (and
// Octave, scipy.io.loadmat) read shearlab's fields unchanged. docs/piv.md,
// "PIVlab .mat files".
//
// Variables (one cell per analysed pair, cell arrays of size [n_pairs, 1];
// every matrix [ny, nx] double, row = y index):
//   x, y                  node positions: (px + 1) * calxy, i.e. 1-based pixel
//                         coordinates as in MATLAB, times the scale
//   u_original, v_original  the vectors that passed validation, * calu / calv;
//                         NaN where rejected or masked (the rejected raw
//                         values are not kept by shearlab)
//   typevector_original   1 measured, 0 masked or blank (no correlation)
//   u_filtered, v_filtered  the final field (replacements included), * calu
//                         / calv; NaN where masked or rejected and not replaced
//   typevector_filtered   1 valid, 2 rejected (replaced or NaN), 0 masked/blank
//   u_smoothed, v_smoothed  empty (PIVlab's rule for data not computed; a
//                         final_smoothing > 0 is already in u_filtered)
//   calxy                 m per px (1 when not calibrated)
//   calu, calv            (m/s) per (px/frame): calxy / time between the two
//                         frames of a pair; calxy when only the scale is
//                         known; 1 when not calibrated
//   units                 '[px] respectively [px/frame]', '[m] respectively
//                         [m/s]' or '[m] respectively [m/frame]'
//   information           cell of strings explaining the above
#pragma once

#include <string>
#include <vector>

#include "shearlab/core/piv_file.hpp"

namespace shearlab::piv {

/// PIVlab's calibration factors for a shearlab calibration and the frame
/// distance of the pairs (frame_b - frame_a).
struct PivlabCalibration {
  double calxy = 1.0;  ///< m per px
  double calu = 1.0;   ///< (m/s or m/frame or px/frame) per (px/frame)
  double calv = 1.0;
  std::string units = "[px] respectively [px/frame]";
};
PivlabCalibration pivlab_calibration(const core::Calibration& calibration, double frames_per_pair);

/// PIVlab's typevector codes of one field (column-major not applied: the
/// field's own row-major order). original: 1 measured, 0 masked/blank;
/// filtered: 1 valid, 2 rejected, 0 masked/blank.
std::vector<double> pivlab_typevector(const core::VectorField& field, bool filtered);

/// Writes the pairs (all on one grid) as a PIVlab .mat file, atomically.
/// Throws OutputError if the file cannot be written.
void write_pivlab_mat(const std::string& path, const std::vector<core::PivPair>& pairs,
                      const core::Calibration& calibration);

}  // namespace shearlab::piv
