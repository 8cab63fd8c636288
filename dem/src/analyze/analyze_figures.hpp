// Figures of `shearlab dem analyze` (internal): profiles along the
// deformation region, the Z_nc relation, the REV stress split and its
// convergence, and the force network at the initial and terminal states.
#pragma once

#include <string>
#include <vector>

#include "shearlab/core/csv.hpp"
#include "shearlab/dem/analyze.hpp"

namespace shearlab::dem {

/// Lines of the force network: frictional contacts (kind 0, force >= 0)
/// and links (kind 1, > 0 compressive, < 0 tensile), centre to centre.
struct Network {
  std::vector<Vec3> a, b;
  std::vector<double> force_N;
  std::vector<std::uint8_t> kind;
};

struct FigureInputs {
  double bead_d_m = 0.002, box_length_m = 0, box_depth_m = 0, network_radius_m_per_N = 6.3e-5,
         network_slab_m = 0;
  std::vector<double> strain, platen_stress_Pa;  ///< per state
  std::vector<AlongProfile> profiles;
  std::vector<std::vector<RevStress>> revs;
  std::vector<ZncRelation> znc;
  std::vector<VelocityProfile> velocity;
  std::vector<Histogram> hist;
  const core::CsvTable* conv = nullptr;  ///< rev_convergence.csv
  Network initial_network, terminal_network;
  Region initial_region, terminal_region;
};

/// Writes the PNGs (and SVGs) into dir; returns the PNG paths. Existing
/// files are an OutputError unless force.
std::vector<std::string> draw_figures(const FigureInputs& in, const std::string& dir, bool force);

}  // namespace shearlab::dem
