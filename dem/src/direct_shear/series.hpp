// The direct shear series: column order, the preparation rows, the static
// attributes of /direct_shear, and the finished tables and CSV (internal).
#pragma once

#include <string>
#include <vector>

#include "rig.hpp"
#include "shearlab/core/hdf5.hpp"

namespace shearlab::dem::ds {

/// Index of each column of direct_shear_columns().
enum Col : int {
  cStep,
  cTime,
  cGamma,
  cDelta,
  cTau,
  cSigma,
  cSigmaNominal,
  cEta,
  cDil,
  cEv,
  cPhi,
  cH,
  cZ,
  cZnc,
  cI,
  cKe,
  cArea,
  cFu,
  cFl,
  cFpx,
  cFpz,
  cSmin,
  cSmax,
  cEsc,
  cBendOver,
  cBendOver2,
  cBendMax,
  cCount
};

/// Columns of the preparation rows (pour, taps, consolidation).
const std::vector<std::string>& prep_columns();

/// Appends one preparation row to /direct_shear/preparation.
void write_prep_row(core::H5File& f, const ShearRig& P, const Engine& e, int stage, double unbalanced_ratio);

/// The attributes of /direct_shear that do not change during a run
/// (geometry, targets, definitions, wall names).
/// platen_mass_kg: the dead load's platen mass as used (0 with the servo).
void write_static_attrs(core::H5File& f, const DirectShearOptions& o, const Geometry& G, const Engine& e,
                        double platen_mass_kg);

/// The end of a run: the raw rows become /direct_shear/series (with the
/// windowed dilatancy) and /direct_shear/preparation, tables by column
/// name; the summary attributes are set on /direct_shear. Returns the
/// finished rows, row-major.
std::vector<double> finish_tables(core::H5File& f, const DirectShearOptions& o, const ShearRig& P,
                                  const Protocol& p, DirectShearSummary& sum);

/// The finished series as CSV (the columns of direct_shear_columns()).
void write_series_csv(const std::string& path, const std::vector<double>& table);

}  // namespace shearlab::dem::ds
