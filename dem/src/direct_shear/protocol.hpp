// The direct shear protocol's own state (stage, taps, the consolidated
// reference, rows written, the interval force sums) and its checkpoint
// fields by name (internal).
#pragma once

#include <cstdint>

#include "shearlab/core/hdf5.hpp"

namespace shearlab::dem::ds {

enum Stage : int { kPour = 0, kTap = 1, kConsolidate = 2, kShear = 3, kDone = 4 };
const char* stage_name(int s);

/// Sums of the wall-group forces over the steps between two series rows, so
/// a row reports the interval mean a load cell would (the instantaneous
/// forces ring at the contact frequency).
struct ForceMeans {
  double fu = 0, fl = 0, fpx = 0, fpz = 0, smin = 0, smax = 0;
  std::int64_t n = 0;
  void reset() { *this = ForceMeans{}; }
};

/// Everything the protocol decides on besides the engine state; saved in
/// checkpoints so a resumed run takes the same decisions.
struct Protocol {
  int stage = kPour;
  std::int64_t stage_start_step = 0;
  int tap = 0, tap_phase = 0;  ///< phase 0 shaking, 1 resting
  std::int64_t phase_end_step = 0;
  double next_prep_row_s = 0;
  // set at the end of consolidation
  double h0 = 0, x0 = 0, phi0 = 0, sigma0 = 0;
  std::int64_t shear_start_step = 0, shear_end_step = 0;
  std::int64_t rows = 0;         ///< shear rows written
  std::int64_t snapshots = 0;    ///< shear snapshots written
  std::int64_t wall_frames = 0;  ///< wall-view frames recorded
  double max_stress_error = 0, max_inertial = 0;
  int pour_timeout = 0, consolidation_timeout = 0;
  double prep_time_s[3] = {0, 0, 0};
  ForceMeans means;  ///< force sums since the last shear row
};

/// Writes every protocol field under /checkpoint/protocol/<name>.
void save_protocol(core::H5File& f, const Protocol& p);
/// Reads them back; a missing field is a one-line InputError naming it.
void load_protocol(const core::H5File& f, Protocol& p);

}  // namespace shearlab::dem::ds
